"""Settings dataclasses: a frozen dataclass whose fields, made with ``option``, are the
options of an experiment, a sweep target or a command.

A field made with ``option`` carries what the command line shows of it (help text with
its unit, choices, metavar) and whether it names an output path.

This module is at the bottom of the layers (it imports nothing of roadsim), so that the
training settings (``roadsim.train``) and the experiments declare their options with the
one ``option``.
"""

from __future__ import annotations

import dataclasses


def option(default=dataclasses.MISSING, help: str = "", output: bool = False, **argparse):
    """A settings field: its default (none: a required option), help text (with the
    unit), whether it is an output file's path (checked before the run), and further
    argparse keywords (``choices``, ``metavar``)."""
    return dataclasses.field(default=default, metadata={"help": help, "output": output, **argparse})


def output_paths(settings) -> dict[str, str]:
    """The output files ``settings`` names: ``{field: path}`` of its ``output`` fields set."""
    return {f.name: getattr(settings, f.name) for f in dataclasses.fields(settings)
            if f.metadata.get("output") and getattr(settings, f.name)}
