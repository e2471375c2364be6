"""``roadsim sweep``: an experiment, evaluate or train over a grid or random sample of its
settings (``roadsim.experiments.sweep``), and ``run_cases``, the one way a command runs a
sweep's cases (``roadsim train --seeds`` too).

``--out`` is the sweep's results folder, which a rerun finishes: it is not an
``output`` path tried before the run (trying it would make it before the spec is read),
it is tried (``check_output``) once the spec is read.
"""

from __future__ import annotations

import pathlib
import sys
from dataclasses import dataclass

from roadsim.commands.protocol import (
    Command,
    allow_faults_option,
    check_output,
    interrupted_status,
    json_option,
    marked_failed,
    quiet_option,
    require_followed,
    require_integrated,
    write_json,
)
from roadsim.experiments import sweep
from roadsim.settings import option

@dataclass(frozen=True, kw_only=True)
class Settings:
    """The options of ``roadsim sweep``."""

    spec: str | None = option(None, "a TOML spec or a bundled spec's name (--list)", positional=True, metavar="SPEC")
    list: bool = option(False, "the bundled specs")
    address: str | None = option(None, "a Ray cluster's address (default: ray.init() on this machine)",
                                 metavar="ADDR")
    serial: bool = option(False, "the cases one after another in this process, without Ray")
    out: str | None = option(None, "results folder; a rerun finishes what is missing (default "
                                   "results/sweeps/<name>)", metavar="DIR")
    overwrite: bool = option(False, "run this spec into an --out folder that holds another spec's results (its "
                                    "spec.toml and table replaced; the other cases' files stay)")
    json: str | None = json_option("every case's settings, hash, metrics and wall time")
    quiet: bool = quiet_option()
    allow_faults: bool = allow_faults_option()


def run_cases(spec: sweep.Spec, out, *, address: str | None, serial: bool, progress: bool, json_path=None,
              overwrite: bool = False):
    """Runs ``spec``'s missing cases into ``out`` (on Ray at ``address``, or ``serial``ly in
    this process; ``overwrite``: into a folder of another spec's results), writes the
    summary JSON to ``json_path`` and the plots; the results."""
    results = sweep.run(spec, out, address=address, serial=serial, progress=progress, overwrite=overwrite)
    for line in results.damaged:
        print(f"a damaged case file, run again: {line}", file=sys.stderr)
    print(f"{len(results.records)} of {len(spec.cases)} cases in {results.table_path}")
    for path in sweep.plots(results):
        print(f"wrote {path} (and .svg)")
    if json_path:
        done = [results.records[c.hash] for c in spec.cases if c.hash in results.records]
        write_json(marked_failed({"spec": spec.name, "target": spec.target.name, "table": str(results.table_path),
                                  "cases": [{k: v for k, v in r.items() if k != "record"} for r in done]},
                                 {f"case {r['hash']}": r["record"] for r in done}), json_path)
    return results


def run(settings: Settings) -> int:
    """``--list``, or runs the spec: on Ctrl-C or SIGTERM (``interrupted_status``) the
    finished cases are kept and the same command finishes the rest; else
    ``require_integrated``'s refusal where a case's run could not be integrated, then
    ``require_followed``'s where one touched an end stop or ended early (unless
    ``--allow-faults``)."""
    if settings.list:
        for name, path in sweep.bundled().items():
            spec = sweep.Spec.load(str(path))
            print(f"{name:18s} {spec.target.name:12s} {len(spec.cases):3d} cases  {spec.description.splitlines()[0]}")
        return 0
    if settings.spec is None:
        raise ValueError("SPEC: a TOML file or a bundled spec (roadsim sweep --list)")
    spec = sweep.Spec.load(settings.spec)
    sweep.check_installed(settings.serial)
    out = settings.out or pathlib.Path("results", "sweeps", spec.name)
    check_output("--out", out, folder=True)
    try:
        results = run_cases(spec, out, address=settings.address, serial=settings.serial, progress=not settings.quiet,
                            json_path=settings.json, overwrite=settings.overwrite)
    except KeyboardInterrupt as e:
        print(f"roadsim sweep: interrupted; the finished cases are in {out}, the same command finishes the rest",
              file=sys.stderr)
        return interrupted_status(e)
    records = {r["hash"]: r["record"] for r in results.records.values()}
    require_integrated(records)
    ended = [f"case {h}: {line}" for h, record in records.items()
             for line in (spec.target.ended_early(record) if spec.target.ended_early else ())]
    require_followed(records, ended, settings.allow_faults)
    return 0


COMMAND = Command("an experiment, evaluate or train over a grid or random sample of its settings, each case a Ray "
                  "task (extra 'distributed')", Settings, run,
                  ("roadsim sweep --list", "roadsim sweep spool-sweep --serial --out results/sweeps/spool"),
                  sweep.__doc__)
