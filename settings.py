"""Settings dataclasses: a frozen dataclass whose fields, made with ``option``, are the
options of a command, an experiment or a sweep target.

A field made with ``option`` carries what the command line shows of it (help text with
its unit, choices, metavar, whether it is positional) and whether it names an output
path. A field whose type is itself a settings dataclass stands for that dataclass's
fields (``options``): a command's settings hold the settings of what it runs (a
``TrainSettings``, an experiment's ``Settings``) beside its own options.

This module is at the bottom of the layers (it imports nothing of roadsim), so that the
training settings (``roadsim.train.settings``), the experiments and the commands declare
their options with the one ``option``.
"""

from __future__ import annotations

import dataclasses
import typing


def option(default=dataclasses.MISSING, help: str = "", output: bool = False, positional: bool = False,
           excludes: str | None = None, **argparse):
    """A settings field: its default (none: a required option), help text (with the
    unit), whether it is an output path (``output``: checked before the run), whether it
    is the command's positional argument (``positional``: optional where it has a
    default), the option it may not be given with (``excludes``: that option's name, a
    one-line error when both are given) and further argparse keywords (``choices``,
    ``metavar``)."""
    return dataclasses.field(default=default, metadata={"help": help, "output": output, "positional": positional,
                                                        "excludes": excludes, **argparse})


def argparse_keywords(field: dataclasses.Field) -> dict:
    """The argparse keywords of an ``option`` field: its metadata but for ``option``'s own."""
    return {k: v for k, v in field.metadata.items() if k not in ("help", "output", "positional", "excludes")}


def options(settings_type) -> list[tuple[dataclasses.Field, object]]:
    """The option fields of ``settings_type`` with their annotations, in order: its own,
    and in place of a field whose type is a settings dataclass, that one's."""
    hints = typing.get_type_hints(settings_type)
    found = []
    for f in dataclasses.fields(settings_type):
        found += options(hints[f.name]) if dataclasses.is_dataclass(hints[f.name]) else [(f, hints[f.name])]
    return found


def output_paths(settings) -> dict[str, str]:
    """The output paths ``settings`` names: ``{field: path}`` of its ``output`` fields set
    (a nested settings dataclass's included)."""
    paths = {}
    for f in dataclasses.fields(settings):
        value = getattr(settings, f.name)
        if dataclasses.is_dataclass(value):
            paths.update(output_paths(value))
        elif f.metadata.get("output") and value:
            paths[f.name] = value
    return paths
