"""The servo-actuator's open-loop characteristics, predicted from its parameters (thesis
Sec. 3.4.1, Fig 3.16).

* Velocity source: with the valve open at current i and no load, the piston settles where
  both chambers hold their pressure (Eq 3.36-3.37 with the internal leakage of Eq 3.38 and
  the external leakage) and the pressure force carries the piston,
      q_b(x_v, p_b) = A_b v + C_L (p_b - p_t) + C_e,b (p_b - p_tank),
      q_t(x_v, p_t) = A_t v + C_L (p_b - p_t) - C_e,t (p_t - p_tank),
      A_b p_b - A_t p_t = m_p g + F_f(v),
  with the orifice flows of Eq 3.39-3.43 at the static spool x_v = G_v (i - i_voff).
  Without leakage and with equal areas this is
      v = C_v,eff i sqrt((p_S - p_R - sgn(i) p_L) / 2) / A,    A p_L = m_p g + F_f(v),
  where C_v,eff = sqrt(2) C_a C_b / sqrt(C_a^2 + C_b^2) combines the two orifices in the
  flow path (1 and 3 for i > 0, 2 and 4 for i < 0) and equals C_v when they match (Eq 4.23),
  the solve's starting point.
* Blocked actuator: with the valve closed (q_b = q_t = 0, leakage neglected), Eq 3.36-3.37
  give dp_b = -beta_e A_b dx / V_b(x), dp_t = beta_e A_t dx / V_t(x), so the pressure force
  of Eq 3.45 is a spring of stiffness
      k_h = beta_e (A_b^2 / V_b(x) + A_t^2 / V_t(x))
  (the volumes with the lines to the valve, as Eq 3.36-3.37 take them), and the moving mass
  of Eq 3.47 rings at
      w_h = sqrt((k_h + k_L) / m_p),
  with a load spring k_L (part of F_L) to a point that stays still at w_h: the frame, or a
  wheel whose own frequency on that spring lies far below w_h.

``rig`` is a ``roadsim.assets.single_actuator.SingleActuatorRig`` (its ``params``,
``piston_mass`` [kg] and ``gravity`` [m/s^2]).
"""

from __future__ import annotations

import numpy as np
from scipy import optimize

from roadsim.hydraulics.chamber import chamber_volumes, pressure_rates
from roadsim.hydraulics.friction import friction_force
from roadsim.hydraulics.orifice_flow import port_flows

PRESSURE_SCALE = 1e6
"""[Pa], the pressures' unit inside the steady solve (MPa), for a well-scaled root find."""


def _leakage_free_velocity(rig, current: float, friction: float) -> float:
    """Eq 4.23's v [m/s] with the friction force ``friction`` [N] in the load."""
    params, valve = rig.params, rig.params.valve
    a, b = (valve.cv[0], valve.cv[2]) if current >= 0 else (valve.cv[1], valve.cv[3])
    c_eff = np.sqrt(2.0) * a * b / np.hypot(a, b)
    area = params.area_bottom
    p_l = (rig.piston_mass * rig.gravity + friction) / area
    i = current - valve.current_offset
    return float(c_eff * i * np.sqrt((params.supply_pressure - params.return_pressure - np.sign(i) * p_l) / 2) / area)


def predicted_velocity(rig, current: float, v_guess: float | None = None) -> float:
    """Steady no-load piston velocity [m/s] at valve current ``current`` [A]: the root of
    the chamber and force balances above (constant p_S, p_R).

    The friction in the force balance is evaluated at ``v_guess`` [m/s] (default: at the
    solution's own velocity).
    """
    params, valve = rig.params, rig.params.valve
    travel = valve.gain * valve.current_max if valve.travel is None else valve.travel
    x_v = float(np.clip(valve.gain * (current - valve.current_offset), -travel, travel))
    p_s, p_r = params.supply_pressure, params.return_pressure
    weight = rig.piston_mass * rig.gravity

    def friction(v):
        return float(friction_force(params.friction, v if v_guess is None else v_guess))

    def balance(y):
        v, p_b, p_t = y[0], y[1] * PRESSURE_SCALE, y[2] * PRESSURE_SCALE
        q_b, q_t = port_flows(valve, x_v, p_b, p_t, p_s, p_r)
        dp_b, dp_t = pressure_rates(params, 0.0, v, p_b, p_t, q_b, q_t)
        v_b, v_t = chamber_volumes(params, 0.0)
        # flow imbalances [m^3/s] and the force balance [N], scaled to the same size
        return [dp_b * v_b / params.bulk_modulus / params.area_bottom,
                dp_t * v_t / params.bulk_modulus / params.area_top,
                (params.area_bottom * p_b - params.area_top * p_t - weight - friction(v))
                / (params.area_bottom * p_s)]

    v0 = _leakage_free_velocity(rig, current, friction(0.0) if v_guess is None else friction(v_guess))
    p_l = weight / params.area_bottom
    y0 = [v0, 0.5 * (p_s + p_r + p_l) / PRESSURE_SCALE, 0.5 * (p_s + p_r - p_l) / PRESSURE_SCALE]
    solution = optimize.root(balance, y0, method="hybr", options={"xtol": 1e-12})
    if not solution.success:
        raise RuntimeError(f"no steady velocity at {current * 1e3:g} mA: {solution.message}")
    return float(solution.x[0])


def hydraulic_stiffness(params, x_p: float = 0.0) -> float:
    """k_h = beta_e (A_b^2 / V_b(x_p) + A_t^2 / V_t(x_p)) [N/m], the oil columns of the blocked
    actuator ``params`` at piston position x_p [m] (Eq 3.36-3.37, 3.45)."""
    v_b, v_t = chamber_volumes(params, x_p)
    return float(params.bulk_modulus * (params.area_bottom**2 / v_b + params.area_top**2 / v_t))


def natural_frequency_hz(params, mass: float, x_p: float = 0.0, load_stiffness: float = 0.0) -> float:
    """w_h / 2 pi = sqrt((k_h + k_L) / m) / 2 pi [Hz] of the blocked actuator ``params`` moving
    ``mass`` [kg] at piston position x_p [m], with a load spring ``load_stiffness`` k_L [N/m]
    to a still point (Eq 3.47)."""
    return float(np.sqrt((hydraulic_stiffness(params, x_p) + load_stiffness) / mass) / (2 * np.pi))
