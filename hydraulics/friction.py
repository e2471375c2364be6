"""Piston friction, Eq 3.48, with the smooth sign and absolute value of Eq 4.47-4.48."""

from __future__ import annotations

import numpy as np


def smooth_sign(x, gamma: float):
    """sgn(x) ~ (2/pi) atan(gamma x), Eq 4.47; gamma = 0 gives the exact sign."""
    return np.sign(x) if gamma == 0 else (2 / np.pi) * np.arctan(gamma * x)


def friction_force(friction, v):
    """F_f(v) [N] of Eq 3.48; coefficients ``_up`` for v >= 0, ``_down`` for v < 0.

    F_f = F_v v + sgn(v) (F_c + (F_s - F_c) exp(-|v|/C_s)), with |v| ~ v sgn(v) (Eq 4.48)
    when ``friction.smoothing`` (gamma [s/m]) is positive.
    """
    v = np.asarray(v, dtype=float)
    up = v >= 0
    pick = lambda a, b: np.where(up, a, b)  # noqa: E731
    f_v = pick(friction.viscous_up, friction.viscous_down)
    f_c = pick(friction.coulomb_up, friction.coulomb_down)
    f_s = pick(friction.coulomb_up if friction.static_up is None else friction.static_up,
               friction.coulomb_down if friction.static_down is None else friction.static_down)
    c_s = pick(friction.stribeck_velocity_up, friction.stribeck_velocity_down)
    sgn = smooth_sign(v, friction.smoothing)
    abs_v = v * sgn if friction.smoothing > 0 else np.abs(v)
    with np.errstate(divide="ignore", invalid="ignore"):
        stribeck = np.where(c_s > 0, (f_s - f_c) * np.exp(-abs_v / np.where(c_s > 0, c_s, 1.0)), 0.0)
    return f_v * v + sgn * (f_c + stribeck)
