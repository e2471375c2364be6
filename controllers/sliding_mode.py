"""Sliding-mode pressure-force control, Sec. 4.1.5.1.

i = (dF_pd/dt - K s(S/Phi) - f_F) / g_F with S = F_p - F_pd and s = sgn (Eq 4.51),
saturation (Eq 4.56) or tanh (Eq 4.57); ``switching_gain`` K [N/s], ``boundary_layer``
Phi [N]. ``gain_bound`` gives the smallest K of Eq 4.53 for uncertainty bounds of Eq 4.54.
"""

from __future__ import annotations

import numpy as np

from roadsim.controllers.nlc import _gain, _Nonlinear

SWITCHES = ("sign", "saturation", "tanh")


def gain_bound(delta_f, delta_g, eta, reference_rate_minus_f):
    """K >= delta_g (eta + delta_f) + |1 - delta_g| |dF_pd/dt - f_F_hat|  (Eq 4.53)."""
    if not delta_g >= 1:
        raise ValueError(f"delta_g = {delta_g!r} must be >= 1 (Eq 4.54)")
    return delta_g * (eta + delta_f) + abs(1 - delta_g) * np.abs(reference_rate_minus_f)


class SlidingModeForce(_Nonlinear):
    def __init__(self, params, rate_hz, switching_gain, boundary_layer=None, switch="tanh", **kw):
        super().__init__(params, rate_hz, **kw)
        if switch not in SWITCHES:
            raise ValueError(f"switch = {switch!r}; allowed: {', '.join(SWITCHES)}")
        self.switch, self.k = switch, _gain("switching_gain", switching_gain)
        self.phi = None if switch == "sign" else _gain("boundary_layer", boundary_layer)

    def _law(self, m, reference):
        f_d, df_d = reference[0], reference[1]
        s = self.pressure_force(m) - f_d
        if self.switch == "sign":
            term = np.sign(s)
        elif self.switch == "saturation":
            term = np.clip(s / self.phi, -1.0, 1.0)
        else:
            term = np.tanh(s / self.phi)
        f, g = self.f_g(m, self.previous_sign(np.shape(m.x_p)))
        return (df_d - self.k * term - f) / g
