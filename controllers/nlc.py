"""Near IO linearizing controllers (Sec. 4.1.2-4.1.3).

* ``NLCForce``: pressure-force tracking, Eq 4.13, with f_F and g_F in the chamber-pressure
  form (Eq 4.7-4.8) or the load-pressure form (Eq 4.22-4.26).
* ``NLCLoadForce``: load-force tracking, Eq 4.16.
* ``NLCPosition``: position tracking, Eq 4.37, gains k1..k3 from poles (Eq 4.33) or LQR
  (Eq 4.34-4.36).
* ``Cascade``: Eq 4.38 outer loop around Eq 4.13, i.e. Eq 4.41; ``cascade_gains`` maps
  k1..k3 to (k_o, k_p, k_v) (Eq 4.42; Eq 4.43 for a triple pole).

g_F depends on the sign of the current it produces; the sign of the previous sample's
current is used (the Near IO rule, Sec. 4.1.2.1), and |g_F| is kept above ``g_floor``
times its value at mid-stroke with zero load (the guard of Sec. 4.1.4.1). References are
arrays (value, 1st, 2nd, 3rd derivative) of shape (4, ..., n) in SI units.
"""

from __future__ import annotations

import numpy as np
from scipy import linalg

from roadsim.controllers.base import Controller, Measurement
from roadsim.controllers.friction_estimate import FrictionEstimate
from roadsim.hydraulics import load_pressure as lp
from roadsim.hydraulics.chamber import piston_force

FORMS = ("chamber", "load_pressure")


def position_gains(poles) -> np.ndarray:
    """(k1, k2, k3) with s^3 + k3 s^2 + k2 s + k1 = prod (s - pole) (Eq 4.33); poles in the
    open left half-plane [1/s]."""
    poles = np.asarray(poles, dtype=complex)
    if poles.shape != (3,) or np.any(poles.real >= 0):
        raise ValueError(f"poles = {poles.tolist()} must be three values with negative real part")
    c = np.real_if_close(np.poly(poles))
    return np.array([c[3], c[2], c[1]], dtype=float)


def lqr_position_gains(q, r: float) -> np.ndarray:
    """(k1, k2, k3) minimising Eq 4.36 for the error chain of Eq 4.34."""
    a = np.array([[0.0, 1, 0], [0, 0, 1], [0, 0, 0]])
    b = np.array([[0.0], [0], [1]])
    q = np.asarray(q, dtype=float)
    if not r > 0:
        raise ValueError(f"r = {r!r} must be > 0")
    p = linalg.solve_continuous_are(a, b, q, np.array([[r]]))
    return (b.T @ p / r).ravel()


def cascade_gains(k: np.ndarray, mass: float) -> tuple[float, float, float]:
    """(k_o, k_p, k_v) of Eq 4.42 for position gains k = (k1, k2, k3) and piston mass [kg].

    k_o is the magnitude of a real pole of Eq 4.33 (the fastest real one); the remaining
    quadratic gives k_v = m (k3 - k_o) and k_p = m k2 - k_o k_v. For a triple pole at -a
    this is Eq 4.43: k_o = a, k_p = a^2 m, k_v = 2 a m.
    """
    k1, k2, k3 = k
    roots = np.roots([1.0, k3, k2, k1])
    real = roots[np.abs(roots.imag) < 1e-9 * np.abs(roots).max()].real
    if real.size == 0 or np.any(real >= 0):
        raise ValueError("the position poles need a real pole in the left half-plane for the inner loop")
    k_o = float(-real.min())
    k_v = mass * (k3 - k_o)
    k_p = mass * k2 - k_o * k_v
    return k_o, k_p, k_v


class _Nonlinear(Controller):
    """Shared by the NLCs: the model functions f_F, g_F from nominal parameters."""

    def __init__(self, params, rate_hz, *, form="chamber", friction="nonlinear",
                 friction_smoothing=None, g_floor=1e-3, use_measured_supply=False,
                 current_max=None):
        if form not in FORMS:
            raise ValueError(f"form = {form!r}; allowed: {', '.join(FORMS)}")
        if not 0 < g_floor < 1:
            raise ValueError(f"g_floor = {g_floor!r} must lie in (0, 1)")
        super().__init__(params, rate_hz, current_max)
        self.form = form
        self.g_floor = g_floor
        self.cv = float(np.mean(params.valve.cv))  # single nominal C_v (App. B)
        self.friction = FrictionEstimate(params.friction, friction, friction_smoothing)
        self.use_measured_supply = use_measured_supply
        mid = lp.chamber_pressures_from_load(params, 0.0)
        self._g_min = g_floor * float(lp.g_force(params, 0.0, mid[0], mid[1], 1.0, self.cv))

    def _params_for(self, m: Measurement):
        if self.use_measured_supply and (m.p_s is not None or m.p_r is not None):
            return self.params.replace(
                supply_pressure=self.params.supply_pressure if m.p_s is None else m.p_s,
                return_pressure=self.params.return_pressure if m.p_r is None else m.p_r)
        return self.params

    def branch_sign(self, shape):
        """Sign selecting the g_F branch (Eq 4.8): that of the previous sample's current."""
        return self.previous_sign(shape)

    def f_g(self, m: Measurement, sign):
        """(f_F [N/s], g_F [N/(s A)]) at the measurement for current sign ``sign``."""
        p = self._params_for(m)
        if self.form == "chamber":
            f = lp.f_force(p, m.x_p, m.v_p, m.p_b, m.p_t)
            g = lp.g_force(p, m.x_p, m.p_b, m.p_t, sign, self.cv)
        else:
            p_l = m.p_b - m.p_t
            f = p.area_bottom * lp.f_load_pressure(p, m.x_p, m.v_p, p_l)
            g = p.area_bottom * lp.g_load_pressure(p, m.x_p, p_l, sign, self.cv)
        return f, np.maximum(g, self._g_min)

    def pressure_force(self, m: Measurement):
        """F_p = A_b p_b - A_t p_t [N], Eq 3.45."""
        return piston_force(self.params, m.p_b, m.p_t)

    def friction_rate(self, m: Measurement):
        """dF_f/dt estimate [N/s]."""
        return self.friction.slope(m.v_p) * m.a_p


class NLCForce(_Nonlinear):
    """Eq 4.13: i = (dF_pd/dt - k_o (F_p - F_pd) - f_F) / g_F; reference (F_pd, dF_pd/dt)."""

    def __init__(self, params, rate_hz, k_o: float, **kw):
        super().__init__(params, rate_hz, **kw)
        self.k_o = _gain("k_o", k_o)

    def _law(self, m, reference):
        f_d, df_d = reference[0], reference[1]
        f, g = self.f_g(m, self.branch_sign(np.shape(m.x_p)))
        return (df_d - self.k_o * (self.pressure_force(m) - f_d) - f) / g


class NLCLoadForce(_Nonlinear):
    """Eq 4.16 for the load force F_L = F_p - F_f - m_p (g + a_p) (Eq 4.14): from Eq 4.15,
    i = (dF_Ld/dt - k_L (F_L - F_Ld) - f_F + dF_f/dt + m_p j_p) / g_F, with the piston jerk
    j_p from the measurement record (0 if it has none)."""

    def __init__(self, params, rate_hz, k_l: float, mass: float, **kw):
        super().__init__(params, rate_hz, **kw)
        self.k_l, self.mass = _gain("k_l", k_l), _gain("mass", mass)

    def _law(self, m, reference):
        f_d, df_d = reference[0], reference[1]
        f, g = self.f_g(m, self.branch_sign(np.shape(m.x_p)))
        jerk = 0.0 if m.j_p is None else m.j_p
        return (df_d - self.k_l * (m.load_force - f_d) - f + self.friction_rate(m)
                + self.mass * jerk) / g


class NLCPosition(_Nonlinear):
    """Eq 4.37: i = m_p / g_F (x_d''' - k3 e'' - k2 e' - k1 e - (f_F - dF_f/dt - dF_L/dt) / m_p)
    with e = x_p - x_d and e'' from the measured acceleration."""

    def __init__(self, params, rate_hz, mass: float, *, poles=None, gains=None, **kw):
        super().__init__(params, rate_hz, **kw)
        self.mass = _gain("mass", mass)
        if (poles is None) == (gains is None):
            raise ValueError("give exactly one of poles or gains (k1, k2, k3)")
        self.k = position_gains(poles) if poles is not None else _gains3(gains)

    def _law(self, m, reference):
        x_d, dx_d, ddx_d, dddx_d = reference
        e, de, dde = m.x_p - x_d, m.v_p - dx_d, m.a_p - ddx_d
        f, g = self.f_g(m, self.branch_sign(np.shape(m.x_p)))
        k1, k2, k3 = self.k
        v = dddx_d - k3 * dde - k2 * de - k1 * e
        return self.mass / g * (v - (f - self.friction_rate(m) - m.load_force_rate) / self.mass)


class Cascade(_Nonlinear):
    """Eq 4.38 around Eq 4.13, i.e. Eq 4.41: the acceleration error is eliminated through
    the closed-loop position dynamics m_p e'' = e_F - k_v e' - k_p e (Eq 4.40), so no
    acceleration measurement enters except through the friction rate."""

    def __init__(self, params, rate_hz, mass: float, *, k_o: float, k_p: float, k_v: float,
                 gravity: float = 9.81, **kw):
        super().__init__(params, rate_hz, **kw)
        self.mass, self.gravity = _gain("mass", mass), gravity
        self.k_o, self.k_p, self.k_v = _gain("k_o", k_o), _gain("k_p", k_p), _gain("k_v", k_v)

    @classmethod
    def from_poles(cls, params, rate_hz, mass, poles, **kw):
        """Gains for the position poles of Eq 4.33: Eq 4.43 for a triple real pole,
        else the numerical inverse of Eq 4.42 (``cascade_gains``)."""
        poles = np.asarray(poles, dtype=complex)
        if poles.shape == (3,) and np.all(poles == poles[0]) and poles[0].imag == 0 and poles[0].real < 0:
            a = -poles[0].real
            k_o, k_p, k_v = a, a**2 * mass, 2 * a * mass  # Eq 4.43
        else:
            k_o, k_p, k_v = cascade_gains(position_gains(poles), mass)
        return cls(params, rate_hz, mass, k_o=k_o, k_p=k_p, k_v=k_v, **kw)

    def _law(self, m, reference):
        x_d, dx_d, ddx_d, dddx_d = reference
        e, de = m.x_p - x_d, m.v_p - dx_d
        f_pd = (self.mass * ddx_d - self.k_v * de - self.k_p * e + m.load_force
                + self.friction.force(m.v_p) + self.mass * self.gravity)  # Eq 4.38
        e_f = self.pressure_force(m) - f_pd
        dde = (e_f - self.k_v * de - self.k_p * e) / self.mass  # Eq 4.40
        df_pd = (self.mass * dddx_d - self.k_v * dde - self.k_p * de + m.load_force_rate
                 + self.friction_rate(m))
        f, g = self.f_g(m, self.branch_sign(np.shape(m.x_p)))
        return (df_pd - self.inner(e_f) - f) / g  # Eq 4.13 (4.57 in RobustCascade)

    def inner(self, e_f):
        """The force-loop correction: k_o e_F (Eq 4.13)."""
        return self.k_o * e_f


def _gain(name, value) -> float:
    value = float(value)
    if not (np.isfinite(value) and value > 0):
        raise ValueError(f"{name} = {value!r} must be a finite number > 0")
    return value


def _gains3(gains) -> np.ndarray:
    k = np.asarray(gains, dtype=float)
    if k.shape != (3,):
        raise ValueError("gains must be (k1, k2, k3)")
    for name, value in zip(("k1", "k2", "k3"), k):
        _gain(name, value)
    # Routh-Hurwitz for s^3 + k3 s^2 + k2 s + k1: positive coefficients and k3 k2 > k1
    if not k[2] * k[1] > k[0]:
        raise ValueError(f"gains {k.tolist()} put a pole of Eq 4.33 in the right half-plane (k3 k2 <= k1)")
    return k


class RobustCascade(Cascade):
    """Sec. 4.1.5.2: the outer loop of Eq 4.58 (estimated load and friction) around the
    sliding-mode force loop of Eq 4.57, i = (dF_pd/dt - K tanh(e_F / Phi) - f_F) / g_F;
    ``switching_gain`` K [N/s], ``boundary_layer`` Phi [N]."""

    def __init__(self, params, rate_hz, mass, *, k_p, k_v, switching_gain, boundary_layer, **kw):
        super().__init__(params, rate_hz, mass, k_o=1.0, k_p=k_p, k_v=k_v, **kw)
        self.k_switch = _gain("switching_gain", switching_gain)
        self.phi = _gain("boundary_layer", boundary_layer)

    def inner(self, e_f):
        return self.k_switch * np.tanh(e_f / self.phi)


class ValveAwareNLC(NLCPosition):
    """NLC position through the spool dynamics (beyond the thesis, Sec. 4.1.6.2).

    The thesis's law (Eq 4.37) gives the spool position the static valve would need,
    x_v* = G_v i*. This controller makes the second-order spool of Eq 3.44 follow x_v* by
    inverting it with the measured spool position and velocity (the LVDT of a three-stage
    valve):

      i = (x_v + 2 zeta/w v_v + (-c_1 (v_v - x_v*') - c_0 (x_v - x_v*)) / w^2) / G_v,

    with x_v*' the backward difference of x_v* over the controller's samples and the
    spool-error poles c_0 = w_s^2, c_1 = 2 w_s (critically damped at ``spool_bandwidth``
    w_s [rad/s]). The x_v*'' feedforward of a full inversion is left out: x_v* has kinks
    where g_F changes branch with the current's sign, and their second difference
    saturates the valve. ``valve_frequency`` [Hz] and ``valve_damping`` are the nominal
    spool model.
    """

    def __init__(self, params, rate_hz, mass, *, valve_frequency: float, valve_damping: float,
                 spool_bandwidth: float, **kw):
        super().__init__(params, rate_hz, mass, **kw)
        self.omega = 2 * np.pi * _gain("valve_frequency", valve_frequency)
        self.zeta = _gain("valve_damping", valve_damping)
        w_s = self.spool_bandwidth = _gain("spool_bandwidth", spool_bandwidth)
        self.c0, self.c1 = w_s**2, 2 * w_s
        self._history = []

    def reset(self):
        super().reset()
        self._history = []

    def branch_sign(self, shape):
        """The g_F branch follows the static-valve demand x_v*, not the final command."""
        if not self._history:
            return np.ones(shape)
        return np.where(self._history[-1] >= 0, 1.0, -1.0)

    def _law(self, m, reference):
        if m.x_v is None or m.v_v is None:
            raise ValueError("ValveAwareNLC needs the spool position and velocity (x_v, v_v) in the measurement")
        gain = self.params.valve.gain
        target = gain * super()._law(m, reference)  # x_v* of the static-valve law
        self._history = (self._history + [target])[-2:]
        d1 = (self._history[-1] - self._history[0]) / self.period if len(self._history) == 2 else 0.0
        accel = -self.c1 * (m.v_v - d1) - self.c0 * (m.x_v - target)
        return (m.x_v + 2 * self.zeta / self.omega * m.v_v + accel / self.omega**2) / gain
