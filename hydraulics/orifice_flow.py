"""Orifice flow of the servovalve lands, Eq 3.39-3.43, with a laminar transition region.

Same law as the plugin (``plugin/orifice_flow.h``): q = K * sg(opening) * r(dp) with
r(dp) = sgn(dp) sqrt(|dp|) for |dp| >= dp_t and the C1 odd cubic
r(dp) = dp (5 - (dp/dp_t)^2) / (4 sqrt(dp_t)) below it. Pressures in Pa, flows in m^3/s.
"""

from __future__ import annotations

import numpy as np


def signed_root(dp, transition_pressure: float):
    """Regularised sgn(dp) sqrt(|dp|) [sqrt(Pa)]."""
    dp = np.asarray(dp, dtype=float)
    a = np.abs(dp)
    cubic = 0.25 * dp / np.sqrt(transition_pressure) * (5.0 - (dp / transition_pressure) ** 2)
    return np.where(a >= transition_pressure, np.sign(dp) * np.sqrt(a), cubic)


def sg(x):
    """sg(x) of Eq 3.41: x for x >= 0, else 0."""
    return np.maximum(x, 0.0)


def port_flows(valve, x_v, p_b, p_t, p_s, p_r):
    """(q_b, q_t) of Eq 3.39-3.40: flow into the bottom and out of the top chamber [m^3/s].

    ``valve`` is a ``ServovalveParams``; x_v is the spool position [m].
    """
    k, u, dpt = valve.kv, valve.lap, valve.transition_pressure
    q_b = (k[0] * sg(x_v + u[0]) * signed_root(p_s - p_b, dpt)
           - k[1] * sg(-x_v + u[1]) * signed_root(p_b - p_r, dpt))
    q_t = (k[2] * sg(x_v + u[2]) * signed_root(p_t - p_r, dpt)
           - k[3] * sg(-x_v + u[3]) * signed_root(p_s - p_t, dpt))
    return q_b, q_t


def valve_port_flows(valve, x_v, p_b, p_t, p_s, p_r):
    """(q_S, q_R): flow drawn from the supply port (orifices 1 and 4) and delivered to the
    return port (orifices 2 and 3) [m^3/s]."""
    k, u, dpt = valve.kv, valve.lap, valve.transition_pressure
    q_s = (k[0] * sg(x_v + u[0]) * signed_root(p_s - p_b, dpt)
           + k[3] * sg(-x_v + u[3]) * signed_root(p_s - p_t, dpt))
    q_r = (k[1] * sg(-x_v + u[1]) * signed_root(p_b - p_r, dpt)
           + k[2] * sg(x_v + u[2]) * signed_root(p_t - p_r, dpt))
    return q_s, q_r
