"""Independent SciPy integration of the single-actuator rig, the plugin's test reference.

The rig of Ch. 3-4 (Fig 3.12): one vertical actuator whose piston, fixture and oil
mass m_p moves on a rigid load frame under gravity, optionally against a specimen
spring-damper F_L = K_L x_p + B_L v_p. States y = (x_p, v_p, p_b, p_t, x_v, v_v):

  x_p' = v_p                                                   Eq 3.46
  m_p v_p' = A_b p_b - A_t p_t - F_L - F_f(v_p) - m_p g + F_stop + F_ext(t)   Eq 3.47
  p_b', p_t' from Eq 3.36-3.38 with the port flows of Eq 3.39-3.40, held at the
    cavitation floor (pressure_floor) as in the plugin
  x_v'' from Eq 3.44 (or x_v = G_v i for the static valve, then v_v = 0)

It is solved by ``scipy.integrate.solve_ivp`` (Radau, tight tolerances), piecewise
between the breakpoints of the current signal, with the same NumPy functions the
controllers use, so it shares no code with the plugin.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np
from scipy.integrate import solve_ivp

from roadsim.hydraulics.chamber import endstop_force, piston_force, pressure_rates
from roadsim.hydraulics.friction import friction_force
from roadsim.hydraulics.load_pressure import chamber_pressures_from_load
from roadsim.hydraulics.orifice_flow import port_flows
from roadsim.hydraulics.servovalve import effective_current, spool_acceleration

STATE_NAMES = ("x_p", "v_p", "p_b", "p_t", "x_v", "v_v")


@dataclass(frozen=True)
class Trajectory:
    """Sampled states: ``t`` [s] and one array per entry of ``STATE_NAMES`` (SI)."""

    t: np.ndarray
    y: np.ndarray  # (len(t), 6)

    def __getattr__(self, name):
        if name in STATE_NAMES:
            return self.y[:, STATE_NAMES.index(name)]
        raise AttributeError(name)


def initial_state(rig, x_p0: float = 0.0) -> np.ndarray:
    """The state the plugin resets to: chamber pressures from the configured initial load
    pressure (Eq 4.19-4.20), spool at rest for zero current, piston at rest at x_p0."""
    params = rig.params
    p_b, p_t = chamber_pressures_from_load(params, params.initial_load_pressure)
    x_v = params.valve.gain * float(effective_current(params.valve, 0.0))
    return np.array([x_p0, 0.0, p_b, p_t, x_v, 0.0])


def rig_rhs(t: float, y: np.ndarray, rig, current: Callable[[float], float],
            external_force: Callable[[float], float] | None = None) -> np.ndarray:
    """dy/dt of the rig for a valve current i(t) [A] and an extra force on the piston [N]."""
    params, valve = rig.params, rig.params.valve
    x_p, v_p, p_b, p_t, x_v, v_v = y
    i = current(t)
    if valve.model == "static":
        x_v = valve.gain * float(effective_current(valve, i))
        a_v = 0.0
        v_v = 0.0
    else:
        a_v = float(spool_acceleration(valve, x_v, v_v, i))
    q_b, q_t = port_flows(valve, x_v, p_b, p_t, params.supply_pressure, params.return_pressure)
    dp_b, dp_t = pressure_rates(params, x_p, v_p, p_b, p_t, q_b, q_t)
    # the plugin's cavitation floor: a chamber at the floor does not fall further
    floor = params.pressure_floor
    dp_b = max(float(dp_b), 0.0) if p_b <= floor else float(dp_b)
    dp_t = max(float(dp_t), 0.0) if p_t <= floor else float(dp_t)
    force = (piston_force(params, p_b, p_t) - friction_force(params.friction, v_p)
             + endstop_force(params, x_p, v_p) - rig.specimen_stiffness * x_p
             - rig.specimen_damping * v_p - rig.piston_mass * rig.gravity)
    if external_force is not None:
        force += external_force(t)
    return np.array([v_p, float(force) / rig.piston_mass, float(dp_b), float(dp_t), v_v, a_v])


def simulate(rig, current: Callable[[float], float], t_end: float, t_eval: np.ndarray,
             *, y0: np.ndarray | None = None, breakpoints: Sequence[float] = (),
             external_force: Callable[[float], float] | None = None,
             rtol: float = 1e-8, method: str = "Radau") -> Trajectory:
    """Integrates the rig from ``y0`` (default ``initial_state(rig)``) to ``t_end``.

    ``breakpoints`` are the times where the current or force jumps; the solver restarts
    there. ``atol`` scales with each state's size (1e-3 Pa for pressures).
    """
    y = initial_state(rig) if y0 is None else np.asarray(y0, dtype=float)
    atol = np.array([1e-10, 1e-8, 1e-3, 1e-3, 1e-12, 1e-9]) * (rtol / 1e-8)
    edges = [0.0] + sorted(b for b in breakpoints if 0 < b < t_end) + [t_end]
    t_eval = np.asarray(t_eval, dtype=float)
    out_t, out_y = [], []
    for k, (t0, t1) in enumerate(zip(edges[:-1], edges[1:])):
        last = k == len(edges) - 2
        wanted = t_eval[(t_eval >= t0) & ((t_eval <= t1) if last else (t_eval < t1))]
        # the segment's end state seeds the next segment, so it is always evaluated
        times = wanted if wanted.size and wanted[-1] == t1 else np.append(wanted, t1)
        sol = solve_ivp(rig_rhs, (t0, t1), y, method=method, t_eval=times, rtol=rtol,
                        atol=atol, args=(rig, current, external_force))
        if not sol.success:
            raise RuntimeError(f"reference integration failed on [{t0}, {t1}]: {sol.message}")
        out_t.append(sol.t[: wanted.size])
        out_y.append(sol.y.T[: wanted.size])
        y = sol.y[:, -1]
    return Trajectory(t=np.concatenate(out_t), y=np.concatenate(out_y))
