"""Training configurations against the wall time to the held-out road's target (issue 15).

Reads training runs (``roadsim train ... --minutes 10 --out DIR``, one folder each, or a
bundled run ``bundled:<name>``) and measures each at equal results: the wall time at
which its policy first lowered every post's plate error on the held-out road by
``--target-pct`` (30 %: the bundled PID+Delta p residual's claim), from its checkpoints
evaluated afterwards in step order (``train.heldout.curve``; the held-out road selects
nothing: ``policy.zip`` stays the validation road's choice), and what its kept policy
reached by the end. The wall time is the training's own clock (``eval/evaluations.npz``:
seconds since training started when the checkpoint's validation began; environment
construction, ``setup_s``, before it), beside the process's CPU time where the log has
it (on a shared machine the share it got). The evaluations are stored in each run's
``heldout/`` and read back (a bundled run keeps them without its checkpoints). Per run:
algorithm, library (stable-baselines3 on PyTorch, sbx on JAX), update-to-data ratio
(gradient steps per collected transition), agent steps and steps per second, minutes
and steps to the mark (and, with ``--every-checkpoint``, from when on every checkpoint
stayed at it), the kept policy's step and reductions; each evaluated checkpoint's and the
kept policy's held-out run with its ``termination_reason`` (and the base loop's), a run the
rig could not follow listed under the table with its reason; plots of the smallest
reduction on the held-out road and of the validation reward against wall time.
"""

from __future__ import annotations

import json
import pathlib
from dataclasses import dataclass

import numpy as np

from roadsim import plotting
from roadsim.controllers import kinds
from roadsim.roads.drive import SPEED_RANGE_MPH
from roadsim.roads.road_profile import WHEELS
from roadsim.experiments.protocol import Result
from roadsim.settings import SECONDS, Range, check_ranges, option
from roadsim.train import evaluation, heldout

LIBRARIES = {"sb3": "stable-baselines3", "sbx": "sbx (JAX)"}
POINT_KEYS = ("step", "wall_s", "reduction_pct", "reduction_pct_reason", "followed", "termination_reason",
              "base_termination_reason")
"""What a row keeps of each evaluated checkpoint (``heldout.curve``'s points; the reason
where its reductions are null)."""
REPORTS_FAULTS = True  # exit status 3 when a held-out run ended early (``ended_early``), unless --allow-faults
EXAMPLE = ("roadsim experiment training-study --runs runs/sac runs/ppo --json out/training-study.json "
           "--plot-dir out")


@dataclass(frozen=True)
class Settings:
    """Options of ``roadsim experiment training-study``."""

    runs: tuple[str, ...] = option(help="training run folders (roadsim train --out DIR) or bundled:<name>",
                                   metavar="DIR")
    target_pct: float = option(heldout.TARGET_PCT, "the mark: every post's held-out error lower by this much [%]",
                               allowed=Range(0.0, 100.0, low_open=True, high_open=True))
    speed_mph: float = option(35.0, "held-out road speed [mph]", allowed=SPEED_RANGE_MPH)
    road: str = option("default", "the held-out road ('default': the bundled 500 m IRI-170 road)")
    seconds: float | None = option(None, "only the held-out road's first seconds [s] (default: all)", allowed=SECONDS)
    every_checkpoint: bool = option(False, "evaluate every checkpoint, not only those up to the first at the mark")

    def __post_init__(self):
        check_ranges(self)  # the fewest seconds: each run's, at its agent rate (run_folder)
        evaluation.require_fixed_road(self.road)


def label(config: dict) -> str:
    """A run's configuration in words: algorithm, library, update-to-data ratio."""
    name = f"{config['algo'].upper()}, {LIBRARIES[config.get('backend', 'sb3')]}"
    utd = config.get("utd")
    return f"{name}, UTD {utd:g}" if utd is not None else name


def summary(curve: dict) -> dict:
    """The study's row of one run (``heldout.curve``)."""
    config, first, held, kept = curve["config"], curve["first_at_target"], curve["held_at_target"], curve["kept"]
    return {"run": curve["run"], "label": label(config), "base": config["base"], "algo": config["algo"],
            "backend": config.get("backend", "sb3"), "utd": config.get("utd"), "n_envs": config["n_envs"],
            "hyperparameters": config["hyperparameters"], "steps": config["timesteps"], "wall_s": config["wall_s"],
            "setup_s": config.get("setup_s"), "steps_per_s": config["timesteps"] / config["wall_s"],
            "target_pct": curve["target_pct"],
            "cpu_share": config["cpu_s"] / config["wall_s"] if "cpu_s" in config else None,
            "minutes_to_target": first["wall_s"] / 60 if first and first["wall_s"] is not None else None,
            "cpu_minutes_to_target": first["cpu_s"] / 60 if first and first["cpu_s"] is not None else None,
            "steps_to_target": first["step"] if first else None,
            "minutes_to_hold_target": held["wall_s"] / 60 if held and held["wall_s"] is not None else None,
            "steps_to_hold_target": held["step"] if held else None,
            "reduction_at_target_pct": first["reduction_pct"] if first else None,
            "kept_step": kept["step"], "kept_minutes": kept["wall_s"] / 60 if kept["wall_s"] is not None else None,
            **heldout.beside("kept_reduction_pct", kept, "reduction_pct"),
            **heldout.beside("kept_error_mm", kept, "error_mm"),
            **heldout.beside("base_error_mm", kept, "base_error_mm"),
            "kept_followed": kept["followed"],
            "kept_termination_reason": kept["termination_reason"],
            "kept_base_termination_reason": kept["base_termination_reason"],
            "not_followed_steps": curve["not_followed"]}


def run_folder(spec: str, settings: Settings) -> pathlib.Path:
    """The folder of ``spec`` (a run folder or ``bundled:<name>``), checked to hold what
    ``heldout.curve`` needs on the settings' road (``heldout.missing``) and, where
    checkpoints are to be evaluated, the library its policies load with; a one-line
    ValueError (ImportError) naming ``runs`` otherwise."""
    from roadsim.train.residual import algorithm_class

    path = evaluation.POLICY_DIR / spec.split(":", 1)[1] if spec.startswith("bundled:") else pathlib.Path(spec)
    config_file = path / "config.json"
    config = json.loads(config_file.read_text()) if config_file.is_file() else None
    if config is not None:  # the length first: a run too short has no stored evaluation either
        evaluation.check_length(settings.seconds, evaluation.agent_period(config))
    on = heldout.evaluated_on(settings.speed_mph, settings.road, settings.seconds)
    lacks = heldout.missing(path, **on)
    if lacks is not None:
        logs = sorted(evaluation.POLICY_DIR.glob("*/eval/evaluations.npz"))
        bundled = ", ".join(f"bundled:{p.parent.parent.name}" for p in logs)
        raise ValueError(f"runs = {spec!r}: {lacks}; allowed: a run folder (roadsim train --out DIR) with config.json, "
                         f"eval/evaluations.npz and checkpoints/, or a bundled run with stored held-out evaluations on "
                         f"these settings ({bundled or 'none'}; on {on})")
    if (path / "checkpoints").is_dir():
        algorithm_class(config["algo"], config.get("backend", "sb3"))
    return path


def run(settings: Settings, progress: bool = True) -> Result:
    folders = [run_folder(spec, settings) for spec in settings.runs]  # every run checked before any evaluation
    rows, traces = [], []
    for spec, run_dir in zip(settings.runs, folders):
        curve = heldout.curve(run_dir, settings.target_pct, every=settings.every_checkpoint, progress=progress,
                              speed_mph=settings.speed_mph, road=settings.road, seconds=settings.seconds)
        log = curve["log"]
        validation = {"timesteps": log["timesteps"], "reward": log["reward"], "wall_s": log["wall_s"],
                      "base_reward": curve["config"]["validation_base_reward"]}
        points = [{k: c[k] for k in POINT_KEYS if k in c} for c in curve["checkpoints"]]
        rows.append({**summary(curve), "run": spec, "checkpoints": points, "validation": validation})
        traces.append(curve)
    return Result({"target_pct": settings.target_pct, "speed_mph": settings.speed_mph, "road": settings.road,
                   "seconds": settings.seconds, "runs": rows}, traces)


def _pct(values: dict | None) -> str:
    """Reductions per post [%]; "-" for none, or for a post's None (a run with no metrics)."""
    return " / ".join("-" if values[w] is None else f"{values[w]:.0f}" for w in WHEELS) if values else "-"


def _ended(reason: str | None, base_reason: str | None) -> str:
    """How a held-out run the rig could not follow ended (``envs.task`` reasons)."""
    return ", ".join(f"{run} {r}" for run, r in (("residual", reason), ("base loop", base_reason)) if r is not None)


def _not_followed(row: dict) -> list[tuple[int | None, str]]:
    """(what, how) of each held-out run of a study's row the rig could not follow to the
    end (``envs.task`` reasons): an evaluated checkpoint by its step, then the kept policy
    (None), with how it ended (``_ended``)."""
    found = [(c["step"], _ended(c["termination_reason"], c["base_termination_reason"]))
             for c in row["checkpoints"] if not c["followed"]]
    if not row["kept_followed"]:
        found.append((None, _ended(row["kept_termination_reason"], row["kept_base_termination_reason"])))
    return found


def ended_early(result: Result) -> list[str]:
    """The held-out runs that ended early (the rig could not follow: ``envs.task``
    reasons), each as "RUN step N: how" or "RUN kept policy: how"; the command names them
    on stderr and exits with status 3 unless ``--allow-faults``."""
    return [f"{r['run']} {'kept policy' if step is None else f'step {step}'}: {how}"
            for r in result["runs"] for step, how in _not_followed(r)]


def table(result: Result) -> str:
    lines = [f"Held-out road ({result['road']}, {result['speed_mph']:g} mph): wall time to {result['target_pct']:g} % "
             "lower error at every post, and the kept policy (validation road's best) at the end",
             f"{'configuration':<36s} {'steps':>8s} {'steps/s':>8s} {'to mark [min]':>13s} {'at step':>8s} "
             f"{'holds from [min]':>16s} {'kept step':>9s} {'kept: reduction FL/FR/RR/RL [%]':>32s}"]
    for r in result["runs"]:
        to_mark = f"{r['minutes_to_target']:.1f}" if r["minutes_to_target"] is not None else (
            "not reached" if r["steps_to_target"] is None else "(no clock)")
        holds = f"{r['minutes_to_hold_target']:.1f}" if r["minutes_to_hold_target"] is not None else "-"
        lines.append(f"{r['label']:<36s} {r['steps']:8d} {r['steps_per_s']:8.0f} {to_mark:>13s} "
                     f"{r['steps_to_target'] if r['steps_to_target'] is not None else '-':>8} {holds:>16s} "
                     f"{r['kept_step']:9d} "
                     f"{_pct(r['kept_reduction_pct']):>32s}")
    for r in result["runs"]:
        cut = [f"{'the kept policy' if step is None else step} ({how})" for step, how in _not_followed(r)]
        if cut:
            lines.append(f"{r['label']}: the rig could not follow the held-out run of checkpoint(s) {', '.join(cut)} "
                         "to the end (not counted at the mark)")
    return "\n".join(lines)


def plots(result: Result, plot_dir) -> None:
    """The smallest reduction over the posts on the held-out road at each evaluated
    checkpoint (the kept policy marked) and the validation reward, against wall time; a
    held-out run without metrics (it ended before they start) has no point."""
    plt = plotting.pyplot()
    fig, (ax, av) = plt.subplots(1, 2, figsize=(12, 4.5))
    for r in result["runs"]:
        points = [c for c in r["checkpoints"] if c["wall_s"] is not None and None not in c["reduction_pct"].values()]
        line, = ax.plot([c["wall_s"] / 60 for c in points], [min(c["reduction_pct"].values()) for c in points],
                        "o-", ms=3, label=r["label"])
        if r["kept_minutes"] is not None and None not in r["kept_reduction_pct"].values():
            ax.plot(r["kept_minutes"], min(r["kept_reduction_pct"].values()), "*", ms=11, color=line.get_color())
        v = r["validation"]
        if v["wall_s"] is not None:
            av.plot(np.array(v["wall_s"]) / 60, v["reward"], "o-", ms=3, color=line.get_color(), label=r["label"])
    if result["runs"]:
        first = result["runs"][0]
        base = kinds.label(first["base"])
        av.axhline(first["validation"]["base_reward"], color="k", ls="--", lw=0.8, label=f"{base} alone")
    ax.axhline(result["target_pct"], color="k", ls="--", lw=0.8, label=f"the mark, {result['target_pct']:g} %")
    ax.plot([], [], "*", color="gray", ms=11, label="kept policy (best on the validation road)")
    ax.set(xlabel="training wall time [min]", ylabel="smallest reduction over the posts [%]",
           title=f"Held-out road, {result['speed_mph']:g} mph: plate error reduction")
    av.set(xlabel="training wall time [min]", ylabel="episode reward, validation road (4 s)",
           title="Validation road: learning curves")
    # the right panel's legend (its lower left corner in axes fractions) between the base
    # loop's line at the bottom and the learning curves above
    plotting.save(fig, pathlib.Path(plot_dir) / "training_study.png", [ax, av], legend_loc=("best", (0.4, 0.12)))
