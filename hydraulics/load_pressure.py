"""Control-oriented forms of the actuator model: f_F, g_F (Eq 4.5-4.8), the load-pressure
description (Eq 4.18-4.26) and the linearization of App. D (Eq D.1-D.10).

These use the controller's simplifications (Sec. 4.1.1): critically centred valve with
current-referenced coefficient C_v [m^3/(s A sqrt(Pa))] (Eq 4.4), static valve, constant
p_S and p_R, exact square roots. Units: Pa, m, m/s, A, N.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def _sroot(dp):
    return np.sign(dp) * np.sqrt(np.abs(dp))


def f_force(params, x_p, v_p, p_b, p_t):
    """f_F of Eq 4.7 [N/s]: the current-free part of dF_p/dt (F_p = A_b p_b - A_t p_t)."""
    v_b = params.volume_bottom + params.area_bottom * x_p
    v_t = params.volume_top - params.area_top * x_p
    beta, a_b, a_t, c_l = params.bulk_modulus, params.area_bottom, params.area_top, params.leakage_internal
    return (-v_p * beta * (a_b**2 / v_b + a_t**2 / v_t)
            + a_b * beta * c_l * (p_t - p_b) / v_b
            + a_t * beta * c_l * (p_t - p_b) / v_t)


def g_force(params, x_p, p_b, p_t, current_sign, cv: float):
    """g_F of Eq 4.8 [N/(s A)]: dF_p/dt = f_F + g_F i_v; branch by the sign of the current."""
    v_b = params.volume_bottom + params.area_bottom * x_p
    v_t = params.volume_top - params.area_top * x_p
    p_s, p_r = params.supply_pressure, params.return_pressure
    beta, a_b, a_t = params.bulk_modulus, params.area_bottom, params.area_top
    positive = (a_b * beta * cv / v_b * _sroot(p_s - p_b) + a_t * beta * cv / v_t * _sroot(p_t - p_r))
    negative = (a_b * beta * cv / v_b * _sroot(p_b - p_r) + a_t * beta * cv / v_t * _sroot(p_s - p_t))
    return np.where(np.asarray(current_sign) >= 0, positive, negative)


def chamber_pressures_from_load(params, p_l):
    """(p_b, p_t) of Eq 4.19-4.20 for a load pressure p_L = p_b - p_t [Pa]."""
    mean = params.supply_pressure + params.return_pressure
    return 0.5 * (mean + p_l), 0.5 * (mean - p_l)


def theta(params, x_p):
    """Theta(x_p) of Eq D.4 [Pa/m^3]: beta_e (1/(V_b + A x_p) + 1/(V_t - A x_p))."""
    return params.bulk_modulus * (1 / (params.volume_bottom + params.area_bottom * x_p)
                                  + 1 / (params.volume_top - params.area_top * x_p))


def theta_slope(params, x_p):
    """dTheta/dx_p [Pa/m^4]."""
    return params.bulk_modulus * (-params.area_bottom / (params.volume_bottom + params.area_bottom * x_p) ** 2
                                  + params.area_top / (params.volume_top - params.area_top * x_p) ** 2)


def _valve_root(params, p_l, current_sign):
    # the radicand is clipped at 0: |p_L| beyond p_S - p_R (ripple, noise) means no flow
    span = params.supply_pressure - params.return_pressure
    return np.sqrt(span / 2) * np.sqrt(np.maximum(0.0, 1 - p_l / span * np.sign(current_sign)))


def f_load_pressure(params, x_p, v_p, p_l):
    """f_pL of Eq 4.22 [Pa/s] (symmetric actuator, A = A_b)."""
    a = params.area_bottom
    return (-params.bulk_modulus * v_p * (a / (params.volume_bottom + a * x_p) + a / (params.volume_top - a * x_p))
            - params.leakage_internal * p_l * theta(params, x_p))


def g_load_pressure(params, x_p, p_l, current_sign, cv: float):
    """g_pL of Eq 4.23 [Pa/(s A)]: dp_L/dt = f_pL + g_pL i_v."""
    return cv * _valve_root(params, p_l, current_sign) * theta(params, x_p)


@dataclass(frozen=True)
class Linearization:
    """x' = A x + B u for x = (x_p, v_p, p_L), u = i_v (Eq D.6-D.9); outputs C of Eq D.11-D.13."""

    a: np.ndarray
    b: np.ndarray
    c_position: np.ndarray
    c_pressure_force: np.ndarray
    c_load_force: np.ndarray


def linearize(params, mass: float, cv: float, x_po: float, v_po: float, p_lo: float, i_vo: float,
              viscous: float = 0.0, stiffness: float = 0.0, damping: float = 0.0) -> Linearization:
    """Jacobian of Eq D.1-D.3 at (x_po, v_po, p_Lo, i_vo) for a piston of ``mass`` [kg].

    ``viscous`` is B_v (linear friction), ``stiffness``/``damping`` K_L, B_L of the load (D.5).
    Entry A[2, 2] includes the valve's flow-pressure slope, which Eq D.8 leaves out; it
    vanishes at i_vo = 0, where the two agree.
    """
    a_p, c_l = params.area_bottom, params.leakage_internal
    th, dth = theta(params, x_po), theta_slope(params, x_po)
    span = params.supply_pressure - params.return_pressure
    sgn = 1.0 if i_vo >= 0 else -1.0
    root = _valve_root(params, p_lo, sgn)
    f_o = -a_p * v_po - c_l * p_lo + cv * i_vo * root  # Eq D.10
    droot = -np.sqrt(span / 2) * sgn / (2 * span * np.sqrt(1 - p_lo / span * sgn))
    a = np.array([
        [0.0, 1.0, 0.0],
        [-stiffness / mass, -(viscous + damping) / mass, a_p / mass],
        [dth * f_o, -th * a_p, -th * c_l + th * cv * i_vo * droot],
    ])
    b = np.array([0.0, 0.0, th * cv * root])  # Eq D.9
    return Linearization(a=a, b=b, c_position=np.array([1.0, 0.0, 0.0]),
                         c_pressure_force=np.array([0.0, 0.0, a_p]),
                         c_load_force=np.array([stiffness, damping, 0.0]))
