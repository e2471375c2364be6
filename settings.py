"""Settings dataclasses: a frozen dataclass whose fields, made with ``option``, are the
options of a command, an experiment or a sweep target.

A field made with ``option`` carries what the command line shows of it (help text with
its unit, choices, metavar, whether it is positional), whether it names an output path
and, for a number (or a tuple of numbers), its allowed ``Range``: declared once, checked
by ``check_range`` (the command line's ``settings_from`` before the settings are made,
a settings dataclass's ``__post_init__`` first, ``check_ranges``). A field whose type is itself a settings dataclass stands for that dataclass's
fields (``options``): a command's settings hold the settings of what it runs (a
``TrainSettings``, an experiment's ``Settings``) beside its own options.

This module is at the bottom of the layers (it imports nothing of roadsim), so that the
training settings (``roadsim.train.settings``), the experiments and the commands declare
their options with the one ``option``.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
import re
import types
import typing
from dataclasses import dataclass


@dataclass(frozen=True)
class Range:
    """The values a numeric option allows: from ``low`` to ``high`` (None: unbounded), each
    end included unless ``low_open`` / ``high_open``; a float must be finite too."""

    low: float | None = None
    high: float | None = None
    low_open: bool = False
    high_open: bool = False

    def allows(self, value, integer: bool = False) -> bool:
        """Whether ``value`` lies in the range: a number (an int where ``integer``), a
        float finite."""
        if isinstance(value, bool) or not isinstance(value, numbers.Integral if integer else numbers.Real):
            return False
        if not math.isfinite(value):
            return False
        return ((self.low is None or (value > self.low if self.low_open else value >= self.low))
                and (self.high is None or (value < self.high if self.high_open else value <= self.high)))

    def describe(self, integer: bool = False) -> str:
        """The range in words: "an integer >= 0", "a finite number > 0 and <= 10"."""
        ends = [f"{'>' if self.low_open else '>='} {_number(self.low)}"] if self.low is not None else []
        ends += [f"{'<' if self.high_open else '<='} {_number(self.high)}"] if self.high is not None else []
        return " ".join(["an integer" if integer else "a finite number", " and ".join(ends)]).strip()

    def check(self, value, name: str, unit: str = "", integer: bool = False) -> None:
        """Raises ValueError (one line: ``name``, the value, the range with ``unit``) unless
        the range allows ``value`` (an int where ``integer``)."""
        if not self.allows(value, integer):
            raise ValueError(f"{name} = {_number(value)}; allowed: {self.describe(integer)}"
                             + (f" [{unit}]" if unit else ""))


SECONDS = Range(0.0, 86_400.0, low_open=True)
"""[s] A run's or a road's length: more than none, at most a day (a 180 km road at 35 mph
is 3.2 h; beyond a day the samples of a 5 kHz run outgrow a machine's memory)."""

SEED = Range(0)
"""A random seed: an integer >= 0 (what NumPy's ``SeedSequence`` takes)."""


def _number(value) -> str:
    """A number as typed: 35, 0.1, 1e+308, nan (a float's trailing ".0" dropped)."""
    return str(value).removesuffix(".0") if isinstance(value, float) else str(value)


def option(default=dataclasses.MISSING, help: str = "", output: bool = False, positional: bool = False,
           excludes: str | None = None, allowed: Range | None = None, **argparse):
    """A settings field: its default (none: a required option), help text (with the
    unit, "[mph]"), whether it is an output path (``output``: checked before the run),
    whether it is the command's positional argument (``positional``: optional where it
    has a default), the option it may not be given with (``excludes``: that option's
    name, a one-line error when both are given), the ``Range`` a number (each of a tuple
    of numbers) must lie in (``allowed``; every numeric option declares one) and further
    argparse keywords (``choices``, ``metavar``)."""
    return dataclasses.field(default=default, metadata={"help": help, "output": output, "positional": positional,
                                                        "excludes": excludes, "allowed": allowed, **argparse})


OWN_KEYWORDS = ("help", "output", "positional", "excludes", "allowed")
"""``option``'s own metadata, not argparse's."""


def argparse_keywords(field: dataclasses.Field) -> dict:
    """The argparse keywords of an ``option`` field: its metadata but for ``option``'s own."""
    return {k: v for k, v in field.metadata.items() if k not in OWN_KEYWORDS}


def unit(field: dataclasses.Field) -> str:
    """The unit of an ``option`` field: the last "[...]" of its help text ("" if none)."""
    found = re.findall(r"\[([^\]]+)\]", field.metadata.get("help", ""))
    return found[-1] if found else ""


def number_type(annotation) -> type | None:
    """int or float where ``annotation`` is one, optional (X | None) or a tuple of it;
    else None."""
    if typing.get_origin(annotation) in (types.UnionType, typing.Union):
        annotation = next(a for a in typing.get_args(annotation) if a is not type(None))
    if typing.get_origin(annotation) is tuple:
        annotation = typing.get_args(annotation)[0]
    return annotation if annotation in (int, float) else None


def check_range(field: dataclasses.Field, annotation, value, name: str) -> None:
    """Raises ValueError (one line naming ``name``, the value and the field's ``Range``
    with its unit) unless ``value`` (None: not given; a tuple: each element) lies in the
    range the field declares (none declared: nothing to check); ``annotation`` is the
    field's type."""
    allowed = field.metadata.get("allowed")
    if allowed is None or value is None:
        return
    for v in value if isinstance(value, (tuple, list)) else (value,):
        allowed.check(v, name, unit(field), number_type(annotation) is int)


def check_ranges(settings) -> None:
    """``check_range`` of each of ``settings``' own fields, named by the field: a settings
    dataclass's ``__post_init__`` calls it first, so no other check sees a value out of
    its range (a library call, a sweep's case)."""
    hints = typing.get_type_hints(type(settings))
    for f in dataclasses.fields(settings):
        check_range(f, hints[f.name], getattr(settings, f.name), f.name)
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
