"""What an experiment module of ``roadsim experiment`` is, and the pieces all of them use.

An experiment module ``roadsim.experiments.<name>`` (command ``<name>`` with "_" as "-")
has

* a docstring: its first line is the command's help, the whole of it its description;
* ``Settings``: a frozen dataclass whose fields, made with ``roadsim.settings.option``,
  are the command's options (``--<field>`` with "_" as "-"; a field without default is a
  required option);
* ``run(settings, progress=True) -> Result``: runs the experiment, a progress bar on
  stderr unless ``progress`` is False;
* ``table(result) -> str``: what the console prints;
* optionally ``plots(result, plot_dir)``: writes PNG plots (``roadsim.plotting``);
* optionally ``outputs(result, settings, progress) -> list[str]``: writes the files its
  settings ask for (a video; their fields made with ``option(..., output=True)``, checked
  before the run), after the JSON and the plots; returns what it wrote;
* optionally ``EXAMPLE``: the command line its help shows (default: the command with
  ``--json`` and ``--plot-dir``), for a command with required options;
* optionally ``REPORTS_FAULTS = True``: its records hold runs' ``faults``
  (``runs.road_evaluation.Faults``), and the command exits with status 3 after writing
  its JSON when a run touched an end stop, unless ``--allow-faults``; with it optionally
  ``ended_early(result) -> list[str]``: the runs that ended early ("RUN: how"), which do
  the same.

Its command (``roadsim.commands.experiment``) is made from these, with the options every
experiment takes (``--json``, ``--quiet``; ``--plot-dir``, ``--allow-faults`` where they
apply).
"""

from __future__ import annotations

import json
import math

EXIT_RUN_FAILED = 1
"""Exit status of a run that failed or did not do what it was asked (the rig diverged, an
integration or a solver failed, a replication stopped by a drive beyond the rig's
limits): not bad input."""

EXIT_BAD_INPUT = 2
"""Exit status of bad input (a ``ValueError``: a parameter, a file's content, a path;
``OSError``: a file; ``ImportError``: an option needing a missing extra, or a broken
install), as argparse's usage errors."""

EXIT_END_STOP = 3
"""Exit status of a command whose run touched an end stop or ended early (without
``--allow-faults``), after its JSON is written."""

EXIT_NOT_CONVERGED = 4
"""Exit status of a replication that did not meet its criteria within ``--iterations``,
after its JSON is written."""

EXIT_INTERRUPTED = 130
"""Exit status of a command stopped by Ctrl-C (SIGINT): 128 + 2, as a shell's."""

EXIT_TERMINATED = 143
"""Exit status of a command stopped by SIGTERM: 128 + 15, as a shell's."""


class Result(dict):
    """An experiment's record: this mapping, JSON-ready (str keys; numbers, strings,
    booleans, None, lists and dicts; a NaN or infinity made None with its reason beside,
    ``json_ready``).

    Attributes:
      traces: what ``plots`` and ``outputs`` draw besides the record (time series; not part
        of the record).
      exit_status: the command's exit status once the record is written: 0, or
        ``EXIT_RUN_FAILED`` for a run that did not do what it was asked (e.g. a replication
        stopped by a drive beyond the rig's limits), ``EXIT_NOT_CONVERGED`` for one that did
        not converge.
      message: with a non-zero ``exit_status``, the one line the command prints on stderr.
    """

    def __init__(self, record: dict, traces=None, exit_status: int = 0, message: str | None = None):
        super().__init__(json_ready(record))
        json.dumps(self, allow_nan=False)
        self.traces = traces
        self.exit_status = exit_status
        self.message = message


def json_ready(value, reason: str = "not a finite number"):
    """``value`` (nested dicts, lists, tuples, numbers) with every NaN or infinity as None
    (JSON null), and beside each such entry of a dict the key ``<key>_reason``: ``reason``
    and the value (for a list: which indices)."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        out = {}
        for key, v in value.items():
            out[key] = json_ready(v, reason)
            if isinstance(v, float) and not math.isfinite(v):
                out[f"{key}_reason"] = f"{reason} ({v!r})"
            elif isinstance(v, (list, tuple)):
                bad = [k for k, x in enumerate(v) if isinstance(x, float) and not math.isfinite(x)]
                if bad:
                    out[f"{key}_reason"] = f"{reason} at indices {bad[:10]}{' ...' if len(bad) > 10 else ''}"
        return out
    if isinstance(value, (list, tuple)):
        return [json_ready(v, reason) for v in value]
    return value


def columns(rows: list[dict], keys: list[str]) -> str:
    """``rows`` as a fixed-width table of ``keys`` (24 characters a column; floats to 4
    significant digits)."""
    lines = ["  ".join(f"{k:>24s}" for k in keys)]
    for row in rows:
        cells = []
        for k in keys:
            v = row.get(k)
            cells.append(f"{v:24.4g}" if isinstance(v, float) else f"{str(v):>24s}")
        lines.append("  ".join(cells))
    return "\n".join(lines)
