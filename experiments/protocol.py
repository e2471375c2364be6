"""What an experiment module of ``roadsim experiment`` is, and the pieces all of them use.

An experiment module ``roadsim.experiments.<name>`` (command ``<name>`` with "_" as "-")
has

* a docstring: its first line is the command's help, the whole of it its description;
* ``Settings``: a frozen dataclass whose fields, made with ``option``, are the command's
  options (``--<field>`` with "_" as "-"; a field without default is a required option);
* ``run(settings, progress=True) -> Result``: runs the experiment, a progress bar on
  stderr unless ``progress`` is False;
* ``table(result) -> str``: what the console prints;
* optionally ``plots(result, plot_dir)``: writes PNG plots (``roadsim.plotting``).
"""

from __future__ import annotations

import dataclasses
import json


def option(default=dataclasses.MISSING, help: str = "", **argparse):
    """A ``Settings`` field: its default (none: a required option), help text, and further
    argparse keywords (``choices``, ``metavar``)."""
    return dataclasses.field(default=default, metadata={"help": help, **argparse})


class Result(dict):
    """An experiment's record: this mapping, JSON-ready (str keys; numbers, strings,
    booleans, None, lists and dicts; no NaN or infinity, refused when it is made).

    Attributes:
      traces: what ``plots`` draws besides the record (time series; not part of the record).
      files: paths ``run`` wrote besides, as its settings asked (e.g. a video).
      exit_status: the command's exit status once the record is written: 0, or 1 for a
        run that did not do what it was asked (e.g. a replication the rig could not follow).
    """

    def __init__(self, record: dict, traces=None, files=(), exit_status: int = 0):
        super().__init__(record)
        json.dumps(self, allow_nan=False)
        self.traces = traces
        self.files = list(files)
        self.exit_status = exit_status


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
