"""Piston friction of the plant (Eq 3.48 with stiction) and the spool's stops, on the test actuator.

Three measurements on the Ch. 3-4 test actuator (Tables B-1, B-2; friction assumed, see
``parameters.TEST_ACTUATOR``), mounted horizontally (no gravity, no specimen):

* breakaway: the current ramped slowly from zero; the piston stays stuck (its largest
  speed is reported) until the pressure force A_b p_b - A_t p_t exceeds F_s+, then moves;
* the steady friction curve: for currents giving 1 to 100 mm/s in either direction, the
  pressure force less the specimen's B_L v at constant velocity (it balances friction)
  against Eq 3.48 there. The viscous specimen (``CURVE_DAMPING``) holds the sliding steady:
  the free piston stick-slips below about 5 mm/s, as Stribeck friction does;
* the spool under a 50 mA step with zeta 0.7 (about 5 % overshoot without its stops)
  against its travel G_v i_max.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from roadsim.assets.single_actuator import SingleActuatorRig
from roadsim.experiments.protocol import Result, columns
from roadsim.settings import Range, check_ranges, option
from roadsim.hydraulics import TEST_ACTUATOR
from roadsim.hydraulics.chamber import piston_force
from roadsim.hydraulics.friction import friction_force

BREAKAWAY_SPEED = 1e-4
"""[m/s]: the piston counts as moving once faster than this (a stuck one creeps ~1e-7 m/s)."""
CURVE_DAMPING = 1e4
"""B_L [N s/m] of the specimen for the friction curve: more than the Stribeck slope
(F_s - F_c)/C_s = 4000 N s/m, so steady sliding is stable (assumed, a measurement choice)."""
VELOCITY_PER_CURRENT = 14.3
"""[m/s per A], the test actuator's no-load velocity gain (0.143 m/s at 10 mA, Fig 3.16);
only picks the currents of the curve, whose velocities are measured."""


@dataclass(frozen=True)
class Settings:
    timestep: float = option(1e-4, help="MuJoCo timestep [s]", allowed=Range(1e-6, 1e-3))
    ramp_rate: float = option(2e-5, help="current ramp for the breakaway [A/s]", allowed=Range(1e-6, 1e-2))
    points: int = option(9, help="velocities of the friction curve per direction, 1 to 100 mm/s",
                         allowed=Range(1, 100))

    def __post_init__(self):
        check_ranges(self)


def _rig(timestep: float) -> SingleActuatorRig:
    return SingleActuatorRig(timestep=timestep, gravity=0.0)


def breakaway(rig: SingleActuatorRig, ramp_rate: float) -> dict:
    """The ramp from rest: the first step faster than BREAKAWAY_SPEED."""
    t_end = 2.0 * TEST_ACTUATOR.friction.static_up / TEST_ACTUATOR.area_bottom / 1.4e5 * 2e-5 / ramp_rate
    traj = rig.simulate(lambda t: ramp_rate * t, t_end)
    force = piston_force(rig.params, traj.p_b, traj.p_t)
    moving = np.flatnonzero(np.abs(traj.v_p) > BREAKAWAY_SPEED)
    k = int(moving[0]) if moving.size else len(traj.t) - 1
    stuck = np.abs(force) < 0.95 * rig.params.friction.static_up  # well below breakaway
    return {"current_ma": float(ramp_rate * traj.t[k] * 1e3), "pressure_force_n": float(force[k]),
            "static_friction_n": float(rig.params.friction.static_up),
            "stuck_max_speed_m_s": float(np.max(np.abs(traj.v_p[:k][stuck[:k]]))),
            "trace": {"t": traj.t, "current": ramp_rate * traj.t, "force": force, "x_p": traj.x_p}}


def steady_friction(rig: SingleActuatorRig, velocity: float) -> dict:
    """Friction at a steady velocity: the mean pressure force less B_L v over the run's last
    third, on the rig with the damping specimen."""
    rig = dataclasses.replace(rig, specimen_damping=CURVE_DAMPING)
    stroke = rig.params.stroke
    travel = 0.6 * stroke
    t_end = min(1.0, travel / abs(velocity))
    x0 = -np.sign(velocity) * 0.4 * stroke
    # the specimen's B_L v takes load pressure: a third more current than no load
    gain = VELOCITY_PER_CURRENT / (1 + abs(velocity) / 0.3)
    traj = rig.simulate(lambda t: velocity / gain, t_end, x_p0=x0)
    tail = slice(2 * len(traj.t) // 3, None)
    v = float(np.mean(traj.v_p[tail]))
    f = float(np.mean(piston_force(rig.params, traj.p_b, traj.p_t)[tail] - CURVE_DAMPING * traj.v_p[tail]))
    return {"velocity_m_s": v, "friction_n": f, "eq_3_48_n": float(friction_force(rig.params.friction, v))}


def spool_travel(timestep: float) -> dict:
    valve = dataclasses.replace(TEST_ACTUATOR.valve, damping=0.7)
    rig = SingleActuatorRig(params=TEST_ACTUATOR.replace(valve=valve), timestep=timestep, gravity=0.0)
    traj = rig.simulate(lambda t: valve.current_max, 0.03)
    return {"limit_m": valve.gain * valve.current_max, "max_m": float(np.max(traj.x_v))}


def run(settings: Settings, progress: bool = True) -> Result:
    rig = _rig(settings.timestep)
    speeds = np.geomspace(1.2e-3, 0.085, settings.points)  # measured: about 1 to 100 mm/s
    curve = [steady_friction(rig, s * v) for v in speeds for s in (1.0, -1.0)]
    b = breakaway(rig, settings.ramp_rate)
    trace = b.pop("trace")
    record = {"timestep_s": settings.timestep, "curve": curve,
              "breakaway": {k: b[k] for k in ("current_ma", "pressure_force_n", "static_friction_n")},
              "stuck_max_speed_m_s": b["stuck_max_speed_m_s"],
              "spool_travel": spool_travel(settings.timestep)}
    return Result(record, traces=trace)


def table(result: Result) -> str:
    rows = [dict(r, error_pct=100 * (r["friction_n"] / r["eq_3_48_n"] - 1)) for r in result["curve"]]
    b, s = result["breakaway"], result["spool_travel"]
    return "\n".join([
        columns(rows, ["velocity_m_s", "friction_n", "eq_3_48_n", "error_pct"]),
        f"breakaway at {b['current_ma']:.4g} mA: pressure force {b['pressure_force_n']:.4g} N "
        f"against F_s+ = {b['static_friction_n']:.4g} N; stuck before it: |v| <= "
        f"{result['stuck_max_speed_m_s']:.3g} m/s",
        f"spool under a 50 mA step, zeta 0.7: max {s['max_m'] * 1e3:.4g} mm, travel {s['limit_m'] * 1e3:.4g} mm",
    ])


def plots(result: Result, plot_dir) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from pathlib import Path

    tr = result.traces
    fig, (a, b) = plt.subplots(2, 1, sharex=True, figsize=(7, 6))
    a.plot(tr["t"], tr["force"], label="pressure force A_b p_b - A_t p_t")
    a.axhline(result["breakaway"]["static_friction_n"], color="k", ls="--", label="F_s+")
    a.set_ylabel("force [N]")
    a.legend()
    b.plot(tr["t"], 1e3 * tr["x_p"])
    b.set_ylabel("x_p [mm]")
    b.set_xlabel("t [s]  (current ramped from 0)")
    fig.tight_layout()
    fig.savefig(Path(plot_dir) / "friction_breakaway.png", dpi=120)
    fig, ax = plt.subplots(figsize=(7, 4))
    c = sorted(result["curve"], key=lambda r: r["velocity_m_s"])
    v = np.array([r["velocity_m_s"] for r in c])
    ax.plot(1e3 * v, [r["friction_n"] for r in c], "o", label="plant (steady pressure force)")
    vv = np.concatenate([-np.geomspace(0.1, 1e-4, 200), np.geomspace(1e-4, 0.1, 200)])
    ax.plot(1e3 * vv, friction_force(TEST_ACTUATOR.friction, vv), label="Eq 3.48")
    ax.set_xscale("symlog", linthresh=1.0)
    ax.set_xlabel("v [mm/s]")
    ax.set_ylabel("friction [N]")
    ax.legend()
    fig.tight_layout()
    fig.savefig(Path(plot_dir) / "friction_curve.png", dpi=120)
