"""Linear controllers of App. D on the linearization of Eq D.1-D.10.

* ``LSFI``: i = -K_1 x_p - K_2 v_p - K_3 p_L - K_i x_i, x_i = int (y_d - C x) (Eq D.14-D.18),
  gains by pole placement (``scipy.signal.place_poles``) on the augmented model.
* ``PIDDeltaP``: i = K_p e + K_I int e + K_D e' - K_dp p_L with e = x_d - x_p (Eq D.19; the
  p_L term opposes motion like artificial leakage, docs/plugin.md, Controllers). With K_dp = 0 it is PID.
  ``PIDDeltaP.from_poles`` places the four poles of the App. D position model, where the
  law is LSFI on position with K_1 = K_p, K_2 = K_D, K_3 = K_dp, K_i = -K_I.

Integrators are advanced by the controller's own sample period.
"""

from __future__ import annotations

import numpy as np
from scipy import signal

from roadsim.controllers.base import Controller, Measurement
from roadsim.hydraulics import load_pressure as lp

OUTPUTS = ("position", "pressure_force", "load_force")


def augmented_model(params, mass, *, p_lo=None, viscous=0.0, stiffness=0.0, damping=0.0,
                    output="position"):
    """(A_a, B_a) of Eq D.15-D.17 about x_p = v_p = i_v = 0 with load pressure p_Lo
    (default: the one that holds m_p against gravity)."""
    if output not in OUTPUTS:
        raise ValueError(f"output = {output!r}; allowed: {', '.join(OUTPUTS)}")
    cv = float(np.mean(params.valve.cv))
    p_lo = mass * 9.81 / params.area_bottom if p_lo is None else p_lo
    lin = lp.linearize(params, mass, cv, 0.0, 0.0, p_lo, 0.0, viscous=viscous,
                       stiffness=stiffness, damping=damping)
    c = {"position": lin.c_position, "pressure_force": lin.c_pressure_force,
         "load_force": lin.c_load_force}[output]
    a = np.zeros((4, 4))
    a[:3, :3] = lin.a
    a[3, :3] = -c
    b = np.append(lin.b, 0.0)
    return a, b[:, None], c


def place_gains(params, mass, poles, **model) -> np.ndarray:
    """K_a = (K_1, K_2, K_3, K_i) placing the eigenvalues of A_a - B_a K_a at ``poles``."""
    poles = np.asarray(poles, dtype=complex)
    if poles.shape != (4,) or np.any(poles.real >= 0):
        raise ValueError(f"poles = {poles.tolist()} must be four values with negative real part")
    a, b, _ = augmented_model(params, mass, **model)
    # place in scaled coordinates (cm-, MPa- and mA-sized states and input): the SI model
    # spans ~1e12 between rows and would cost place_poles most of its accuracy
    t = np.diag([1e-2, 1e-1, 1e6, 1e-3])
    u_scale = params.valve.current_max
    a_z = np.linalg.solve(t, a @ t)
    b_z = np.linalg.solve(t, b) * u_scale
    k_z = signal.place_poles(a_z, b_z, poles).gain_matrix
    return (u_scale * k_z @ np.linalg.inv(t)).ravel()


class LSFI(Controller):
    """Eq D.18 with gains K_a = (K_1, K_2, K_3, K_i); reference: y_d (first entry)."""

    def __init__(self, params, rate_hz, gains, *, mass: float = 1.0, output="position",
                 stiffness=0.0, damping=0.0, current_max=None):
        super().__init__(params, rate_hz, current_max)
        self.gains = np.asarray(gains, dtype=float)
        if self.gains.shape != (4,) or not np.all(np.isfinite(self.gains)):
            raise ValueError("gains must be four finite numbers (K_1, K_2, K_3, K_i)")
        if output not in OUTPUTS:
            raise ValueError(f"output = {output!r}; allowed: {', '.join(OUTPUTS)}")
        self.output, self.stiffness, self.damping = output, stiffness, damping
        self._integral = None

    def reset(self):
        super().reset()
        self._integral = None

    def _y(self, m: Measurement):
        if self.output == "position":
            return m.x_p
        if self.output == "pressure_force":
            return self.params.area_bottom * (m.p_b - m.p_t)
        return self.stiffness * m.x_p + self.damping * m.v_p

    def _law(self, m, reference):
        err = reference[0] - self._y(m)
        k1, k2, k3, ki = self.gains
        state = -k1 * m.x_p - k2 * m.v_p - k3 * (m.p_b - m.p_t)
        if self._integral is None:
            # bumpless start: the integrator begins where the first output is zero, the
            # state the loop holds at rest (x_i = 0 would demand -K_1 x_p at once)
            self._integral = state / ki if ki != 0 else np.zeros_like(err)
        self._integral = self._integral + err * self.period
        return state - ki * self._integral


class PIDForce(Controller):
    """PID on the pressure force, i = K_p e + K_I int e + K_D e', e = F_d - F_p [A/N ...];
    reference (F_d, dF_d/dt)."""

    def __init__(self, params, rate_hz, *, k_p, k_i=0.0, k_d=0.0, current_max=None):
        super().__init__(params, rate_hz, current_max)
        for name, value in (("k_p", k_p), ("k_i", k_i), ("k_d", k_d)):
            if not (np.isfinite(value) and value >= 0) or (name == "k_p" and value == 0):
                raise ValueError(f"{name} = {value!r} must be finite and {'> 0' if name == 'k_p' else '>= 0'}")
        self.k_p, self.k_i, self.k_d = float(k_p), float(k_i), float(k_d)
        self._integral = None
        self._last = None

    def reset(self):
        super().reset()
        self._integral = None
        self._last = None

    def _law(self, m, reference):
        e = reference[0] - (self.params.area_bottom * m.p_b - self.params.area_top * m.p_t)
        if self._integral is None:
            self._integral = np.zeros_like(e)
        self._integral = self._integral + e * self.period
        de = np.zeros_like(e) if self._last is None else (e - self._last) / self.period
        self._last = e
        return self.k_p * e + self.k_i * self._integral + self.k_d * de


class PIDDeltaP(Controller):
    """Eq D.19 on position; reference (x_d, dx_d, ...)."""

    def __init__(self, params, rate_hz, *, k_p, k_i=0.0, k_d=0.0, k_dp=0.0, current_max=None):
        super().__init__(params, rate_hz, current_max)
        for name, value in (("k_p", k_p), ("k_i", k_i), ("k_d", k_d), ("k_dp", k_dp)):
            if not (np.isfinite(value) and value >= 0) or (name == "k_p" and value == 0):
                raise ValueError(f"{name} = {value!r} must be finite and {'> 0' if name == 'k_p' else '>= 0'}")
        self.k_p, self.k_i, self.k_d, self.k_dp = float(k_p), float(k_i), float(k_d), float(k_dp)
        self._integral = None

    @classmethod
    def from_poles(cls, params, rate_hz, mass, poles, **kw):
        k1, k2, k3, ki = place_gains(params, mass, poles)
        for name, value in (("K_p", k1), ("K_D", k2), ("K_dp", k3), ("K_I", -ki)):
            if value < 0:
                raise ValueError(f"poles {list(poles)} need {name} = {value:.4g} < 0; choose other poles")
        return cls(params, rate_hz, k_p=k1, k_i=-ki, k_d=k2, k_dp=k3, **kw)

    def reset(self):
        super().reset()
        self._integral = None

    def _law(self, m, reference):
        e, de = reference[0] - m.x_p, reference[1] - m.v_p
        if self._integral is None:
            self._integral = np.zeros_like(e)
        self._integral = self._integral + e * self.period
        return (self.k_p * e + self.k_i * self._integral + self.k_d * de
                - self.k_dp * (m.p_b - m.p_t))
