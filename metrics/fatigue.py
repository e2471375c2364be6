"""Relative fatigue damage of a load history: rainflow counting (ASTM E1049-85, Clause
5.4.4, by the kept library ``rainflow``) and Basquin's law.

A cycle of range S costs 1 / N(S) of the life under Basquin's S-N curve N S^m = const, so
by Miner's rule a history's damage is proportional to the **pseudo-damage**

    D = sum_i n_i S_i^m,

S_i the rainflow ranges (peak to valley, not amplitudes) and n_i their counts, where a
half cycle (ASTM E1049 5.4.4: a range of the residue, counted from an end) counts 0.5.
D is in the signal's unit to the power m; only ratios of D mean anything (the S-N curve's
constant drops out), e.g. rig against road for the same channel. m = 5 is the common
exponent for steel structures in vehicle durability (welded joints 3, unwelded 5-8).
"""

from __future__ import annotations

import numpy as np
import rainflow

BASQUIN_EXPONENT = 5.0
"""Default Basquin exponent m."""


def cycles(signal) -> list[tuple[float, float]]:
    """Rainflow ranges and their counts (0.5 for a half cycle), ASTM E1049-85 5.4.4."""
    x = np.asarray(signal, dtype=float)
    if x.ndim != 1 or not np.all(np.isfinite(x)):
        raise ValueError("signal: a 1-D array of finite numbers")
    return [(float(s), float(n)) for s, n in rainflow.count_cycles(x)]


def pseudo_damage(signal, m: float = BASQUIN_EXPONENT) -> float:
    """D = sum n_i S_i^m over the rainflow cycles of ``signal`` (module docstring)."""
    if not (np.isfinite(m) and m > 0):
        raise ValueError(f"m = {m!r}; allowed: a Basquin exponent > 0")
    return float(sum(n * s**m for s, n in cycles(signal)))
