"""The ``roadsim`` command (``build_parser`` and ``main``; ``DESCRIPTION`` is its help).

Conventions: ``--version``; every option has a help text with its default; every
subcommand a description and an example; bad input is one line on stderr and exit status
2, a run that failed one line saying so and exit status 1 (``--debug``: the traceback
instead); progress bars are tqdm's on stderr (``--quiet``: none)."""

from __future__ import annotations

import argparse
import dataclasses
import json
import pathlib
import sys
import types
import typing

import numpy as np

from roadsim.experiments import REGISTRY, sweep
from roadsim.experiments.protocol import EXIT_BAD_INPUT, EXIT_END_STOP, EXIT_RUN_FAILED
from roadsim.train.settings import EvaluateSettings, TrainSettings


DESCRIPTION = """An electrohydraulic four-post road simulator in MuJoCo: the thesis's experiments,
road runs, residual RL training and evaluation. 'roadsim COMMAND -h' describes each.

example: roadsim experiment tables --json results/ch5_tables.json --plot-dir results
"""


class HelpFormatter(argparse.RawDescriptionHelpFormatter):
    """Descriptions as written; each option's help ends with its default unless it states
    one or the default is None or False."""

    def _get_help_string(self, action):
        text = action.help or ""
        if ("(default" in text or not action.option_strings or action.default in (None, False)
                or action.default is argparse.SUPPRESS):
            return text
        return f"{text} (default {_shown(action.default).replace('%', '%%')})"


class Parser(argparse.ArgumentParser):
    """argparse's parser with ``HelpFormatter``, whose usage errors are one line on stderr
    (exit status 2)."""

    def __init__(self, *args, **kwargs):
        kwargs.setdefault("formatter_class", HelpFormatter)
        super().__init__(*args, **kwargs)

    def error(self, message):
        self.exit(2, f"{self.prog}: {message} (see {self.prog} --help)\n")


def _info(args) -> int:
    import gymnasium
    import mujoco
    import numpy
    import scipy

    import roadsim
    from roadsim.assets import bundled_models
    from roadsim.train import evaluation
    from roadsim.hydraulics import plugin

    path = plugin.load_plugin()
    info = {
        "roadsim": roadsim.__version__,
        "python": sys.version.split()[0],
        "mujoco": mujoco.__version__,
        "plugin_built_for_mujoco": plugin.built_for_mujoco(),
        "numpy": numpy.__version__,
        "scipy": scipy.__version__,
        "plugins": list(plugin.PLUGINS),
        "plugin_library": str(path),
        "bundled_models": sorted(bundled_models()),
        "environments": sorted(k for k in gymnasium.registry if k.startswith("roadsim/")),
        "bundled_policies": ["bundled:" + p for p in evaluation.bundled()],
    }
    if args.json:
        print(json.dumps(info, indent=2))
    else:
        for key, value in info.items():
            print(f"{key:24s} {', '.join(value) if isinstance(value, list) else value}")
    return 0


def _write(result, path) -> None:
    """Writes ``result`` as JSON to ``path`` (nothing without a path), whole or not at all
    (``files.write_whole``), a NaN or infinity as null with the reason beside it
    (``protocol.json_ready``)."""
    from roadsim.experiments.protocol import json_ready
    from roadsim.files import write_whole

    if path:
        out = pathlib.Path(path)
        out.parent.mkdir(parents=True, exist_ok=True)
        write_whole(out, json.dumps(json_ready(result), indent=2, allow_nan=False).encode())
        print(f"wrote {path}")


def _road_info(args) -> int:
    from roadsim.roads.iri import IN_PER_MI
    from roadsim.roads.road_profile import load

    check_outputs(json=args.json)
    profile = load(args.profile, elevation_unit=args.elevation_unit, distance_unit=args.distance_unit)
    segments = None if args.segment_m is None else profile.iri_segments(args.segment_m)
    left, right = profile.iri()
    result = {"length_m": profile.length, "iri_left_m_per_km": left, "iri_right_m_per_km": right,
              "spacing_m": profile.spacing, "name": profile.name}
    print(f"{profile.name}: {profile.length:.1f} m at {profile.spacing:g} m spacing; IRI left "
          f"{left:.3f} m/km ({left / IN_PER_MI:.1f} in/mi), right {right:.3f} m/km "
          f"({right / IN_PER_MI:.1f} in/mi)")
    if segments is not None:
        result["segments"] = segments
        print(f"{'start [m]':>10s} {'end [m]':>10s} {'left [m/km]':>12s} {'right [m/km]':>12s}")
        for seg in result["segments"]:
            print(f"{seg['start_m']:10.1f} {seg['end_m']:10.1f} {seg['iri_left_m_per_km']:12.3f} "
                  f"{seg['iri_right_m_per_km']:12.3f}")
    _write(result, args.json)
    return 0


def _add_unit_options(parser) -> None:
    """``--elevation-unit`` and ``--distance-unit`` of a profile file (road_profile.UNITS)."""
    from roadsim.roads.road_profile import UNITS

    for what in ("elevation", "distance"):
        parser.add_argument(f"--{what}-unit", default="m", choices=list(UNITS),
                            help=f"unit of the profile file's {what}s ('default' is in m; an ERD file's header "
                                 "units, where it states them, must agree)")


def _drive_info(args) -> int:
    from roadsim.roads import time_history

    check_outputs(json=args.json)
    summary = time_history.read(args.file).summary()
    print(f"{args.file}: {summary['points']} points at {summary['rate_hz']:g} Hz, {summary['duration_s']:g} s")
    print(f"{'channel':24s} {'unit':8s} {'min':>12s} {'max':>12s} {'rms':>12s}")
    for c in summary["channels"]:
        print(f"{c['name']:24s} {c['unit']:8s} {c['min']:12.6g} {c['max']:12.6g} {c['rms']:12.6g}")
    _write(summary, args.json)
    return 0


def _add_drive_commands(sub, command) -> None:
    """``roadsim drive ACTION``: time-history (drive and response) files."""
    drive = command(sub, "drive", "rig drive and response time histories (RPC III .rsp/.drv/.tim, CSV)",
                    example=["roadsim drive info run.rsp"])
    drives = drive.add_subparsers(dest="drive", required=True, metavar="ACTION", parser_class=Parser)
    info = command(drives, "info", "channels (name, unit, min, max, rms), rate, points and duration of a "
                                   "time-history file", example=["roadsim drive info drive.drv --json out/drive.json"])
    info.add_argument("file", metavar="FILE", help="an RPC III (.rsp, .drv, .tim) or CSV (time_s,name [unit],...) file")
    info.add_argument("--json", metavar="PATH", help="write the summary as JSON")
    info.set_defaults(func=_drive_info)
    _add_drive_prepare(drives, command)


def _drive_prepare(args) -> int:
    """``roadsim drive prepare``: a road profile's prepared drive (``roads.drive.prepare``)
    written as a time history, its limit check on the console and in the JSON."""

    from roadsim.assets.four_poster import FourPosterRig
    from roadsim.roads import drive, time_history
    from roadsim.roads.road_profile import MPH, load
    from roadsim.experiments.road import drive_line

    time_history.require_suffix(args.out, "--out")
    drive.require_speed_mph(args.speed_mph, "--speed-mph")
    drive.require_file_rate(args.rate_hz, "--rate-hz")
    check_outputs(out=args.out, json=args.json)
    rig = FourPosterRig()
    profile = load(args.profile, elevation_unit=args.elevation_unit, distance_unit=args.distance_unit)
    prepared, report = drive.prepare(profile, args.speed_mph * MPH, rig.vehicle.wheelbase,
                                     args.highpass_wavelength_m, limits=drive.RigLimits.of(rig),
                                     scale_to_fit=args.scale_to_fit)
    history = prepared.history(args.rate_hz)
    time_history.write(args.out, history)
    print(drive_line(report))
    print(f"wrote {args.out} ({history.points} points at {history.rate_hz:g} Hz, {history.duration_s:.3f} s)")
    _write({"profile": args.profile, "speed_mph": args.speed_mph, "out": args.out, "rate_hz": history.rate_hz,
            "points": history.points, "duration_s": history.duration_s, **report}, args.json)
    return 0


def _add_drive_prepare(drives, command) -> None:
    """``roadsim drive prepare``."""
    from roadsim.roads.drive import DEFAULT_HIGHPASS_WAVELENGTH_M, FILE_RATE_HZ

    prepare = command(drives, "prepare", "a road profile's drive for the rig: offset, grade and long wavelengths "
                                         "removed, faded in and out, checked against the rig's stroke, velocity "
                                         "and acceleration (roads.drive)",
                      example=["roadsim drive prepare road.csv --speed-mph 35 --out road_35mph.drv --json out/drive.json"])
    prepare.add_argument("profile", metavar="PROFILE", help="'default', a CSV/whitespace table or an ERD file")
    prepare.add_argument("--speed-mph", type=float, required=True, help="vehicle speed [mph]")
    prepare.add_argument("--out", required=True, metavar="DRIVE",
                         help="the drive file (.drv, .rsp, .tim: RPC III; .csv), one channel per post in m")
    prepare.add_argument("--highpass-wavelength-m", type=float, default=DEFAULT_HIGHPASS_WAVELENGTH_M,
                         help="the longest road wavelength kept [m]")
    prepare.add_argument("--rate-hz", type=float, default=FILE_RATE_HZ, help="samples per second in the file")
    prepare.add_argument("--scale-to-fit", action="store_true",
                         help="scale a drive beyond the rig's limits down to fit (reported) instead of refusing it")
    prepare.add_argument("--json", metavar="PATH", help="write the limit check as JSON")
    _add_unit_options(prepare)
    prepare.set_defaults(func=_drive_prepare)


def _option_type(annotation) -> dict:
    """argparse keywords for a ``Settings`` field's annotation: bool a flag, tuple[X, ...]
    one or more X, X | None an X."""
    if annotation is bool:
        return {"action": "store_true"}
    if typing.get_origin(annotation) is tuple:
        return {"nargs": "+", "type": typing.get_args(annotation)[0]}
    if typing.get_origin(annotation) in (types.UnionType, typing.Union):
        return {"type": next(a for a in typing.get_args(annotation) if a is not type(None))}
    return {"type": annotation}


def _shown(value) -> str:
    """A default as the command line writes it."""
    if isinstance(value, tuple):
        return " ".join(_shown(v) for v in value)
    return f"{value:g}" if isinstance(value, float) else str(value)


def add_settings(parser: argparse.ArgumentParser, settings_type) -> None:
    """One option ``--<field>`` per field of the dataclass ``settings_type``: its type from
    the annotation, its help and argparse keywords from the field's metadata
    (``roadsim.settings.option``), its default shown in the help; a field
    without default is a required option."""
    hints = typing.get_type_hints(settings_type)
    for f in dataclasses.fields(settings_type):
        meta = dict(f.metadata)
        help_text = meta.pop("help", "")
        meta.pop("output", None)
        kwargs = _option_type(hints[f.name])
        if f.default is dataclasses.MISSING:
            kwargs["required"] = True
        else:
            kwargs["default"] = f.default
            if f.default is not None and f.default is not False:
                help_text += f" (default {_shown(f.default)})"
        parser.add_argument("--" + f.name.replace("_", "-"), help=help_text.replace("%", "%%"), **kwargs, **meta)


def settings_from(args: argparse.Namespace, settings_type):
    """The ``settings_type`` instance of the parsed options (lists as tuples)."""
    values = {f.name: getattr(args, f.name) for f in dataclasses.fields(settings_type)}
    return settings_type(**{k: tuple(v) if isinstance(v, list) else v for k, v in values.items()})


def _experiment(module):
    """The handler of ``roadsim experiment`` for ``module``: its output paths checked, run,
    write its JSON, print its table, then its plots and other outputs (a video); exit
    status 3 if a run touched an end stop (``_fault_status``)."""
    from roadsim.settings import output_paths

    def handler(args) -> int:
        settings = settings_from(args, module.Settings)
        check_outputs(json=args.json, plot_dir=args.plot_dir, **output_paths(settings))
        try:
            result = module.run(settings, progress=not args.quiet)
        except RUN_FAILURES as e:  # the JSON says so too, then main's one line and status
            _write({"run_failed": f"{type(e).__name__}: {e}", "settings": dataclasses.asdict(settings)}, args.json)
            raise
        _write(result, args.json)
        print(module.table(result))
        if args.plot_dir:
            module.plots(result, args.plot_dir)
            print(f"plots in {args.plot_dir}")
        for path in module.outputs(result, settings, progress=not args.quiet) if hasattr(module, "outputs") else ():
            print(f"wrote {path}")
        ended = module.ended_early(result) if hasattr(module, "ended_early") else ()
        return result.exit_status or _fault_status(args, result, ended)

    return handler


def _fault_status(args, record, ended=()) -> int:
    """0, or ``EXIT_END_STOP`` with one line on stderr naming the runs and posts that
    touched an end stop and the runs that ended early (``ended``: "RUN: how" strings of
    a module's ``ended_early``), unless ``args.allow_faults``."""
    from roadsim.runs.road_evaluation import end_stop_posts

    found = [f"end-stop contact ({'; '.join(contacts)})"] if (contacts := end_stop_posts(record)) else []
    found += [f"ended early ({'; '.join(ended)})"] if ended else []
    if not found or getattr(args, "allow_faults", True):
        return 0
    print(f"roadsim {args.command}: {', '.join(found)}: the rig could not follow the drive; --allow-faults to exit 0",
          file=sys.stderr)
    return EXIT_END_STOP


def _experiment_options(cmd, module) -> None:
    """The options of an experiment's command: its settings, --json, --plot-dir (if it
    plots), --quiet, --allow-faults (if it reports faults); its handler."""
    add_settings(cmd, module.Settings)
    cmd.add_argument("--json", metavar="PATH", help="write the results as JSON")
    if hasattr(module, "plots"):
        cmd.add_argument("--plot-dir", metavar="DIR", help="write the plots here (150 dpi PNG and SVG)")
    else:
        cmd.set_defaults(plot_dir=None)
    cmd.add_argument("--quiet", action="store_true", help="no progress bar")
    _add_allow_faults(cmd, getattr(module, "REPORTS_FAULTS", False), hasattr(module, "ended_early"))
    cmd.set_defaults(func=_experiment(module))


def _add_replicate(sub, command) -> None:
    """The top-level ``roadsim replicate``: ``roadsim experiment replicate``
    (``experiments.replicate``) under a name of its own."""
    module = REGISTRY["replicate"]
    doc = module.__doc__.strip()
    cmd = command(sub, "replicate", doc.splitlines()[0], doc,
                  ["roadsim replicate --controller nlc_valve --speed-mph 35 --json out/replicate.json --plot-dir out",
                   "roadsim replicate --controller pid_dp --target onroad:iso8608:C:2026 --speed-mph 45 "
                   "--drive-out out/drive.drv"])
    _experiment_options(cmd, module)


RUN_FAILURES = (RuntimeError, np.linalg.LinAlgError)
"""A run that failed (the rig diverged, an integration or a solver failed): not bad input
(``LinAlgError`` is a ``ValueError``, so it is named first)."""


def _fail(args, error: Exception) -> int:
    """One line on stderr (``--debug``: the traceback instead): a ``RUN_FAILURES`` error as
    "run failed" with ``EXIT_RUN_FAILED``, anything else as bad input with
    ``EXIT_BAD_INPUT``."""
    if args.debug:
        raise error
    if isinstance(error, RUN_FAILURES):
        print(f"roadsim {args.command}: run failed: {error}", file=sys.stderr)
        return EXIT_RUN_FAILED
    print(f"roadsim {args.command}: {error}", file=sys.stderr)
    return EXIT_BAD_INPUT


FOLDER_OPTIONS = ("plot_dir",)
"""Output options that name a folder; every other output option names a file."""


def check_outputs(**paths) -> None:
    """Raises ValueError (one line naming the option) unless every output path given
    (``option=path``; None: not asked for) can be written, tried for real: a file's folder
    is made and the file opened for appending (removed again if it was not there); a
    folder (``FOLDER_OPTIONS``) is made and a temporary file written in it. Run before any
    long work."""
    import tempfile

    for name, path in paths.items():
        if not path:
            continue
        option, target = "--" + name.replace("_", "-"), pathlib.Path(path)
        folder = name in FOLDER_OPTIONS
        if folder and target.exists() and not target.is_dir():
            raise ValueError(f"{option} = {str(path)!r}: a file, not a folder; allowed: a folder")
        if not folder and target.is_dir():
            raise ValueError(f"{option} = {str(path)!r}: a folder; allowed: a file path")
        try:
            (target if folder else target.parent).mkdir(parents=True, exist_ok=True)
            if folder:
                with tempfile.TemporaryFile(dir=target):
                    pass
            else:
                existed = target.exists()
                with open(target, "a"):
                    pass
                if not existed:
                    target.unlink()
        except OSError as e:
            raise ValueError(f"{option} = {str(path)!r}: cannot be written ({e.strerror}); allowed: a writable "
                             + ("folder" if folder else "file path")) from None


def _run_sweep(spec, args, out, json_path=None):
    """Runs ``spec`` into ``out`` (``args``: address, serial, quiet), writes the summary
    JSON to ``json_path`` and the plots; the results."""
    results = sweep.run(spec, out, address=args.address, serial=args.serial, progress=not args.quiet)
    print(f"{len(results.records)} of {len(spec.cases)} cases in {results.table_path}")
    for path in sweep.plots(results):
        print(f"wrote {path} (and .svg)")
    if json_path:
        _write({"spec": spec.name, "target": spec.target.name, "table": str(results.table_path),
                "cases": [{k: v for k, v in r.items() if k != "record"} for r in
                          (results.records[c.hash] for c in spec.cases if c.hash in results.records)]}, json_path)
    return results


def _sweep(args) -> int:
    if args.list:
        for name, path in sweep.bundled().items():
            spec = sweep.Spec.load(str(path))
            print(f"{name:18s} {spec.target.name:12s} {len(spec.cases):3d} cases  {spec.description.splitlines()[0]}")
        return 0
    try:
        if args.spec is None:
            raise ValueError("SPEC: a TOML file or a bundled spec (roadsim sweep --list)")
        spec = sweep.Spec.load(args.spec)
        sweep.check_installed(args.serial)
        check_outputs(json=args.json)
        if args.out and pathlib.Path(args.out).exists() and not pathlib.Path(args.out).is_dir():
            raise ValueError(f"--out = {args.out!r}: not a folder")
    except (ValueError, ImportError) as e:
        return _fail(args, e)
    out = args.out or pathlib.Path("results", "sweeps", spec.name)
    try:
        results = _run_sweep(spec, args, out, args.json)
    except KeyboardInterrupt:
        print(f"roadsim sweep: interrupted; the finished cases are in {out}, the same command finishes the rest",
              file=sys.stderr)
        return 130
    records = {r["hash"]: r["record"] for r in results.records.values()}
    ended = [f"case {h}: {line}" for h, record in records.items()
             for line in (spec.target.ended_early(record) if spec.target.ended_early else ())]
    return _fault_status(args, records, ended)


def _bench(args) -> int:
    from roadsim.benchmarks import env_step, plugin_step, rig_step, training

    for name in ("steps", "rounds"):
        if getattr(args, name) < 1:
            raise ValueError(f"--{name} = {getattr(args, name)}; allowed: an integer >= 1")
    check_outputs(json=args.json)
    result = {**plugin_step.run(steps=args.steps, rounds=args.rounds), **rig_step.run(), **env_step.run(),
              **training.run()}
    for key, value in result.items():
        print(f"{key:28s} {value:.4g}" if isinstance(value, float) else f"{key:28s} {value}")
    _write(result, args.json)
    return 0


def _train_seeds(args, settings) -> int:
    """``train --seeds``: one sweep case per seed of ``settings`` (Ray tasks), then the mean
    learning curve."""
    from roadsim.train import residual

    fixed = {k: v for k, v in dataclasses.asdict(settings).items() if k != "seed" and v is not None}
    spec = sweep.Spec.from_dict({"name": "train", "target": "train", "grid": {"seed": list(args.seeds)},
                                 "settings": fixed})
    sweep.check_installed(args.serial)
    results = _run_sweep(spec, args, args.out)
    records = [results.records[c.hash] for c in spec.cases]
    path = residual.plot_seed_curves([r["record"]["learning_curve"] for r in records],
                                     records[0]["record"]["validation_base_reward"], args.base, args.out)
    print(f"trained seeds {' '.join(map(str, args.seeds))} in {results.cases_dir}/<hash>/; wrote {path} (and .svg)")
    return 0


def _train_settings(args) -> TrainSettings:
    """``roadsim train``'s ``TrainSettings`` (checked there); ``--seed`` (its parser default
    None: given or not, the field's default otherwise) refused with ``--seeds``, and
    ``--address`` or ``--serial`` without it, in one line (they would be dropped)."""
    if args.seeds and args.seed is not None:
        raise ValueError(f"--seed = {args.seed} with --seeds {' '.join(map(str, args.seeds))}; allowed: one of them")
    if not args.seeds and (args.address or args.serial):
        raise ValueError(f"--{'address' if args.address else 'serial'} without --seeds; allowed: with --seeds only "
                         "(a single run trains in this process)")
    seed = TrainSettings.seed if args.seed is None else args.seed
    return settings_from(argparse.Namespace(**{**vars(args), "seed": seed}), TrainSettings)


def _train(args) -> int:
    """``roadsim train``: its options are ``TrainSettings`` (``_train_settings``, a bad one
    refused in one line before anything is built), trained here or, with ``--seeds``, as a
    sweep."""
    from roadsim.train import residual

    settings = _train_settings(args)
    if args.seeds:
        return _train_seeds(args, settings)
    config = residual.train(out=args.out, progress=not args.quiet, **dataclasses.asdict(settings))
    kept = config["policy"]
    print(f"trained {args.algo} residual on {args.base} for {config['timesteps']} steps in {config['wall_s']:.0f} s, "
          f"{kept['evaluations']} evaluations on the validation road (every {config['eval_every']} steps and at the end)")
    print(f"policy.zip: the best on the validation road, step {kept['step']} (reward {kept['validation_reward']:.4g}; "
          f"the base loop alone {config['validation_base_reward']:.4g}); last_policy.zip: the last")
    print(f"wrote {args.out}/policy.zip, last_policy.zip, config.json, logs/ (CSV, TensorBoard), eval/evaluations.npz, "
          f"checkpoints/ ({kept['evaluations']} policies), learning_curve.png and .svg")
    return 0


def _cell(value, spec: str, suffix: str = "") -> str:
    """``value`` in the format ``spec`` (e.g. "10.4f") with ``suffix``, or "-" in the
    same width where it is None (a metric of a run that ended before the metrics start)."""
    if value is None:
        return "-".rjust(int(spec.lstrip("+").split(".")[0] or 0) + len(suffix))
    return f"{value:{spec}}{suffix}"


def _evaluate(args) -> int:
    """``roadsim evaluate``: its options are ``EvaluateSettings``; the JSON, the table, the
    plots, then exit status 3 where a run ended early (``evaluation.ended_early``) unless
    ``--allow-faults``."""
    from roadsim.train import evaluation

    settings = settings_from(args, EvaluateSettings)
    check_outputs(json=args.json, plot_dir=args.plot_dir)
    result, runs = evaluation.Evaluator(settings.base, settings.speed_mph, settings.road, settings.seconds,
                                        progress=not args.quiet)(settings.policy)
    _write(result, args.json)
    print(f"{result['base_controller']} alone against + residual {args.policy} on {args.road} at "
          f"{args.speed_mph:g} mph" + (f", plant {result['plant']}" if result["plant"] else ""))
    print(f"{'post':>5s} {'base [mm]':>10s} {'residual [mm]':>14s} {'reduction':>10s}")
    for w in result["base"]["euclidean_position_error_mm"]:
        b, r = result["base"]["euclidean_position_error_mm"][w], result["residual"]["euclidean_position_error_mm"][w]
        reduction = result["position_error_reduction_pct"][w]
        print(f"{w:>5s} {_cell(b, '10.4f')} {_cell(r, '14.4f')} {_cell(reduction, '+9.0f', '%')}")
    psd = {name: result[name]["psd_euclidean_error"] for name in ("base", "residual")}
    psd = {name: None if v is None else v * 1e6 for name, v in psd.items()}
    print(f"sprung PSD error [1e-6 g^2/Hz]: base {_cell(psd['base'], '.4f')}, residual {_cell(psd['residual'], '.4f')}")
    if "mismatch_recovery_pct" in result:
        nominal = result["base_nominal_plant"]["euclidean_position_error_mm"]
        print("base on the nominal plant [mm]: " + ", ".join(f"{w} {_cell(v, '.4f')}" for w, v in nominal.items()))
        print("share of the mismatch's error increase recovered: "
              + ", ".join(f"{w} {_cell(v, '.0f', '%')}" for w, v in result["mismatch_recovery_pct"].items()))
    ended = evaluation.ended_early(result)
    for line in ended:
        print(f"ended early, the rig could not follow: {line}")
    for name in (n for n in evaluation.RUNS if n in result):
        if result[name]["psd_euclidean_error"] is None:
            print(f"the {name.replace('_', ' ')} run has no metrics: {result[name]['psd_euclidean_error_reason']}")
    if args.plot_dir:
        evaluation.plot(runs, result, args.plot_dir)
        print(f"plots in {args.plot_dir}")
    return _fault_status(args, result, ended)


def _add_allow_faults(parser, reports_faults: bool, ends_early: bool = False) -> None:
    """``--allow-faults`` on a command whose runs report faults (``ends_early``: runs
    that end early, ``ended_early``)."""
    if reports_faults:
        what = "ended early (the rig could not follow)" if ends_early else "touched an end stop"
        parser.add_argument("--allow-faults", action="store_true",
                            help=f"exit 0 even when a run {what} (else exit status {EXIT_END_STOP}, "
                                 "after the JSON is written)")


def _example(*lines: str) -> str:
    return "example" + ("s" if len(lines) > 1 else "") + ":\n" + "\n".join("  " + line for line in lines)


def build_parser() -> argparse.ArgumentParser:
    import roadsim

    parser = Parser(prog="roadsim", description=DESCRIPTION)
    parser.add_argument("--version", action="version", version=f"roadsim {roadsim.__version__}")
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--debug", action="store_true", help="a traceback instead of the one-line error")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND", parser_class=Parser)

    def command(parent, name, help_text, description=None, example=()):
        return parent.add_parser(name, help=help_text, description=description or help_text,
                                 epilog=_example(*example) if example else None, parents=[common])

    info = command(sub, "info", "versions, plugin library, bundled models and policies",
                   example=["roadsim info --json"])
    info.add_argument("--json", action="store_true", help="print JSON")
    info.set_defaults(func=_info)

    experiment = command(sub, "experiment", "reproduce a thesis experiment (Ch. 3-5)",
                         "Reproduce a thesis experiment; each has its own options (roadsim experiment NAME -h).",
                         ["roadsim experiment open-loop-step --json out/open_loop.json --plot-dir out"])
    experiments = experiment.add_subparsers(dest="experiment", required=True, metavar="NAME", parser_class=Parser)
    for name, module in REGISTRY.items():
        doc = module.__doc__.strip()
        cmd = command(experiments, name, doc.splitlines()[0], doc,
                      [getattr(module, "EXAMPLE", f"roadsim experiment {name} --json out/{name}.json"
                               + (" --plot-dir out" if hasattr(module, "plots") else ""))])
        _experiment_options(cmd, module)

    _add_replicate(sub, command)

    sweeps = command(sub, "sweep", "an experiment, evaluate or train over a grid or random sample of its "
                                   "settings, each case a Ray task (extra 'distributed')", sweep.__doc__,
                     ["roadsim sweep --list", "roadsim sweep spool-sweep --serial --out results/sweeps/spool"])
    sweeps.add_argument("spec", nargs="?", metavar="SPEC", help="a TOML spec or a bundled spec's name (--list)")
    sweeps.add_argument("--list", action="store_true", help="the bundled specs")
    sweeps.add_argument("--address", metavar="ADDR", help="a Ray cluster's address (default: ray.init() on this machine)")
    sweeps.add_argument("--serial", action="store_true", help="the cases one after another in this process, without Ray")
    sweeps.add_argument("--out", metavar="DIR", help="results folder; a rerun finishes what is missing "
                                                    "(default results/sweeps/<name>)")
    sweeps.add_argument("--json", metavar="PATH", help="write every case's settings, hash, metrics and wall time as JSON")
    sweeps.add_argument("--quiet", action="store_true", help="no progress bar")
    _add_allow_faults(sweeps, True)
    sweeps.set_defaults(func=_sweep)

    road = command(sub, "road", "road profiles", example=["roadsim road info default"])
    roads = road.add_subparsers(dest="road", required=True, metavar="ACTION", parser_class=Parser)
    info_road = command(roads, "info", "length and IRI (ASTM E1926) of a profile file or the bundled default",
                        example=["roadsim road info default --json out/road.json"])
    info_road.add_argument("profile", help="'default', a CSV/whitespace table or an ERD file")
    info_road.add_argument("--json", metavar="PATH", help="write the results as JSON")
    _add_unit_options(info_road)
    info_road.add_argument("--segment-m", type=float, metavar="L",
                           help="also the IRI of each L-metre segment, the quarter car carried on through them")
    info_road.set_defaults(func=_road_info)

    _add_drive_commands(sub, command)

    train = command(sub, "train", "train a residual policy on the batched four-poster (extra 'train')",
                    "Train a residual policy (stable-baselines3) added to a base loop on the batched four-poster: "
                    "training on ISO 8608 A-C roads, evaluation on the validation road (class B, seed 1, "
                    "35 mph, 4 s); writes policy.zip (the best on the validation road), config.json, logs/ "
                    "(CSV, TensorBoard), eval/, checkpoints/ and learning_curve.png to DIR.",
                    ["roadsim train --base pid_dp --algo sac --timesteps 200000 --out runs/pid_dp",
                     "roadsim train --base nlc --timesteps 100000 --seeds 0 1 2 --serial --out runs/nlc_seeds"])
    add_settings(train, TrainSettings)
    train.set_defaults(seed=None)  # given or not (_train_settings); its default, shown in the help, is the field's
    train.add_argument("--out", required=True, metavar="DIR", help="write the policy, config, logs and plots here")
    train.add_argument("--seeds", type=int, nargs="+", metavar="SEED",
                       help="train each seed as a Ray task (extra 'distributed'; cases in DIR/cases/) and plot the "
                            "mean learning curve with its range")
    train.add_argument("--address", metavar="ADDR", help="with --seeds: a Ray cluster's address (default: this machine)")
    train.add_argument("--serial", action="store_true", help="with --seeds: one seed after another, without Ray")
    train.add_argument("--quiet", action="store_true", help="no progress bar")
    train.set_defaults(func=_train)

    evaluate = command(sub, "evaluate", "base loop alone against base + residual on a road (Tables 5-1, 5-3)",
                       example=["roadsim evaluate --policy bundled:pid_dp --seconds 5 --json out/evaluate.json "
                                "--plot-dir out"])
    add_settings(evaluate, EvaluateSettings)
    evaluate.add_argument("--json", metavar="PATH", help="write the results as JSON")
    evaluate.add_argument("--plot-dir", metavar="DIR", help="write the plots here (150 dpi PNG and SVG)")
    evaluate.add_argument("--quiet", action="store_true", help="no progress bar")
    _add_allow_faults(evaluate, True, True)
    evaluate.set_defaults(func=_evaluate)

    bench = command(sub, "bench", "plugin overhead, speed against the SciPy reference, road-run and env speed, "
                                  "the residual's training time (from its run's log)",
                    example=["roadsim bench --json out/bench.json"])
    bench.add_argument("--json", metavar="PATH", help="write the results as JSON")
    bench.add_argument("--steps", type=int, default=4000,
                       help="mj_step calls per timing of the single-actuator rigs")
    bench.add_argument("--rounds", type=int, default=25,
                       help="interleaved rounds of those rigs, the median ratio kept")
    bench.set_defaults(func=_bench)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Runs the command of ``argv``; an error is one line on stderr (``--debug``: the
    traceback), with exit status ``EXIT_BAD_INPUT`` (2) for bad input (ValueError,
    ImportError; a file: OSError) and ``EXIT_RUN_FAILED`` (1) for a run that failed
    (RuntimeError, the line saying "run failed")."""
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except (ValueError, OSError, ImportError, RuntimeError) as e:
        return _fail(args, e)


if __name__ == "__main__":
    sys.exit(main())
