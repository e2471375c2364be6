"""The Ch. 5 road evaluation: a vehicle on its multi-post rig (the bus on the four-poster,
by default) tracking a road, against the same vehicle driven over the road directly (Sec.
5.5, Eq 5.14-5.15).

Each post tracks its wheel's road elevation (relative to the start, each axle's wheels
delayed by its distance behind the front axle) under decentralized inner loops with the
thesis's gains
(``roadsim.setups.ROAD_SIMULATOR``): the NLC position controller, PID+Delta p or the
valve-aware NLC, run natively inside the plugin (``roadsim.controllers.native``) at every
physics step, 5 kHz. ``run_on_rig`` drives them with ``mujoco.rollout``; ``evaluate``
returns the metrics of the thesis's Tables 5-1 to 5-3 after the first 0.5 s: the Euclidean
position error per post (Eq 5.15), rms vertical accelerations (Eq 5.14) of the sprung mass
and of each axle (the vehicle model's ``accelerometers``) on the rig and on the road, the
sprung-mass acceleration PSD
(Welch, of the acceleration in g, 0-50 Hz) and the Euclidean error between the two PSDs
[g^2/Hz], the thesis's unit in Table 5-3; and what the rig could not do (``faults``).

A run is built first (``road_setup``: the rig with its loops and plant, and the road's
drive, prepared by ``roads.drive.prepare``: high-passed, tapered, checked against the rig's
limits; a drive beyond them is refused unless scaled to fit), then run (``evaluate``).

The run streams: the rig and the on-road vehicle are rolled out chunk by chunk
(``mujoco.rollout``, ``CHUNK_S`` at a time) and the metrics kept as running sums
(``runs.streaming``: mean squares, Welch's PSD segment by segment, fault times), so memory
does not grow with the road's length. Kept for plots and video: every ``stride``-th step
of the whole run (at most ``TRACE_POINTS``), every step of the ``ZOOM_S`` from mid-run,
and with ``state_every`` every step and every ``state_every``-th state of the first
``video_seconds``.
"""

from __future__ import annotations

import dataclasses
import time

import mujoco
import numpy as np

from roadsim.assets import four_poster
from roadsim.assets.vehicles import TRANSIT_BUS, rollout_on_road, vertical_acceleration_address
from roadsim.roads import drive as drives
from roadsim.roads.road_profile import MPH
from roadsim.roads.spec import Road
from roadsim.runs.streaming import MeanSquare, Welch
from roadsim.hydraulics import schema
from roadsim.hydraulics.accessor import FAULTS, ServoActuators
from roadsim.hydraulics.mjcf import SENSOR_SUFFIX
from roadsim.hydraulics.uncertainty import perturbed
from roadsim.setups import ROAD_SIMULATOR, LoopGains, axle_controllers

ACCELS = tuple(TRANSIT_BUS.accelerometers())
"""The vertical accelerations of Table 5-2: the body and the front and rear axles (any
vehicle's are its model's ``accelerometers``)."""

SKIP_S = 0.5
"""Left out of the metrics [s]: the start, while the loops pick up the road."""

CHUNK_S = 0.5
"""[s] of simulation per ``mujoco.rollout`` call."""
TRACE_POINTS = 20_000
"""Most samples of the whole-run trace kept for the plots (the run decimated to fit)."""
ZOOM_S = 2.0
"""[s] from mid-run kept at every step (the plots' zoom)."""
PSD_SEGMENT = 16384
"""Welch segment length [samples] at the 5 kHz step (at most the record after the skip); at
another step the same duration."""
FLOOR_MARGIN = 1e3
"""[Pa] above the pressure floor that counts as at the floor (the plugin holds a chamber at
the floor exactly; the margin only absorbs the sensor's round-off)."""


def _accelerometer_addresses(model: mujoco.MjModel, sensors: dict, prefix: str = "") -> list[list[int]]:
    """The sensordata addresses of the vertical values of each group of a vehicle model's
    ``accelerometers`` (its sensors prefixed by ``prefix`` on a rig)."""
    return [[vertical_acceleration_address(model, prefix + s) for s in group] for group in sensors.values()]


def _vertical_accelerations(sensordata: np.ndarray, addresses: list[list[int]]) -> np.ndarray:
    """(steps, groups): each group's mean vertical acceleration [m/s^2], gravity included
    (the mean of one sensor is its value, bit for bit), column-major as the sensors'
    columns read by a list of indices are, so that the running sums
    (``streaming.MeanSquare``'s einsum, whose summation follows the memory order) are too."""
    return np.asfortranarray(np.column_stack([sensordata[:, a].mean(axis=1) for a in addresses]))


def _rms(x) -> float:
    """Root mean square over the samples (Eq 5.14, 5.15)."""
    return float(np.sqrt(np.mean(np.square(x))))


def rig_for(kind: str, spool_frequency: float | None = None, rig: four_poster.PostRig | None = None,
            plant: dict[str, float] | None = None, gains: LoopGains | None = None):
    """The rig (default the thesis's four-poster) running ``kind``'s loops natively at its
    hydraulic rate (5 kHz), one per post (``PostRig.axle_loops``),
    optionally with another spool natural frequency [Hz] (plant and the controllers'
    nominal model alike), a plant mismatch (``plant`` maps parameters of
    ``hydraulics.uncertainty.PARAMETERS`` to the plant's factors against the controllers'
    nominal model, ``uncertainty.perturbed``) and other gains (default: the thesis's,
    ``ROAD_SIMULATOR``). A post with its own actuator (``PostRig.post_actuators``) gets its
    loop on that actuator as the nominal model."""
    rig = four_poster.FourPosterRig() if rig is None else rig

    def nominal(params):
        if spool_frequency is None:
            return params
        return params.replace(valve=dataclasses.replace(params.valve, frequency=float(spool_frequency)))

    def loops(params):  # (front, rear)
        return axle_controllers(kind, ROAD_SIMULATOR, rate_hz=1.0 / rig.hydraulic_step, params=params, gains=gains,
                                moving_mass=rig.plate_mass)

    def plant_of(params):
        return perturbed(params, plant) if plant else params

    params = nominal(rig.actuator)
    own = {w: nominal(a) for w, a in rig.post_actuators.items()}
    pairs = {w: loops(a) for w, a in own.items()}
    front, rear = loops(params)
    controllers = tuple(rig.axle_loops(*pairs.get(w, (front, rear)))[k] for k, w in enumerate(rig.wheels))
    return dataclasses.replace(rig, actuator=plant_of(params), post_actuators={w: plant_of(a) for w, a in own.items()},
                               controllers=controllers)


@dataclasses.dataclass
class RigRun:
    """A rig run: x [m] of the posts after each step, the sensordata of each step (its
    start), the wall time [s], and every ``state_every``-th full-physics state (or None)."""

    model: mujoco.MjModel
    x: np.ndarray
    sensordata: np.ndarray
    wall_s: float
    states: np.ndarray | None = None


def post_addresses(model: mujoco.MjModel) -> list[int]:
    """Indices of the posts' joint positions (x_p) in the mjSTATE_FULLPHYSICS vector, in
    actuator order (``four_poster.post_names``)."""
    qpos = mujoco.mj_stateSize(model, mujoco.mjtState.mjSTATE_TIME)
    return [qpos + model.jnt_qposadr[model.actuator_trnid[i, 0]] for i in range(model.nu)]


def rollout_rig(model: mujoco.MjModel, inputs, n: int, consume, progress: bool = False, desc: str = "rig") -> float:
    """Drives the rig ``model``'s native loops along ``inputs`` (t -> (4 derivatives, posts,
    len(t)) in the model's post order, a ``Drive`` or a ``WheelInputs``) for n steps from equilibrium with
    ``mujoco.rollout`` (the reference of each step written to userdata, no Python in the
    loop), ``CHUNK_S`` at a time: ``consume(k, states, sensordata)`` gets each chunk (steps
    k, k + 1, ...: the full-physics states after each step, the sensors at its start), as
    views of output arrays that the next chunk overwrites (made once: a fresh pair per call
    cost 9 % of the rollout's time, their pages faulted in anew; copy what is kept).
    Raises if the rig diverges; returns the wall time [s]."""
    from mujoco import rollout
    from tqdm import tqdm

    data = mujoco.MjData(model)
    four_poster.reset(model, data)
    dt = model.opt.timestep
    z0 = inputs(np.zeros(1))[:, :, 0]
    physics = mujoco.mjtState.mjSTATE_FULLPHYSICS
    state = np.empty(mujoco.mj_stateSize(model, physics))
    mujoco.mj_getState(model, data, state, physics)
    chunk = max(1, int(round(CHUNK_S / dt)))
    rows = min(n, chunk)
    out_states, out_sensors = np.empty((1, rows, state.size)), np.empty((1, rows, model.nsensordata))
    start = time.perf_counter()
    with tqdm(total=n, disable=not progress, desc=desc, unit="step") as bar:
        for k in range(0, n, chunk):
            tk = np.arange(k, min(n, k + chunk)) * dt
            ref = inputs(tk)  # (4 derivatives, posts, steps)
            ref[0] -= z0[0][:, None]
            block = np.concatenate([np.broadcast_to(tk, (1, ref.shape[1], tk.size)), ref], axis=0)  # (5, posts, steps)
            control = block.transpose(2, 1, 0).reshape(1, tk.size, -1)
            states, sensors = rollout.rollout(model, data, state, control,
                                              control_spec=mujoco.mjtState.mjSTATE_USERDATA,
                                              state=out_states[:, :tk.size], sensordata=out_sensors[:, :tk.size])
            if not np.all(np.isfinite(states)):
                bad = k + int(np.argmax(~np.all(np.isfinite(states[0]), axis=1)))
                raise RuntimeError(f"the rig diverged at t = {bad * dt:.4f} s")
            consume(k, states[0], sensors[0])
            state = states[0, -1].copy()
            bar.update(tk.size)
    return time.perf_counter() - start


def run_on_rig(rig: four_poster.PostRig, inputs, n: int, progress: bool = False,
               desc: str = "rig", state_every: int | None = None, model: mujoco.MjModel | None = None,
               faults: "Faults | None" = None, sensors: list[int] | None = None) -> RigRun:
    """``rollout_rig`` of ``rig`` (or of its compiled ``model``) with every step's post
    positions and sensordata kept (for short runs; ``evaluate`` streams): all of it, or
    only its columns ``sensors`` (in that order); each chunk also counted by ``faults`` if
    given."""
    model = rig.model() if model is None else model
    posts = post_addresses(model)
    columns = slice(None) if sensors is None else np.asarray(sensors, dtype=int)
    x, sens = np.empty((n, len(posts))), np.empty((n, model.nsensordata if sensors is None else len(sensors)))
    kept = []

    def consume(k, states, sensordata):
        x[k:k + len(states)] = states[:, posts]
        sens[k:k + len(states)] = sensordata[:, columns]
        if faults is not None:
            faults.add(states, sensordata)
        if state_every:
            first = (-(k + 1)) % state_every  # keep the states after steps state_every - 1, 2 state_every - 1, ...
            kept.append(states[first::state_every].copy())

    wall = rollout_rig(model, inputs, n, consume, progress, desc)
    return RigRun(model, x, sens, wall, np.concatenate(kept) if state_every else None)


class RoadEvaluation(dict):
    """The metrics of a road run (this mapping, JSON-ready; see ``evaluate``), with the
    samples kept for plots and video (module docstring).

    Attributes:
      t: times of the kept samples [s] (after their physics step), increasing.
      x: the posts' plate positions at those times [m], (samples, posts), in the rig's
        ``wheels`` order (``posts``).
      reference: the posts' references at those times [m], (samples, posts).
      posts: the posts' names.
      zoom: mask of ``t`` over the ``ZOOM_S`` from mid-run (every step).
      model: the rig's ``MjModel``.
      states: every ``state_every``-th full-physics state of the first ``video_seconds``,
        or None; state j is the one after step (j + 1) state_every - 1.
    """

    def __init__(self, metrics: dict, t, x, reference, zoom, model, states=None):
        super().__init__(metrics)
        self.t, self.x, self.reference, self.zoom, self.model, self.states = t, x, reference, zoom, model, states
        self.posts = four_poster.post_names(model)


class Faults:
    """What the rig could not do, per post, counted step by step: time [s] with the piston
    in an end-stop cushion (|x_p| > stroke / 2, the plugin's cushions), with a chamber at
    the pressure floor (cavitation), with the valve current at +-i_max (saturated), and the
    plugin's sticky fault bits after the run (``schema.FAULTS``), for the posts of the
    rig ``model`` (``four_poster.post_names``), each against its actuator of ``rig``
    (``PostRig.actuator_of``)."""

    def __init__(self, model: mujoco.MjModel, rig: four_poster.PostRig):
        act = ServoActuators(model)
        y = {name: slot.offset for name, slot in schema.SERVOACTUATOR_SENSOR.items()}
        adr = np.array([model.sensor(name + SENSOR_SUFFIX).adr[0] for name in act.names])
        self._p = np.stack([adr + y["p_b"], adr + y["p_t"]])
        self._i = adr + y["valve_current"]
        self.posts = four_poster.post_names(model)
        self._fault = [act.state_address(k, model) + schema.ACTUATOR_STATE["faults"].offset
                       for k in range(len(self.posts))]
        self._posts = post_addresses(model)
        actuators = [rig.actuator_of(w) for w in self.posts]
        self._half = np.array([0.5 * a.stroke for a in actuators])
        self._floor = np.array([a.pressure_floor + FLOOR_MARGIN for a in actuators])
        self._i_max, self._dt = np.array([a.valve.current_max for a in actuators]), model.opt.timestep
        self.steps = np.zeros((3, len(self.posts)), dtype=np.int64)
        self.bits = np.zeros(len(self.posts), dtype=np.int64)

    def add(self, states, sensors) -> None:
        """A chunk: the states after each step and the sensors at its start."""
        self.steps[0] += np.count_nonzero(np.abs(states[:, self._posts]) > self._half, axis=0)
        self.steps[1] += np.count_nonzero(np.min(sensors[:, self._p], axis=1) <= self._floor, axis=0)
        self.steps[2] += np.count_nonzero(np.abs(sensors[:, self._i]) >= self._i_max * (1 - 1e-9), axis=0)
        self.bits = states[-1, self._fault].astype(np.int64)

    def record(self) -> dict:
        """``{post: {"end_stop_s", "cavitation_s", "current_saturated_s", "fault_bits": [names]}}``."""
        seconds = self.steps * self._dt
        return {w: {"end_stop_s": float(seconds[0, p]), "cavitation_s": float(seconds[1, p]),
                    "current_saturated_s": float(seconds[2, p]),
                    "fault_bits": [name for bit, name in sorted(FAULTS.items()) if int(self.bits[p]) & bit]}
                for p, w in enumerate(self.posts)}


RUN_FAILURE_BITS = ("integration_failure", "diverged")
"""Fault bits (``schema.FAULTS``) after which a run's numbers are not the rig's: the implicit
pressure update failed and held the state, or MuJoCo reset a diverged state."""


def end_stop_posts(record) -> list[str]:
    """Where a record (nested dicts and lists) holds ``faults``: the runs' posts that
    touched an end stop, as "PATH: POST (s)" strings."""
    return _posts(record, lambda f: f.get("end_stop_s") and f"{f['end_stop_s']:.4g} s")


def failed_posts(record) -> list[str]:
    """Where a record holds ``faults``: the runs' posts with a ``RUN_FAILURE_BITS`` bit, as
    "PATH: POST BITS" strings."""
    return _posts(record, lambda f: ", ".join(b for b in f.get("fault_bits", ()) if b in RUN_FAILURE_BITS))


def _posts(record, describe) -> list[str]:
    """"PATH: POST DESCRIPTION" of every post in the record's ``faults`` for which
    ``describe(its faults)`` is not empty."""
    found = []

    def walk(value, path):
        if isinstance(value, dict):
            faults = value.get("faults")
            if isinstance(faults, dict):
                found.extend(f"{path or 'run'}: {w} {text}" for w, f in faults.items()
                             if isinstance(f, dict) and (text := describe(f)))
            for key, v in value.items():
                if key != "faults":
                    walk(v, f"{path}.{key}" if path else str(key))
        elif isinstance(value, list):
            for k, v in enumerate(value):
                walk(v, f"{path}[{k}]")

    walk(record, "")
    return found


@dataclasses.dataclass(frozen=True)
class RoadSetup:
    """A road run, built: the rig with its loops and plant, the drive it plays, the drive's
    check and how the results name the road.

    Attributes:
      controller: the inner loops' kind (``controllers.kinds.NAMES``).
      rig: the multi-post rig with those loops (``rig_for``).
      speed_mph: the vehicle's speed on the road [mph].
      drive: the posts' drive, checked against ``rig``'s limits.
      report: the check's (and a road's preparation's) report (``drive.check``, ``drive.prepare``).
      road: the road's name in the results (``roads.spec.Road.name``).
      bundled_road: the bundled road (the thesis's columns are shown beside it when whole).
      whole_road: the drive is the whole road (``roads.spec.Road.whole``).
    """

    controller: str
    rig: four_poster.PostRig
    speed_mph: float
    drive: drives.Drive
    report: dict
    road: str
    bundled_road: bool = False
    whole_road: bool = True


def road_setup(kind: str, speed_mph: float, road: Road, *, rig: four_poster.PostRig | None = None,
               spool_frequency: float | None = None, plant: dict[str, float] | None = None,
               highpass_wavelength_m: float = drives.DEFAULT_HIGHPASS_WAVELENGTH_M,
               scale_to_fit: bool = False) -> RoadSetup:
    """The road run of ``road`` at ``speed_mph`` on the rig under ``kind``'s loops
    (``rig_for``, with the plant factors ``plant``): a drive as it is, checked against the
    rig's limits (``drive.check``); a profile prepared for the rig with
    ``highpass_wavelength_m`` (``drive.prepare``); either refused beyond the limits unless
    ``scale_to_fit``. A drive's report adds ``file``: its ``name`` and ``duration_s``."""
    rig = rig_for(kind, spool_frequency, rig, plant)
    limits = drives.RigLimits.of(rig)
    if isinstance(road.source, drives.Drive):  # a drive file: reported under its own name and duration
        drive, report = drives.check(road.source, limits, scale_to_fit)
        report = {"file": {"name": road.name, "duration_s": road.source.duration}, **report}
    else:
        drive, report = drives.prepare(road.source, speed_mph * MPH, rig.vehicle.lags(), highpass_wavelength_m,
                                       limits=limits, scale_to_fit=scale_to_fit)
    return RoadSetup(kind, rig, speed_mph, drive, report, road.name, road.bundled, road.whole)


def evaluate(setup: RoadSetup, t_end: float | None = None, progress: bool = False,
             state_every: int | None = None, video_seconds: float | None = None) -> RoadEvaluation:
    """Runs ``setup`` on the rig and its vehicle on the road, for the first ``t_end`` [s]
    (default: all of it), streaming (module docstring).

    Returns the metrics: ``controller``, ``speed_mph``, ``road``, ``bundled_road`` (the
    thesis's road stand-in), ``whole_road`` (all of the road's drive played),
    ``duration_s``, ``spool_frequency_hz``,
    ``euclidean_position_error_mm`` per post (Eq 5.15), ``rms_accel_g`` and
    ``rms_accel_on_road_g`` of the vehicle's ``accelerometers`` (Eq 5.14, in g; the bus's
    ``ACCELS``), ``psd_euclidean_error``
    [g^2/Hz], ``faults`` (``Faults.record``), ``drive`` (the preparation's report),
    ``realtime_factor`` and the PSDs under ``psd`` (``f_hz``, ``rig``, ``road``); with
    ``state_every``, the states of the first ``video_seconds`` (default all) for a video.
    """
    rig, drive, kind, speed_mph = setup.rig, setup.drive, setup.controller, setup.speed_mph
    duration = drive.duration if t_end is None else min(t_end, drive.duration)
    dt = rig.timestep
    n = int(duration / dt)
    skip = int(SKIP_S / dt)
    if n <= skip:
        raise ValueError(f"road {drive.name!r} gives a run of {n * dt:.3g} s at {speed_mph:g} mph; allowed: longer "
                         f"than the metrics' settling skip, {SKIP_S:g} s")
    model = rig.model()
    g = -model.opt.gravity[2]
    sensors = rig.vehicle.accelerometers()
    z0 = drive(np.zeros(1))[0][:, 0]
    posts = post_addresses(model)
    error = MeanSquare(len(posts), skip)
    rig_acc, road_acc = MeanSquare(len(sensors), skip), MeanSquare(len(sensors), skip)
    nperseg = min(int(round(PSD_SEGMENT * ROAD_SIMULATOR.timestep / dt)), n - skip)
    welch_rig, welch_road = Welch(1.0 / dt, nperseg, skip), Welch(1.0 / dt, nperseg, skip)
    faults = Faults(model, rig)
    stride = max(1, -(-n // TRACE_POINTS))
    mid = n // 2
    zoom = (mid, mid + int(round(ZOOM_S / dt)))
    head = 0 if state_every is None else n if video_seconds is None else min(n, int(round(video_seconds / dt)))
    kept, states_kept = [], []
    rig_adr = _accelerometer_addresses(model, sensors, four_poster.VEHICLE_PREFIX)

    def consume(k, states, sens):
        steps = np.arange(k, k + len(states))
        t_after = (steps + 1) * dt  # states[j] is the state after step k + j
        x = states[:, posts]
        ref = (drive(t_after, 1)[0] - z0[:, None]).T
        error.add(x - ref)
        acc = _vertical_accelerations(sens, rig_adr) - g
        rig_acc.add(acc)
        welch_rig.add(acc[:, 0] / g)
        faults.add(states, sens)
        keep = (steps % stride == 0) | ((steps >= zoom[0]) & (steps < zoom[1])) | (steps < head)
        kept.append((t_after[keep], x[keep], ref[keep]))
        if state_every and k < head:
            first = (-(k + 1)) % state_every
            states_kept.append(states[first:max(0, head - k):state_every].copy())

    wall = rollout_rig(model, drive, n, consume, progress, f"{kind} {speed_mph:g} mph")

    road_adr = []  # the road model's sensor addresses, found on the first chunk

    def consume_road(road_model, s_road):
        if not road_adr:
            road_adr.extend(_accelerometer_addresses(road_model, sensors))
        acc = _vertical_accelerations(s_road, road_adr) - g
        road_acc.add(acc)
        welch_road.add(acc[:, 0] / g)

    rollout_on_road(rig.vehicle, drive, n * dt, consume_road, dt, CHUNK_S)
    f, psd_rig = welch_rig.psd()
    _, psd_road = welch_road.psd()
    band = f <= 50.0
    t_kept, x_kept, ref_kept = (np.concatenate(a) for a in zip(*kept))
    metrics = {
        "controller": kind, "speed_mph": speed_mph, "vehicle": rig.vehicle.name,
        "road": setup.road, "bundled_road": setup.bundled_road,
        "whole_road": setup.whole_road and n == int(drive.duration / dt),
        "duration_s": n * dt, "spool_frequency_hz": rig.actuator.valve.frequency,
        "euclidean_position_error_mm": dict(zip(rig.wheels, (1e3 * error.rms()).tolist())),
        "rms_accel_g": dict(zip(sensors, (rig_acc.rms() / g).tolist())),
        "rms_accel_on_road_g": dict(zip(sensors, (road_acc.rms() / g).tolist())),
        "psd_euclidean_error": _rms(psd_rig[band] - psd_road[band]),
        "faults": faults.record(), "drive": setup.report,
        "realtime_factor": n * dt / wall,
        "psd": {"f_hz": f[band].tolist(), "rig": psd_rig[band].tolist(), "road": psd_road[band].tolist()},
    }
    in_zoom = (t_kept > zoom[0] * dt) & (t_kept <= zoom[1] * dt)
    return RoadEvaluation(metrics, t_kept, x_kept, ref_kept, in_zoom, model,
                          np.concatenate(states_kept) if state_every else None)
