"""Servovalve current saturation and spool dynamics, Eq 3.44 and Eq 4.1."""

from __future__ import annotations

import numpy as np


def effective_current(valve, current):
    """i_v - i_voff after saturation at +-i_max [A]; non-finite currents count as 0 (as in the plugin)."""
    current = np.where(np.isfinite(current), current, 0.0)
    return np.clip(current, -valve.current_max, valve.current_max) - valve.current_offset


def spool_acceleration(valve, x_v, v_v, current):
    """x_v'' of Eq 3.44 in state form [m/s^2]: w^2 (G_v i - x_v) - 2 zeta w v_v."""
    w = 2 * np.pi * valve.frequency
    return w**2 * (valve.gain * effective_current(valve, current) - x_v) - 2 * valve.damping * w * v_v
