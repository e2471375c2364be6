"""Every numeric option of every command, generated from the registry: bad values are one
line naming the option with exit status 2, allowed ones make the settings.

For each int or float option (or a tuple of them) of every command of
``roadsim.commands.REGISTRY`` the command line is tried with each of ``VALUES``, through
``roadsim.cli.main`` with every command's ``run`` replaced by one that returns 0: the
parser, ``settings_from`` (the declared ``Range``) and the settings' own checks run as
they do on the command line, the command's work does not. A value the option's range
allows must make the settings (exit status 0, nothing on stderr); any other must exit
with status 2 and one line on stderr naming the option. Each case has a time limit
(``LIMIT_S``), so a value that hangs fails instead of stalling the suite.
"""

from __future__ import annotations

import dataclasses
import math
import signal

import pytest

from roadsim import cli
from roadsim.commands import REGISTRY
from roadsim.commands.protocol import Command
from roadsim.experiments import road
from roadsim.settings import number_type, options

VALUES = ("nan", "inf", "-inf", "1e308", "-1e308", "0", "-1", "text")
"""What every numeric option is tried with."""

LIMIT_S = 10
"""Seconds a case may take (making the settings of one command line: milliseconds)."""

TEXT = {"profile": "default", "out": "x.drv", "policy": "bundled:pid_dp", "runs": "runs/sac"}
"""A value of each required text option of a command with numeric options (any text
its settings take without looking at a file)."""

NUMERIC = [(path, f, number_type(annotation)) for path, entry in REGISTRY.items() if isinstance(entry, Command)
           for f, annotation in options(entry.settings) if number_type(annotation)]
"""(command path, field, int or float) of every numeric option."""


def _flag(f: dataclasses.Field) -> str:
    return "--" + f.name.replace("_", "-")


def _required(path: str) -> list[str]:
    """The command line of ``path`` with each required option given: its first choice, a
    ``TEXT``, or the lowest number its range allows."""
    argv = path.split()
    for f, annotation in options(REGISTRY[path].settings):
        if f.default is not dataclasses.MISSING:
            continue
        allowed = f.metadata["allowed"]
        value = (f.metadata["choices"][0] if "choices" in f.metadata else TEXT[f.name] if f.name in TEXT
                 else str(allowed.low + (1 if allowed.low_open else 0)))
        argv += [value] if f.metadata["positional"] else [_flag(f), value]
    return argv


def _parsed(value: str, kind: type):
    """``value`` as the parser reads it for ``kind``, or None where it refuses it."""
    try:
        return kind(value)
    except ValueError:
        return None


@pytest.fixture
def stubbed(monkeypatch, tmp_path):
    """``cli.main`` whose commands make their settings but run nothing, in ``tmp_path``."""
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(cli, "REGISTRY", {path: dataclasses.replace(e, run=lambda settings: 0)
                                          if isinstance(e, Command) else e for path, e in REGISTRY.items()})

    def timeout(signum, frame):
        raise TimeoutError(f"a case took over {LIMIT_S} s")

    previous = signal.signal(signal.SIGALRM, timeout)
    yield
    signal.alarm(0)
    signal.signal(signal.SIGALRM, previous)


def test_every_numeric_option_declares_a_finite_range_holding_its_default():
    for path, f, kind in NUMERIC:
        allowed = f.metadata["allowed"]
        assert allowed is not None, f"{path} {_flag(f)} declares no range"
        if kind is float:  # 1e308 and -1e308 refused
            assert allowed.low is not None and allowed.high is not None, f"{path} {_flag(f)}: {allowed}"
        default = f.default
        for v in default if isinstance(default, tuple) else (default,):
            if v is not None and v is not dataclasses.MISSING:
                assert allowed.allows(v, kind is int), f"{path} {_flag(f)}: default {v} outside {allowed}"


@pytest.mark.parametrize("path,field,kind,value", [(p, f, k, v) for p, f, k in NUMERIC for v in VALUES],
                         ids=lambda x: x.name if isinstance(x, dataclasses.Field) else getattr(x, "__name__", None))
def test_a_value_is_refused_in_one_line_naming_the_option_or_allowed(stubbed, capsys, path, field, kind, value):
    argv = _required(path) + [_flag(field), value]
    signal.alarm(LIMIT_S)
    try:
        status = cli.main(argv)
    except SystemExit as e:  # the parser's own refusals
        status = e.code
    finally:
        signal.alarm(0)
    err = capsys.readouterr().err
    parsed = _parsed(value, kind)
    if parsed is not None and field.metadata["allowed"].allows(parsed, kind is int):
        assert (status, err) == (0, ""), argv
    else:
        assert status == 2, argv
        assert len(err.splitlines()) == 1, err
        assert _flag(field) in err, err


def test_a_library_call_is_checked_against_the_same_range():
    with pytest.raises(ValueError, match=r"^speed_mph = 200; allowed: a finite number >= 1 and <= 150 \[mph\]$"):
        road.Settings(controller="nlc", speed_mph=200.0)
    with pytest.raises(ValueError, match=r"^plant_friction = inf; allowed: a finite number > -1 and <= 10$"):
        road.Settings(controller="nlc", plant_friction=math.inf)
