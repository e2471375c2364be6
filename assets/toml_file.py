"""TOML input files (vehicle files, rig files) read with one-line errors.

``parse`` reads the text with the standard ``tomllib`` (a syntax error names its line);
``Reader`` indexes the file's lines by table and key and refuses a bad value in one
``ValueError`` line ``FILE:LINE: TABLE.KEY = VALUE: what is allowed``.
"""

from __future__ import annotations

import difflib
import math
import pathlib
import re
import tomllib

_HEADER = re.compile(r"^\s*(\[\[?)\s*([A-Za-z0-9_.\- ]+?)\s*\]\]?\s*(#.*)?$")
_KEY = re.compile(r"^\s*([A-Za-z0-9_\-]+)\s*=")
_RULES = {"positive": " > 0", "nonnegative": " >= 0", "any": ""}


def read(path, what: str) -> str:
    """The text of the ``what`` file (e.g. "vehicle") at ``path``; ValueError naming it."""
    try:
        return pathlib.Path(path).read_text(encoding="utf-8")
    except OSError as e:
        raise ValueError(f"{path}: cannot read the {what} file: {e.strerror}") from None


def parse(text: str, source: str) -> dict:
    """The TOML ``text`` as a dict; ValueError ``SOURCE:LINE: not TOML: ...``."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        line = re.search(r"line (\d+)", str(e))
        where = f"{source}:{line.group(1)}" if line else source
        raise ValueError(f"{where}: not TOML: {e}") from None


class Reader:
    """Validation with the line of each key: the file's lines are indexed by table
    (``("body",)``, ``("posts", "FL")``; the k-th table of an array ``[[axles]]`` is
    ``("axles", k)``, its sub-tables ``("axles", k, "left")``) and key."""

    def __init__(self, text: str, source: str):
        self.source = source
        self.lines: dict[tuple, int] = {}
        table: tuple = ()
        counts: dict[str, int] = {}  # tables so far of each array of tables
        for n, line in enumerate(text.splitlines(), start=1):
            header = _HEADER.match(line)
            if header:
                parts = tuple(p.strip() for p in header.group(2).split("."))
                if header.group(1) == "[[" and len(parts) == 1:
                    counts[parts[0]] = counts.get(parts[0], -1) + 1
                    table = (parts[0], counts[parts[0]])
                elif parts[0] in counts and len(parts) == 2:
                    table = (parts[0], counts[parts[0]], parts[1])
                else:
                    table = parts
                self.lines.setdefault((table, None), n)
                continue
            key = _KEY.match(line)
            if key:
                self.lines.setdefault((table, key.group(1)), n)

    # ---- errors
    def _where(self, table: tuple, key: str | None) -> str:
        line = self.lines.get((table, key)) or self.lines.get((table, None))
        return f"{self.source}:{line}" if line else self.source

    @staticmethod
    def _path(table: tuple, key: str | None) -> str:
        name = "".join(f"[{p}]" if isinstance(p, int) else (f".{p}" if i else p) for i, p in enumerate(table))
        return f"{name}.{key}" if name and key else (name or key or "")

    def fail(self, table: tuple, key: str | None, problem: str, value=None) -> ValueError:
        shown = "" if value is None else f" = {value!r}"
        return ValueError(f"{self._where(table, key)}: {self._path(table, key)}{shown}: {problem}")

    # ---- typed values
    def known(self, table: tuple, data: dict, allowed) -> None:
        for key in data:
            if key not in allowed:
                near = difflib.get_close_matches(key, allowed, n=1)
                hint = f"did you mean {near[0]!r}?" if near else f"known keys: {', '.join(allowed)}"
                raise self.fail(table, key, f"unknown key ({hint})")

    def number(self, table: tuple, data: dict, key: str, rule: str, unit: str, default=None) -> float | None:
        """``data[key]`` as a float: ``rule`` "positive" (> 0), "nonnegative" (>= 0) or "any"."""
        if key not in data:
            if default is not None:
                return default
            raise self.fail(table, key, f"missing (a number{_RULES[rule]} in {unit})")
        value = data[key]
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise self.fail(table, key, f"must be a finite number{_RULES[rule]} in {unit}", value)
        if (rule == "positive" and value <= 0) or (rule == "nonnegative" and value < 0):
            raise self.fail(table, key, f"must be{_RULES[rule]} ({unit})", value)
        return float(value)

    def string(self, table: tuple, data: dict, key: str, choices=None) -> str:
        if key not in data:
            raise self.fail(table, key, "missing (a string" + (f": {' | '.join(choices)})" if choices else ")"))
        value = data[key]
        if not isinstance(value, str) or (choices and value not in choices):
            allowed = f"one of {' | '.join(choices)}" if choices else "a string"
            raise self.fail(table, key, f"must be {allowed}", value)
        return value

    def subtable(self, table: tuple, data: dict, key: str) -> dict:
        if key not in data:
            raise self.fail(table, key, f"missing: a [{self._path(table, key)}] table")
        if not isinstance(data[key], dict):
            raise self.fail(table, key, "must be a table", data[key])
        return data[key]
