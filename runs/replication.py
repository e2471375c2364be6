"""A vehicle's responses for response replication (``controllers.replication``): the
target (the vehicle driven on a road, or a file of measured responses) and the rig's
response to a drive, as the same channels at one sample rate.

**Channels** (``channels_of`` a vehicle's wheels, the bus's ``CHANNELS``; groups of them
by name, ``channel_names``), read from the vehicle's sensors on the rig and on the road
alike, one per wheel named by it (FL FR RR RL on the bus; FL FR ML MR RL RR on a
three-axle truck):

* ``spindle_accel`` (the default): the vertical proper acceleration (a - g) of each
  wheel centre, ``acc_spindle_<wheel>`` [m/s^2]. The bus has rigid axles (bounce and
  roll), so a "spindle" is the axle's end at the wheel, where a lab bolts its spindle
  accelerometer; one channel per post, so H is square.
* ``sprung_accel``: the body's bounce (vertical proper acceleration at the centre of
  gravity, ``acc_body``) [m/s^2], pitch and roll angular accelerations (``angacc_body``,
  world y and x) [rad/s^2].
* ``tire_force``: each tire's force (compressive positive, ``tire_<wheel>_suspension``) [N].
* ``post_displacement``: the wheel base's elevation [m]: the load plate on the rig, the
  road under the wheel on the road (relative to the start).

The sprung mass's proper acceleration at its centre of gravity (x, y, z) comes with every
run for the ISO 2631-1 metrics (``SPRUNG_XYZ``).

**Rate.** Rig and road run at the physics rate (5 kHz); responses are decimated to
``RATE_HZ`` (polyphase FIR, ``scipy.signal.resample_poly``, zero phase), the drive's
sample rate. 1 kHz keeps the ISO weightings' band (to 100 Hz) and is ten times a 30 Hz
replication band.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from scipy import signal

from roadsim.assets import four_poster
from roadsim.assets.vehicles import TRANSIT_BUS, run_on_road, vertical_acceleration_address
from roadsim.controllers import replication
from roadsim.controllers.replication import PlantError
from roadsim.roads import drive as drives
from roadsim.roads import channels, time_history
from roadsim.runs.road_evaluation import Faults, rig_for, run_on_rig
from roadsim.roads.road_profile import MPH, WHEELS, RoadProfile, WheelInputs
from roadsim.hydraulics import schema

RATE_HZ = 1000.0
"""Sample rate of drives and responses [Hz] (module docstring)."""

WHEEL_GROUPS = {"spindle_accel": "m/s^2", "tire_force": "N", "post_displacement": "m"}
"""The channel groups of one channel per wheel, ``<group>_<wheel>``, and their unit."""
BODY_CHANNELS = {"bounce_accel": "m/s^2", "pitch_accel": "rad/s^2", "roll_accel": "rad/s^2"}
"""The ``sprung_accel`` group's channels and their units."""


def channels_of(wheels: tuple[str, ...] = WHEELS) -> dict[str, tuple[tuple[str, str], ...]]:
    """The channel groups of a vehicle of ``wheels`` (its model's ``wheels``, default the
    bus's): (name, unit) of each channel (module docstring), in the wheels' order."""
    groups = {g: tuple((f"{g}_{w}", unit) for w in wheels) for g, unit in WHEEL_GROUPS.items()}
    return {"spindle_accel": groups["spindle_accel"], "sprung_accel": tuple(BODY_CHANNELS.items()),
            "tire_force": groups["tire_force"], "post_displacement": groups["post_displacement"]}


CHANNELS = channels_of()
"""The bus's channel groups (every vehicle has the same groups, ``channels_of``)."""


def unit(name: str) -> str:
    """A channel's unit (``channels_of``)."""
    return BODY_CHANNELS.get(name) or WHEEL_GROUPS[name.rsplit("_", 1)[0]]

SPRUNG_XYZ = ("sprung_x", "sprung_y", "sprung_z")
"""The sprung mass's proper acceleration at its centre of gravity, world x, y, z [m/s^2]."""

_TIRE_FORCE = schema.SUSPENSION_SENSOR["force"].offset


def channel_names(groups, wheels: tuple[str, ...] = WHEELS) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """(names, units) of the channels of ``groups`` (names of ``CHANNELS``) of a vehicle of
    ``wheels``, in order."""
    if isinstance(groups, str):
        groups = (groups,)
    unknown = [g for g in groups if g not in CHANNELS]
    if unknown or not groups:
        raise ValueError(f"channels = {' '.join(groups)!r}; allowed: one or more of {', '.join(CHANNELS)}")
    every = channels_of(wheels)
    pairs = [c for g in groups for c in every[g]]
    return tuple(n for n, _ in pairs), tuple(u for _, u in pairs)


def _sensor_columns(model, prefix: str, wheels: tuple[str, ...]) -> dict:
    """Column of each channel (and of ``SPRUNG_XYZ``) in the model's sensordata; the
    post displacements come from elsewhere (None)."""
    g = -model.opt.gravity[2]
    body = int(model.sensor(f"{prefix}acc_body").adr[0])
    ang = int(model.sensor(f"{prefix}angacc_body").adr[0])
    cols = {f"spindle_accel_{w}": (vertical_acceleration_address(model, f"{prefix}acc_spindle_{w.lower()}"), g)
            for w in wheels}
    cols.update({"bounce_accel": (body + 2, g), "pitch_accel": (ang + 1, 0.0), "roll_accel": (ang, 0.0)})
    cols.update({f"tire_force_{w}": (int(model.sensor(f"tire_{w.lower()}_suspension").adr[0]) + _TIRE_FORCE, 0.0)
                 for w in wheels})
    cols.update({"sprung_x": (body, 0.0), "sprung_y": (body + 1, 0.0), "sprung_z": (body + 2, g)})
    return cols


def _kept_columns(cols: dict, names) -> tuple[list[int], dict]:
    """(the sensordata columns that the channels ``names`` and ``SPRUNG_XYZ`` read, in
    increasing order; ``cols`` (``_sensor_columns``) of those, renumbered onto that
    selection): what a run keeps of its sensordata for ``_responses``."""
    used = [n for n in (*names, *SPRUNG_XYZ) if n in cols]
    adr = sorted({cols[n][0] for n in used})
    return adr, {n: (adr.index(cols[n][0]), cols[n][1]) for n in used}


def _decimated(x, physics_rate_hz: float) -> np.ndarray:
    """``x`` (steps, ...) at the physics rate down to ``RATE_HZ``."""
    q = int(round(physics_rate_hz / RATE_HZ))
    return signal.resample_poly(x, 1, q, axis=0)


@dataclasses.dataclass(frozen=True)
class Responses:
    """A run's channels (samples, channels) at ``RATE_HZ`` and the sprung mass's (samples,
    3) acceleration (``SPRUNG_XYZ``)."""

    channels: np.ndarray
    sprung: np.ndarray


def _responses(sensordata, cols: dict, posts, names, physics_rate_hz: float, wheels: tuple[str, ...]) -> Responses:
    """The channels ``names`` of a run of a vehicle of ``wheels`` (its ``sensordata`` read
    at ``cols``, ``_sensor_columns``' or ``_kept_columns``'; ``posts``: the wheel bases'
    elevations, (steps, wheels)) and the sprung mass's acceleration, decimated."""
    columns = []
    for name in names:
        if name.startswith("post_displacement_"):
            columns.append(posts[:, wheels.index(name.rsplit("_", 1)[1])])
        else:
            col, offset = cols[name]
            columns.append(sensordata[:, col] - offset)
    sprung = np.column_stack([sensordata[:, cols[s][0]] - cols[s][1] for s in SPRUNG_XYZ])
    return Responses(_decimated(np.column_stack(columns), physics_rate_hz), _decimated(sprung, physics_rate_hz))


def road_target(profile: RoadProfile, speed_mph: float, names, seconds: float | None = None,
                vehicle=TRANSIT_BUS) -> tuple[time_history.TimeHistory, Responses]:
    """``vehicle`` (a vehicle model, the bus by default) driven on ``profile`` at
    ``speed_mph``, settled at the start (``settled``; ``vehicles.run_on_road``, the rig's
    physics step), for its first
    ``seconds`` (default: all of it): (the channels ``names`` as a time history, the
    responses with the sprung mass's)."""
    if not isinstance(profile, RoadProfile):
        raise ValueError(f"on-road target {getattr(profile, 'name', profile)!r}: a drive file; allowed: "
                         "onroad:default, onroad:PATH of a road profile, onroad:iso8608:<A-H>:SEED")
    dt = four_poster.FourPosterRig().timestep
    road = settled(WheelInputs(profile, speed_mph * MPH, vehicle.lags()))
    duration = road.duration if seconds is None else min(seconds, road.duration)
    q = int(round(1.0 / (dt * RATE_HZ)))
    n = int(duration * RATE_HZ) * q
    t, sensordata, model = run_on_road(vehicle, road, n * dt, dt)
    posts = road(t - dt, 1)[0].T  # the bases, held over each step
    responses = _responses(sensordata, _sensor_columns(model, "", vehicle.wheels), posts, names, 1.0 / dt,
                           vehicle.wheels)
    history = time_history.TimeHistory(responses.channels, RATE_HZ, tuple(names), tuple(map(unit, names)))
    return history, responses



def settled(inputs: WheelInputs) -> drives.Drive:
    """The road under the wheels relative to where they stand at t = 0, faded in and out
    (``drive.tapered``): the vehicle starts at its equilibrium on the road's first metres,
    meets the road's roughness over ``drive.TAPER_S`` with no start transient, and ends at
    rest, as the rig's drives do (``RigPlant.condition``)."""
    z0 = inputs(np.zeros(1), 1)[0][:, 0]

    def relative(t, derivatives):
        out = inputs(t, derivatives)
        out[0] -= z0.reshape(z0.shape + (1,) * t.ndim)
        return out

    return drives.tapered(drives.Drive(relative, inputs.duration, inputs.profile.name, posts=inputs.wheels))


def file_target(path, names, mapping=(), band_hz: tuple[float, float] = (0.0, 0.0), start_s: float = 0.0,
                seconds: float | None = None) -> time_history.TimeHistory:
    """The channels ``names`` of a time-history file (RPC III or CSV, ``time_history.read``)
    at ``RATE_HZ`` (resampled by a polyphase FIR if the file has another rate), in each
    channel's unit (``CHANNELS``): matched by name or by ``mapping`` ("RESPONSE=[-]CHANNEL",
    ``--target-channels``) and converted from the file's units (``roads.channels.select``);
    the window of ``seconds`` (default: to the end) from ``start_s`` [s] (the sample
    nearest it, ``--target-start-s``), cut at ``RATE_HZ`` (the whole file resampled, so
    that the window's ends hold no resampling transient), refused beyond the file.
    The file's rate must exceed twice the replication band's upper edge ``band_hz[1]`` (its
    Nyquist frequency above the band) and be at most ``drive.MAX_FILE_RATE_HZ``."""
    history = time_history.read(path)
    low, high = 2.0 * band_hz[1], drives.MAX_FILE_RATE_HZ
    if not low < history.rate_hz <= high:
        raise ValueError(f"target {path}: sample rate {history.rate_hz:.6g} Hz (1 / DELTA_T); allowed: above "
                         f"{low:g} Hz (twice the band's {band_hz[1]:g} Hz) and at most {high:g} Hz")
    data = channels.select(history, tuple(names), tuple(map(unit, names)), f"target {path}", mapping,
                           "--target-channels")
    if history.rate_hz != RATE_HZ:
        from fractions import Fraction

        ratio = Fraction(RATE_HZ / history.rate_hz).limit_denominator(1000)
        data = signal.resample_poly(data, ratio.numerator, ratio.denominator, axis=0)
    first = int(round(start_s * RATE_HZ))
    end = data.shape[0] if seconds is None else first + int(seconds * RATE_HZ)
    if first >= data.shape[0] or end > data.shape[0]:
        window = f"{start_s:g} s" + ("" if seconds is None else f" + --target-seconds {seconds:g} s")
        raise ValueError(f"--target-start-s = {start_s:g}: the window {window} is beyond target {path}'s "
                         f"{data.shape[0] / RATE_HZ:g} s; allowed: a window within it")
    return time_history.TimeHistory(data[first:end], RATE_HZ, tuple(names), tuple(map(unit, names)))


FATAL_BITS = ("diverged", "integration_failure", "non_finite_current", "non_finite_reference")
"""Fault bits (``hydraulics.schema.FAULTS``) of a run whose response means nothing: the
run is refused (``PlantError``). End-stop contact and cavitation are reported with the
run (``road_evaluation.Faults``); the replication stops on an end stop
(``experiments.replicate``)."""


class RigPlant:
    """The rig (``rig``, default the bus's four-poster) under ``kind``'s inner loops
    (``road_evaluation.rig_for``) as the
    replication's plant: ``plant(drive)`` plays ``drive`` (samples, posts in the rig's
    ``wheels`` order) [m] at
    ``RATE_HZ`` (``drive.Drive.from_samples``) with ``road_evaluation.run_on_rig`` and
    returns the channels ``names`` (samples, channels); ``last`` holds the last run's
    ``Responses``, ``faults`` what the rig could not do per post (``road_evaluation.Faults``)
    and ``wall_s`` its rig time; a divergence or a ``FATAL_BITS`` bit raises ``PlantError``.
    ``condition(drive)`` is the drive as the rig plays it: faded in and out
    (``drive.tapered``) and checked against the rig's limits (``drive.check``;
    ``DriveLimitError`` beyond one; ``report`` holds the check's report)."""

    def __init__(self, kind: str, names, progress: bool = False, rig: four_poster.PostRig | None = None,
                 limit_hint: str = "it fits at {scale:.3g} of itself"):
        self.rig = rig_for(kind, rig=rig)
        self.limit_hint = limit_hint  # what a drive beyond a limit says would fit (``drive.check``'s hint)
        self.model = self.rig.model()
        self.limits = drives.RigLimits.of(self.rig)
        self.names, self.kind, self.progress = tuple(names), kind, progress
        self._sensors, self._columns = _kept_columns(_sensor_columns(self.model, four_poster.VEHICLE_PREFIX,
                                                                     self.rig.wheels), self.names)
        self.last: Responses | None = None
        self.faults: dict[str, dict] = {}
        self.report: dict | None = None
        self.wall_s = 0.0

    def condition(self, samples, scale_to_fit: bool = False) -> np.ndarray:
        played, self.report = drives.check(drives.tapered(drives.Drive.from_samples(samples, RATE_HZ,
                                                                                    posts=self.rig.wheels)),
                                           self.limits, scale_to_fit, hint=self.limit_hint)
        return played.samples(RATE_HZ)[:len(samples)]

    def identification_drive(self, seconds: float, level: float, band_hz: tuple[float, float],
                             seed: int) -> np.ndarray:
        """The random drive of the identification (``replication.excitation``, ``seconds``
        long, seeded by ``seed``) at a peak of ``level`` of the usable stroke, conditioned
        and scaled down to fit the rig's limits if it must (``report["scale"]``)."""
        random = replication.excitation(int(seconds * RATE_HZ), RATE_HZ, band_hz, len(self.rig.wheels), seed)
        return self.condition(level * self.limits.stroke_m * random, scale_to_fit=True)

    def __call__(self, samples) -> np.ndarray:
        samples = np.asarray(samples, float)
        q = int(round(1.0 / (self.rig.timestep * RATE_HZ)))
        steps = samples.shape[0] * q
        faults = Faults(self.model, self.rig)
        try:
            run = run_on_rig(self.rig, drives.Drive.from_samples(samples, RATE_HZ, posts=self.rig.wheels), steps,
                             self.progress,
                             f"{self.kind} rig", model=self.model, faults=faults, sensors=self._sensors)
        except RuntimeError as e:
            raise PlantError(str(e)) from None
        self.wall_s, x, sensordata = run.wall_s, run.x, run.sensordata
        self.faults = faults.record()
        fatal = {w: [b for b in f["fault_bits"] if b in FATAL_BITS] for w, f in self.faults.items()}
        if any(fatal.values()):
            raise PlantError("the rig could not follow the drive: " + ", ".join(
                f"{w} {' '.join(bits)}" for w, bits in fatal.items() if bits))
        self.last = _responses(sensordata, self._columns, x, self.names, 1.0 / self.rig.timestep, self.rig.wheels)
        return self.last.channels
