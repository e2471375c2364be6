"""The inner-loop kinds a post can run natively: the one list of them.

Each kind is a word of the servo-actuator plugin's ``controller`` attribute
(``hydraulics/plugin/servo_actuator_schema.h``; checked against the built schema on
import) with the Python controller whose law the plugin runs and its human name. Every
list of controllers elsewhere (an option's choices, a table's columns, a sweep's grid, a
benchmark's baselines) is taken from ``NAMES`` (``tests/test_layout.py`` fails on a second
literal list).
"""

from __future__ import annotations

from dataclasses import dataclass

from roadsim.controllers.linear import PIDDeltaP
from roadsim.controllers.nlc import NLCPosition, ValveAwareNLC
from roadsim.hydraulics import schema


@dataclass(frozen=True)
class Kind:
    """An inner-loop kind.

    Attributes:
      name: the plugin's word for it.
      label: its human name, for legends and tables.
      law: the Python controller whose law the plugin runs (``controllers.native``).
    """

    name: str
    label: str
    law: type


BASELINE = "pid_dp"
"""The industry's loop, the reference of every reduction the experiments report."""

NONE = "none"
"""The plugin's word for no inner loop (an env's agent drives the valve current)."""

KINDS = {kind.name: kind for kind in (
    Kind(BASELINE, "PID+Delta p", PIDDeltaP),  # Eq D.19
    Kind("nlc", "NLC", NLCPosition),  # Eq 4.37, the thesis's position NLC
    Kind("nlc_valve", "valve-aware NLC", ValveAwareNLC),  # the NLC with its spool dynamics inverted
)}
"""The kinds by name: the baseline first, then the thesis's NLC and its valve-aware form."""

NAMES = tuple(KINDS)
"""The kinds' names, in ``KINDS``' order."""

LABELS = {name: kind.label for name, kind in KINDS.items()}
"""Human names of ``NAMES``, for legends and tables."""

_PLUGIN_WORDS = set(schema.SERVOACTUATOR_ATTRIBUTES["controller"].words) - {NONE}
if set(NAMES) != _PLUGIN_WORDS:
    raise ImportError(f"controllers.kinds lists {sorted(NAMES)}, the plugin's schema {sorted(_PLUGIN_WORDS)}: "
                      "rebuild the plugin (make test)")


def label(name: str) -> str:
    """The human name of the kind ``name``, or ``name`` itself for one that is none."""
    return LABELS.get(name, name)


def require(name: str, option: str = "controller") -> str:
    """``name`` if it is a kind, else ValueError naming ``option`` and the kinds."""
    if name not in KINDS:
        raise ValueError(f"{option} = {name!r}; allowed: {', '.join(NAMES)}")
    return name
