"""The Ch. 5 road evaluation: the bus on the four-poster tracking a road, against the same
bus driven over the road directly (Sec. 5.5, Eq 5.14-5.15, Tables 5-1 to 5-3).

Each post tracks its wheel's road elevation (relative to the start, rear wheels delayed
by the wheelbase) under decentralized controllers with the thesis's gains: the NLC
position controller with poles at -1000 (front) and -900 (rear), or PID+Delta p with
P = 18 mA/cm, Delta p = 0.004 mA/MPa (front) and 3.5 mA/cm, 0.005 mA/MPa (rear); or the
valve-aware NLC (same poles). The controllers run at every physics step, 5 kHz: a
calibration run found the front PID+Delta p gain unstable at 1 kHz. Metrics: the
Euclidean position error per post (Eq 5.15), rms vertical accelerations (Eq 5.14) of the
sprung mass and the front and rear axles on the rig and on the road, the sprung-mass
acceleration PSD (Welch) and the Euclidean error between the two PSDs.
"""

from __future__ import annotations

import time

import mujoco
import numpy as np
from scipy import signal

from roadsim.assets import four_poster
from roadsim.assets.vehicles import CORNERS, TRANSIT_BUS, run_on_road
from roadsim.controllers import Measurement, NLCPosition, PIDDeltaP, ValveAwareNLC
from roadsim.envs.road_profile import WHEELS, WheelInputs, load
from roadsim.hydraulics import ROAD_SIMULATOR_ACTUATOR, ServoActuators
from roadsim.hydraulics import units as u

MPH = 0.44704  # m/s
CONTROLLERS = ("nlc", "nlc_valve", "pid_dp")
NLC_POLES = (-1000.0, -900.0)  # front, rear
PID_GAINS = ((18 * u.MA / u.CM, 0.004 * u.MA / u.MPA), (3.5 * u.MA / u.CM, 0.005 * u.MA / u.MPA))
THESIS_TABLE_5_1 = {  # Euclidean position error [mm], FL, FR, RR, RL
    (35, "pid_dp"): (0.166, 0.189, 0.645, 0.640), (35, "nlc"): (0.060, 0.072, 0.088, 0.072),
    (55, "pid_dp"): (0.338, 0.362, 0.897, 0.893), (55, "nlc"): (0.137, 0.162, 0.211, 0.177),
}


def make_controllers(kind: str, rate_hz: float, params=ROAD_SIMULATOR_ACTUATOR, plate_mass=63.5):
    """(front, rear) controllers, each for two posts."""
    if kind not in CONTROLLERS:
        raise ValueError(f"controller = {kind!r}; allowed: {', '.join(CONTROLLERS)}")
    if kind == "pid_dp":
        return tuple(PIDDeltaP(params, rate_hz, k_p=k_p, k_dp=k_dp) for k_p, k_dp in PID_GAINS)
    if kind == "nlc":
        return tuple(NLCPosition(params, rate_hz, plate_mass, poles=[p] * 3) for p in NLC_POLES)
    return tuple(ValveAwareNLC(params, rate_hz, plate_mass, poles=[p] * 3,
                               valve_frequency=params.valve.frequency, valve_damping=params.valve.damping,
                               spool_bandwidth=600.0) for p in NLC_POLES)


def _rms(x):
    return float(np.sqrt(np.mean(np.square(x))))


def evaluate(kind: str, speed_mph: float, road="default", t_end: float | None = None,
             rig: four_poster.FourPosterRig | None = None, progress: bool = False) -> dict:
    """Runs the road on the rig and on the road; returns the Table 5-1/5-2/5-3 metrics."""
    from tqdm import tqdm

    rig = four_poster.FourPosterRig() if rig is None else rig
    vehicle = rig.vehicle
    speed = speed_mph * MPH
    inputs = WheelInputs(load(road), speed, vehicle.wheelbase)
    duration = inputs.duration if t_end is None else min(t_end, inputs.duration)
    model = rig.model()
    data = mujoco.MjData(model)
    four_poster.reset(model, data)
    act = ServoActuators(model)
    dt = model.opt.timestep
    n = int(duration / dt)
    front, rear = make_controllers(kind, 1.0 / dt, rig.actuator, rig.plate_mass)
    z0 = inputs(np.zeros(1))[0][:, 0]
    tires = [model.sensor(f"tire_{c}_suspension").adr[0] for c in CORNERS]
    acc = {k: model.sensor(f"{four_poster.VEHICLE_PREFIX}acc_{s}").adr[0] + 2
           for k, s in (("sprung", "body"), ("front_unsprung", "axle_front"), ("rear_unsprung", "axle_rear"))}
    x_log, ref_log = np.zeros((n, 4)), np.zeros((n, 4))
    acc_log = {k: np.zeros(n) for k in acc}
    g = -model.opt.gravity[2]
    start = time.perf_counter()
    for k in tqdm(range(n), disable=not progress, desc=f"{kind} {speed_mph:g} mph"):
        t = k * dt
        mujoco.mj_forward(model, data)
        ref = inputs(np.array([t]))[:, :, 0]
        ref[0] -= z0
        p = act.chamber_pressures(data)
        spool = act.spool(data)
        tire = data.sensordata[np.array(tires)[:, None] + np.arange(3)]
        m = Measurement(x_p=act.piston_positions(data), v_p=act.piston_velocities(data),
                        a_p=data.qacc[:4].copy(), p_b=p[:, 0], p_t=p[:, 1],
                        load_force=tire[:, 2], load_force_rate=np.array(rig.vehicle.tire_stiffness) * tire[:, 1],
                        x_v=spool[:, 0], v_v=spool[:, 1])
        cur = np.empty(4)
        for ctrl, idx in ((front, [0, 1]), (rear, [2, 3])):
            cur[idx] = ctrl(t, m.select(idx), ref[:, idx])
        act.set_currents(data, cur)
        x_log[k] = data.qpos[:4]
        ref_log[k] = ref[0]
        for key, adr in acc.items():
            acc_log[key][k] = data.sensordata[adr] - g
        mujoco.mj_step(model, data)
        if not np.all(np.isfinite(data.qpos)):
            raise RuntimeError(f"the rig diverged at t = {t:.3f} s")
    wall = time.perf_counter() - start
    t_road, s_road, road_model = run_on_road(vehicle, inputs, n * dt, dt)
    road_acc = {k: s_road[:, road_model.sensor(f"acc_{s}").adr[0] + 2] - g
                for k, s in (("sprung", "body"), ("front_unsprung", "axle_front"), ("rear_unsprung", "axle_rear"))}
    skip = int(0.5 / dt)  # the first 0.5 s, while the loops pick up the road
    eucl = {w: 1e3 * _rms(x_log[skip:, i] - ref_log[skip:, i]) for i, w in enumerate(WHEELS)}
    fs = 1.0 / dt
    f, psd_rig = signal.welch(acc_log["sprung"][skip:], fs=fs, nperseg=min(16384, n - skip))
    _, psd_road = signal.welch(road_acc["sprung"][skip:], fs=fs, nperseg=min(16384, n - skip))
    band = f <= 50.0
    return {
        "controller": kind, "speed_mph": speed_mph, "duration_s": n * dt,
        "euclidean_position_error_mm": eucl,
        "rms_accel_g": {k: _rms(v[skip:]) / g for k, v in acc_log.items()},
        "rms_accel_on_road_g": {k: _rms(v[skip:]) / g for k, v in road_acc.items()},
        "psd_euclidean_error": _rms(psd_rig[band] - psd_road[band]),
        "realtime_factor": n * dt / wall,
        "thesis_euclidean_position_error_mm": dict(zip(WHEELS, THESIS_TABLE_5_1.get((int(speed_mph), kind), (None,) * 4))),
        "psd": {"f_hz": f[band].tolist(), "rig": psd_rig[band].tolist(), "road": psd_road[band].tolist()},
        "_trace": (np.arange(n) * dt, x_log, ref_log),
    }


def plot(result: dict, plot_dir) -> None:
    """Fig 5.11-style rear-left plate tracking (a 2 s window) and the sprung-mass PSDs."""
    import pathlib

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    plot_dir = pathlib.Path(plot_dir)
    plot_dir.mkdir(parents=True, exist_ok=True)
    t, x, ref = result["_trace"]
    name = f"road_{result['controller']}_{result['speed_mph']:g}mph"
    window = (t >= t[-1] / 2) & (t <= t[-1] / 2 + 2.0)
    fig, (ax_x, ax_e) = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
    ax_x.plot(t[window], 1e3 * ref[window, 3], "k", lw=1, label="road (RL)")
    ax_x.plot(t[window], 1e3 * x[window, 3], lw=0.9, label=f"plate RL, {result['controller']}")
    ax_e.plot(t[window], 1e3 * (x[window, 3] - ref[window, 3]), lw=0.9)
    ax_x.set(ylabel="position [mm]", title=f"Rear-left load plate, {result['speed_mph']:g} mph (cf. Fig 5.11)")
    ax_e.set(ylabel="error [mm]", xlabel="time [s]")
    for ax in (ax_x, ax_e):
        ax.grid(True, alpha=0.3)
    ax_x.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(plot_dir / f"{name}_tracking.png", dpi=120)
    plt.close(fig)
    psd = result["psd"]
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.semilogy(psd["f_hz"], psd["road"], "k", lw=1, label="on the road")
    ax.semilogy(psd["f_hz"], psd["rig"], lw=0.9, label=f"on the rig, {result['controller']}")
    ax.set(xlabel="frequency [Hz]", ylabel="PSD [(m/s^2)^2/Hz]",
           title=f"Sprung-mass vertical acceleration, {result['speed_mph']:g} mph (cf. Fig 5.12)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(plot_dir / f"{name}_psd.png", dpi=120)
    plt.close(fig)
