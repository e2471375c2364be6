"""The drive: what the posts play, prepared from a road and checked against the rig.

A ``Drive`` is the posts' displacement histories [m] (named by the rig's wheels, ``posts``:
the bus's FL, FR, RR, RL; a three-axle truck's FL FR ML MR RL RR) as smooth functions of
time: ``drive(t)`` is (4 derivatives, posts) + t.shape, z, z', z'', z''' (what the NLC
needs, Eq 4.37), like ``road_profile.WheelInputs``, and ``drive.duration`` [s] how long
it lasts. It is built from samples (``Drive.from_samples``: an array (samples, posts) at
``rate_hz``, e.g. an
iterated drive file; a quintic spline in time, whose derivatives up to the third are
continuous) or from a road (``prepare``).

A real road simulator never plays a raw profile. ``prepare`` removes the profile's offset
and grade and its wavelengths longer than ``highpass_wavelength_m`` by a zero-phase
high-pass in the distance domain (a 2nd-order Butterworth applied forward and backward, so
4th-order magnitude 1 / (1 + (n_c / n)^4), no phase; the least-squares line is taken out
first and the ends are extended oddly over three cut-off wavelengths, so that neither the
grade nor the filter's start-up leaves a transient at the ends),
then plays it at the speed through ``WheelInputs`` (the 30 Hz low-pass and the spline in
distance; each axle's posts its distance behind the front axle) about mid-stroke, where
the rig starts (the high-pass leaves the profile about zero), fades it in and out over ``TAPER_S``
(``tapered``) and checks it against the rig (``check``). The taper is what rig software
does with every drive: the rig starts at rest and ends at rest, and the filters' and
splines' edges at the profile's ends (on the shared measured profile at 35 mph:
1270 m/s^2 in the first and last 60 ms, 50 m/s^2 between) are not played.

``DEFAULT_HIGHPASS_WAVELENGTH_M`` = 100 m: the long-wavelength end of ISO 8608's band
(0.011 cycles/m, 91 m; inertial profilers filter at about 300 ft = 91 m too), so that the
roughness a vehicle feels is kept. Measured on the shared profile
``sroubek_sorel_profile_1.txt`` (544 m, 1.1 m fall, one track for both wheels; the filter
is in distance, so the stroke a drive takes does not depend on the speed), the prepared
drive spans, at 50 / 100 / 200 / 300 / 500 m: -15...+20 / -45...+29 / -104...+53 /
-134...+66 / -183...+26 mm against the usable +-97.2 mm below: 200 m no longer fits, 100 m
leaves half the stroke free. At 35 and 70 mph its peak velocity is 0.69 and 1.03 m/s
(limit 2.32), its peak acceleration 51 and 102 m/s^2 (rear limit 122). On the bundled road
(synthesized from 0.01 cycles/m up) the drive spans -14.5...+11.1 mm at 100 m,
-17.3...+13.5 mm at 500 m; its Tables 5-1/5-2 numbers are in docs/results.md, before and after.

``RigLimits.of(rig)`` are a multi-post rig's limits, each from the model's parameters:

* stroke: +-(1 - ``STROKE_MARGIN``) stroke / 2 about mid-stroke, where the end-stop
  cushions begin (Table E-1: 21.6 cm, so +-108 mm, usable +-97.2 mm). The 10 % margin
  (10.8 mm) is an assumption: it holds the tracking error (Table 5-1: under 1 mm) and the
  plate's overshoot ten times over.
* velocity: the no-load flow at full spool opening over the piston area. By the valve law
  of Eq 3.39 (``hydraulics.orifice_flow.port_flows``) with p_b = p_t = (p_S + p_R) / 2
  (no load) and x_v = min(G_v i_max, x_v,max): Q = K_v,1 x_v sqrt((p_S - p_R) / 2), and
  v_max = Q / A_b (Eq 3.36 at steady pressure). Table E-1: 2.32 m/s.
* acceleration: the force the actuator has left beyond the static load,
  (p_S - p_R) A_b - W, over the mass it moves (Eq 3.45 with p_L at most p_S - p_R). W is
  the post's static load (plate, the wheel's unsprung share and the body's corner share,
  a vehicle model's ``static_shares``); the moving mass is assumed to be the plate and
  the wheel's unsprung share: above the body bounce (~1.2 Hz), where a road's
  accelerations are, the air spring isolates the body, whose force on the post stays near
  its static share (an assumption; it does not hold below the bounce, where accelerations
  are small). Table E-1 and the bus: 320 / 328 m/s^2 front (FL / FR), 126 / 122 m/s^2 rear
  (RR / RL).

A drive beyond a limit is refused (``DriveLimitError``: the limit, the post, the time and
both values); ``check(..., scale_to_fit=True)`` scales it down to fit instead and says so
(the scale is in the report).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np
from scipy import signal
from tqdm import tqdm

from roadsim.roads import channels, time_history
from roadsim.roads.road_profile import MPH, WHEELS, RoadProfile, WheelInputs, require_length
from roadsim.roads.time_history import TimeHistory
from roadsim.roads.windowed_spline import SPLINE_WINDOW, WindowedSpline
from roadsim.settings import Range

DEFAULT_HIGHPASS_WAVELENGTH_M = 100.0
"""[m] Longest wavelength ``prepare`` keeps: the 2nd-order Butterworth's cut-off (-3 dB
per pass), where the zero-phase pair passes gain 1/2 (-6 dB); see the module docstring."""
HIGHPASS_WAVELENGTH_RANGE_M = Range(1.0, 10_000.0)
"""[m] Wavelengths ``prepare``'s high-pass may keep up to (assumed): ISO 8608 describes
roads from 0.1 to 100 m, and above 1 m the rig's stroke and a bus's wheelbase set what
matters; 10 km is longer than any grade a road run need keep (beyond it the cut-off
falls below a millionth of the sample rate, where the filter's design fails)."""

STROKE_MARGIN = 0.1
"""Fraction of the half stroke kept free of the drive (assumed; module docstring)."""

CHECK_RATE_HZ = 5000.0
"""Samples per second at which ``check`` looks for the peaks: the physics rate of the
rig (``setups.ROAD_SIMULATOR``), so it sees the posts' references as the loops do."""

TAPER_S = 0.5
"""[s] Fade-in and fade-out of a prepared drive: the settling time the road metrics leave
out at the start (``road_evaluation.SKIP_S``), so the metrics start where the drive is
whole."""

SPEED_RANGE_MPH = Range(1.0, 150.0)
"""[mph] Vehicle speeds a drive is prepared for (assumed): below 1 mph a rig plays a
quasi-static drive (the bundled 500 m road would last 19 min, its 30 Hz low-pass at
wavelengths under 15 mm, well inside a tyre's contact patch) and the 5 kHz ``check``
grows with the duration (0.01 mph: 121,700 s, 6e8 points per post); 150 mph is above
any road vehicle's speed on a measured road profile (US posted limits reach 85 mph)."""

_SMOOTHSTEP = np.polynomial.Polynomial([0, 0, 0, 0, 35, -84, 70, -20])
"""S(s) = 35 s^4 - 84 s^5 + 70 s^6 - 20 s^7: 0 at s = 0, 1 at s = 1, its first three
derivatives 0 at both ends, so a drive times S keeps its third derivative continuous."""

CUTOFF_HZ = 30.0
"""[Hz] Low-pass of a road drive (``from_road``, ``road_profile.WheelInputs``)."""

FILE_RATE_HZ = 1000.0
"""Samples per second of a drive written to a file (``Drive.history``): over 30 times the
30 Hz low-pass of a road drive; ``Drive.from_samples`` of it gives back z to about 1e-6 of
its peak (tests/test_drive.py)."""
MAX_FILE_RATE_HZ = 1e6
"""[Hz] the fastest drive file played or written: one sample per microsecond, 200 per 5 kHz
physics step (a DELTA_T far below would be a corrupt header, not a drive)."""

POINTS_PER_CUTOFF_PERIOD = 10
"""Least samples per period of the drive's low-pass cutoff in a file (``Drive.history``):
Nyquist's 2 only keeps the cutoff from aliasing, while a rig controller plays a drive's
points by interpolating between them, and linear interpolation of a sine with N points
per period errs by up to 1 - cos(pi / N) of its amplitude: 4.9 % at N = 10 (assumed
acceptable), 100 % at N = 2. At the lowest rate, 300 Hz, the shortest prepared drive
(``2 * TAPER_S``) has 301 points, above the 6 of ``Drive.from_samples``' quintic spline."""

_CHECK_CHUNK_S = 10.0  # [s] evaluated at a time, so a long drive is checked in bounded memory
_COARSE = 40  # ``peaks``' first pass takes every 40th point (125 per second at 5 kHz: 4 per period of the 30 Hz low-pass)


class Drive:
    """The posts' displacement histories (module docstring): ``drive(t)`` is (4 derivatives,
    posts in ``posts`` order) + t.shape [m, m/s, m/s^2, m/s^3]; ``duration`` [s]; ``posts``
    the posts' names (a rig's ``wheels``: the bus's FL, FR, RR, RL by default)."""

    def __init__(self, signals: Callable[[np.ndarray, int], np.ndarray], duration: float, name: str = "drive",
                 scale: float = 1.0, bound: Callable[[np.ndarray, int], np.ndarray] | None = None,
                 posts: tuple[str, ...] = WHEELS):
        if not (np.isfinite(duration) and duration > 0):
            raise ValueError(f"drive duration = {duration!r} s; allowed: a finite number > 0")
        self._signals, self.duration, self.name, self.scale = signals, float(duration), name, float(scale)
        self._bound, self.posts = bound, tuple(posts)

    @classmethod
    def from_samples(cls, displacement, rate_hz: float, name: str = "drive",
                     posts: tuple[str, ...] = WHEELS) -> "Drive":
        """A drive from post displacements [m], shape (samples, posts) in ``posts`` order,
        sampled at ``rate_hz``: a quintic interpolating spline in time, of all of them in one
        window (they are in memory already; ``from_rows`` fits a long drive made as it is
        needed), with the spline's span bounds (``WindowedSpline.bound``) as its ``bound``."""
        d = np.asarray(displacement, dtype=float)
        if d.ndim != 2 or d.shape[1] != len(posts) or d.shape[0] < 6:
            raise ValueError(f"drive displacement of shape {d.shape}; allowed: (samples >= 6, {len(posts)} posts "
                             f"{', '.join(posts)})")
        if not np.all(np.isfinite(d)):
            row = int(np.argmax(~np.all(np.isfinite(d), axis=1)))
            raise ValueError(f"drive displacement not finite at sample {row}")
        if not (np.isfinite(rate_hz) and rate_hz > 0):
            raise ValueError(f"drive rate_hz = {rate_hz!r}; allowed: a finite number > 0")
        n = d.shape[0]
        spline = WindowedSpline(lambda a, b: np.arange(a, b) / rate_hz, lambda a, b: d[a:b], n, rate_hz, window=n)

        def signals(time, derivatives):
            return np.moveaxis(spline(time, derivatives), -1, 1)

        def bound(time, derivatives):
            return np.moveaxis(spline.bound(time, derivatives), -1, 1)

        return cls(signals, (n - 1) / rate_hz, name, bound=bound, posts=posts)

    @classmethod
    def from_rows(cls, rows: Callable[[int, int], np.ndarray], points: int, rate_hz: float,
                  name: str = "drive", window: int = SPLINE_WINDOW, posts: tuple[str, ...] = WHEELS) -> "Drive":
        """A drive from the post displacements [m] of samples ``a`` to ``b`` (exclusive),
        ``rows(a, b)`` (finite, (b - a, posts) in ``posts`` order, the same whenever asked: a
        window is fitted when first evaluated), of ``points`` >= 6 sampled at
        ``rate_hz``: the quintic interpolating spline fitted window by window
        (``windowed_spline``: ``window`` samples, each fitted with ``SPLINE_MARGIN`` more on
        either side and evaluated only on its own; one window, the whole spline, for up to
        ``window + SPLINE_MARGIN`` samples, 262 s at 1 kHz), so that a long drive takes
        bounded memory; a window equals the whole spline to rounding."""
        if not (np.isfinite(rate_hz) and rate_hz > 0):
            raise ValueError(f"drive rate_hz = {rate_hz!r}; allowed: a finite number > 0")
        spline = WindowedSpline(lambda a, b: np.arange(a, b) / rate_hz, rows, points, rate_hz, window=window)

        def signals(time, derivatives):
            return np.moveaxis(spline(time, derivatives), -1, 1)

        return cls(signals, (points - 1) / rate_hz, name, posts=posts)

    def __call__(self, t, derivatives: int = 4) -> np.ndarray:
        """(derivatives, posts) + t.shape: the first ``derivatives`` of z, z', z'', z'''
        [m, m/s, m/s^2, m/s^3] (each the same bits as among all four)."""
        out = self._signals(np.asarray(t, dtype=float), derivatives)
        return out if self.scale == 1.0 else out * self.scale

    def bound(self, t, derivatives: int = 4) -> np.ndarray | None:
        """Upper bounds of the magnitudes ``self(t, derivatives)`` takes, (derivatives,
        posts) + t.shape, or None where the drive has none (``peaks`` then evaluates
        every point)."""
        if self._bound is None:
            return None
        return self._bound(np.asarray(t, dtype=float), derivatives) * abs(self.scale)

    def scaled(self, factor: float) -> "Drive":
        """This drive times ``factor`` (displacements and their derivatives alike)."""
        return Drive(self._signals, self.duration, self.name, self.scale * factor, self._bound, self.posts)

    def points(self, rate_hz: float) -> int:
        """Samples at t = k / rate_hz over the duration."""
        return int(np.floor(self.duration * rate_hz + 1e-9)) + 1

    def rows(self, a: int, b: int, rate_hz: float) -> np.ndarray:
        """The displacements [m] at t = k / rate_hz, a <= k < b, shape (b - a, posts)."""
        return np.concatenate([self(np.arange(k, min(b, k + 100_000)) / rate_hz)[0].T
                               for k in range(a, b, 100_000)])

    def samples(self, rate_hz: float) -> np.ndarray:
        """The displacements [m] at t = k / rate_hz over the duration, shape (samples, posts)."""
        return self.rows(0, self.points(rate_hz), rate_hz)

    def history(self, rate_hz: float = FILE_RATE_HZ) -> TimeHistory:
        """The drive as a time history for a file (``roads.time_history.write``): one channel
        per post (named by ``posts``, in m) sampled at ``rate_hz`` (``require_file_rate``)."""
        require_file_rate(rate_hz)
        return TimeHistory(self.samples(rate_hz), rate_hz, self.posts, ("m",) * len(self.posts))

    def write(self, path, rate_hz: float = FILE_RATE_HZ, data_type: str = "SHORT_INTEGER",
              progress: bool = False) -> int:
        """Writes ``history(rate_hz)`` to ``path`` (``time_history.write``) without holding it:
        ``time_history.write_rows`` of ``rows``, the same bytes; returns the points written.
        ``progress``: a progress bar of the points made (write_rows' two passes, the
        extremes and the data)."""
        require_file_rate(rate_hz)
        points = self.points(rate_hz)
        with tqdm(total=2 * points, desc="write", unit="pt", unit_scale=True, disable=not progress) as bar:
            def rows(a, b):
                bar.update(b - a)
                return self.rows(a, b, rate_hz)

            time_history.write_rows(path, rows, points, rate_hz, self.posts, ("m",) * len(self.posts),
                                    data_type=data_type)
        return points

    @classmethod
    def from_history(cls, history: TimeHistory, name: str = "drive", channel_map=(),
                     posts: tuple[str, ...] = WHEELS) -> "Drive":
        """The drive of a time history of the posts' displacements (e.g. ``time_history.read``
        of a .drv file): its channels matched to the rig's ``posts`` by name, or by
        ``channel_map`` ("POST=[-]FILECHANNEL", ``--channel-map``), in any order, converted
        to m (``roads.channels.select``)."""
        data = channels.select(history, posts, ("m",) * len(posts), f"drive {name!r}", channel_map, posts=True)
        require_file_rate(history.rate_hz, f"drive {name!r}: sample rate (1 / DELTA_T)")
        return cls.from_samples(data, history.rate_hz, name, posts)


def as_played(source: TimeHistory | Drive, suffix: str, drive_format: str = "int16", name: str = "drive",
              rate_hz: float = FILE_RATE_HZ, posts: tuple[str, ...] = WHEELS) -> Drive:
    """The drive a player plays from ``source`` (a history, or a drive sampled at
    ``rate_hz`` as ``Drive.write`` writes it) written to a file ending in ``suffix`` (RPC
    III in ``drive_format``, a key of ``time_history.FORMATS``; or CSV; a history's channels
    matched to ``posts``, a drive's posts its own) and read back
    (``time_history.stored_rows``: the same bits as the file's reading, the samples made
    as they are needed), then re-fitted (``Drive.from_rows``). int16 rounding adds noise
    that the quintic re-fit turns into acceleration: +2.2 % on the peak of the shared
    profile's drive at 35 mph (high-pass 100 m; float32: -0.004 %)."""
    if isinstance(source, TimeHistory):
        data = channels.select(source, posts, ("m",) * len(posts), f"drive {name!r}", posts=True)
        rows, points, rate_hz = (lambda a, b: data[a:b]), source.points, source.rate_hz
    else:
        require_file_rate(rate_hz)
        rows, points, posts = (lambda a, b: source.rows(a, b, rate_hz)), source.points(rate_hz), source.posts
    stored, rate = time_history.stored_rows(rows, points, rate_hz, suffix, time_history.FORMATS[drive_format])
    what = suffix if suffix == ".csv" else f"{drive_format} {suffix}"
    played = f"{name} as played from {what} at {rate_hz:g} Hz"
    require_file_rate(rate, f"drive {played!r}: sample rate (1 / DELTA_T)")
    return Drive.from_rows(stored, points, rate, played, posts=posts)


def require_speed_mph(speed_mph: float, name: str = "speed_mph") -> None:
    """Refuses a vehicle speed [mph] outside ``SPEED_RANGE_MPH``, naming it ``name``."""
    SPEED_RANGE_MPH.check(speed_mph, name, "mph")


def file_rate_range(cutoff_hz: float = CUTOFF_HZ) -> Range:
    """[Hz] The rates of a drive file: ``POINTS_PER_CUTOFF_PERIOD`` samples per period of
    ``cutoff_hz`` at least, ``MAX_FILE_RATE_HZ`` at most."""
    return Range(POINTS_PER_CUTOFF_PERIOD * cutoff_hz, MAX_FILE_RATE_HZ)


def require_file_rate(rate_hz: float, name: str = "rate_hz", cutoff_hz: float = CUTOFF_HZ) -> None:
    """Refuses a file rate outside ``file_rate_range(cutoff_hz)``, naming it ``name``."""
    file_rate_range(cutoff_hz).check(rate_hz, name, "Hz")


def tapered(drive: Drive, seconds: float = TAPER_S) -> Drive:
    """``drive`` faded in over its first and out over its last ``seconds``: times the window
    w(t) = S(t / T) at the start, S((D - t) / T) at the end (``_SMOOTHSTEP``), 1 between;
    derivatives by Leibniz's rule, (w z)^(k) = sum_j C(k, j) w^(j) z^(k - j)."""
    if drive.duration < 2 * seconds:
        raise ValueError(f"drive {drive.name!r} lasts {drive.duration:.3g} s; allowed: at least twice the taper, "
                         f"{2 * seconds:g} s")
    fade = [_SMOOTHSTEP.deriv(j) if j else _SMOOTHSTEP for j in range(4)]
    binomial = ((1,), (1, 1), (1, 2, 1), (1, 3, 3, 1))

    def signals(t, derivatives):
        z = drive(t, derivatives)
        w = np.zeros((derivatives,) + t.shape)
        w[0] = 1.0
        for s, sign, where in ((t / seconds, 1.0, t < seconds),
                               ((drive.duration - t) / seconds, -1.0, t > drive.duration - seconds)):
            s = np.clip(s, 0.0, 1.0)
            for j in range(derivatives):
                w[j] = np.where(where, fade[j](s) * (sign / seconds) ** j, w[j])
        return np.stack([sum(c * w[j] * z[k - j] for j, c in enumerate(binomial[k])) for k in range(derivatives)])

    def bound(t, derivatives):  # w = 1 between the fades, where (w z)^(k) = z^(k); none inside them
        return np.where((t < seconds) | (t > drive.duration - seconds), np.inf, drive.bound(t, derivatives))

    return Drive(signals, drive.duration, drive.name, bound=None if drive.bound(np.zeros(1)) is None else bound,
                 posts=drive.posts)


def highpass(profile: RoadProfile, wavelength_m: float) -> RoadProfile:
    """``profile`` without its offset, grade and wavelengths longer than ``wavelength_m``:
    the zero-phase 2nd-order Butterworth pair of the module docstring, per track."""
    if not (np.isfinite(wavelength_m) and wavelength_m > 0):
        raise ValueError(f"highpass_wavelength_m = {wavelength_m!r}; allowed: a finite number > 0")
    if wavelength_m <= 2 * profile.spacing:
        raise ValueError(f"highpass_wavelength_m = {wavelength_m:g} m; allowed: longer than two samples of the "
                         f"profile ({2 * profile.spacing:g} m)")
    sos = signal.butter(2, 1.0 / wavelength_m, btype="highpass", fs=1.0 / profile.spacing, output="sos")
    # the least-squares line first (the filter's double zero would take it out too, but its
    # start-up at the ends would not), and odd extensions of three cut-off wavelengths
    pad = min(profile.x.size - 1, int(np.ceil(3 * wavelength_m / profile.spacing)))
    left, right = (signal.sosfiltfilt(sos, signal.detrend(z), padlen=pad) for z in (profile.left, profile.right))
    return RoadProfile(profile.x, left, right, name=profile.name)


def from_road(profile: RoadProfile, speed_mps: float, lags: dict[str, float], cutoff_hz: float = CUTOFF_HZ) -> Drive:
    """The drive of ``profile``'s elevations as they stand at ``speed_mps`` [m/s] under the
    wheels of ``lags`` (a vehicle model's ``lags()``; ``WheelInputs``: low-passed at
    ``cutoff_hz``, each axle's posts its distance behind the front axle), a post each."""
    inputs = WheelInputs(profile, speed_mps, lags, cutoff_hz)
    return Drive(inputs, inputs.duration, profile.name, bound=inputs.bound, posts=inputs.wheels)


@dataclasses.dataclass(frozen=True)
class RigLimits:
    """What the posts can play (module docstring), per post in ``posts`` order.

    Attributes:
      post_stroke_m: largest |displacement| from mid-stroke [m] (the margin taken off), per post.
      post_velocity_mps: largest |velocity| [m/s], per post.
      acceleration_mps2: largest |acceleration| [m/s^2], per post.
      posts: the posts' names (the rig's ``wheels``).
    """

    post_stroke_m: tuple[float, ...]
    post_velocity_mps: tuple[float, ...]
    acceleration_mps2: tuple[float, ...]
    posts: tuple[str, ...] = WHEELS

    @classmethod
    def of(cls, rig=None, margin: float = STROKE_MARGIN) -> "RigLimits":
        """The limits of ``rig`` (a ``PostRig``; default the thesis's four-poster, Table E-1),
        each post's from its own actuator (``PostRig.actuator_of``) and load."""
        from roadsim.assets.four_poster import FourPosterRig
        from roadsim.hydraulics.orifice_flow import port_flows

        rig = FourPosterRig() if rig is None else rig
        g = 9.81
        loads = rig.vehicle.static_shares()
        stroke, velocity, accel = [], [], []
        for w in rig.wheels:
            a = rig.actuator_of(w)
            p = a.valve
            x_v = p.gain * p.current_max if p.travel is None else min(p.gain * p.current_max, p.travel)
            p_mid = 0.5 * (a.supply_pressure + a.return_pressure)  # no load: p_b = p_t
            q_b, _ = port_flows(p, x_v, p_mid, p_mid, a.supply_pressure, a.return_pressure)  # Eq 3.39
            force = (a.supply_pressure - a.return_pressure) * a.area_bottom  # Eq 3.45, p_L = p_S - p_R
            sprung, unsprung = loads[w]
            weight = sprung + (unsprung + rig.plate_mass) * g  # the post's static load [N]
            stroke.append((1.0 - margin) * 0.5 * a.stroke)
            velocity.append(float(q_b) / a.area_bottom)
            accel.append(float((force - weight) / (rig.plate_mass + unsprung)))
        return cls(tuple(stroke), tuple(velocity), tuple(accel), rig.wheels)

    @property
    def stroke_m(self) -> float:
        """The smallest post's stroke limit [m] (every post's on a rig of one actuator)."""
        return min(self.post_stroke_m)

    @property
    def velocity_mps(self) -> float:
        """The slowest post's velocity limit [m/s]."""
        return min(self.post_velocity_mps)

    def as_dict(self) -> dict:
        """``stroke_m`` and ``velocity_mps`` (the smallest post's), ``acceleration_mps2``
        per post; where posts differ in stroke or velocity, each post's beside it
        (``stroke_m_per_post``, ``velocity_mps_per_post``)."""
        out = {"stroke_m": self.stroke_m, "velocity_mps": self.velocity_mps,
               "acceleration_mps2": dict(zip(self.posts, self.acceleration_mps2))}
        for key, values in (("stroke_m", self.post_stroke_m), ("velocity_mps", self.post_velocity_mps)):
            if len(set(values)) > 1:
                out[f"{key}_per_post"] = dict(zip(self.posts, values))
        return out


class DriveLimitError(ValueError):
    """A drive beyond a rig limit: the limit, the post, the time and both values."""


_QUANTITIES = (("stroke", "displacement", "m"), ("velocity", "velocity", "m/s"),
               ("acceleration", "acceleration", "m/s^2"))


def peaks(drive: Drive, rate_hz: float = CHECK_RATE_HZ, progress: bool = False) -> dict:
    """Per quantity (displacement, velocity, acceleration) and post: the largest |value| and
    its time [s], ``{"displacement": {"FL": (value, t), ...}, ...}``, over t = k / rate_hz,
    chunk by chunk. With ``drive.bound`` the drive is first evaluated at every
    ``_COARSE``-th point, whose peaks no peak is below, then only at the points whose
    upper bound reaches them: the peaks and their first times are those of evaluating
    every point, bit for bit (a point left out lies below a value taken). ``progress``: a
    progress bar of the points gone through (the pass over every point)."""
    n = int(np.floor(drive.duration * rate_hz + 1e-9)) + 1
    chunk = int(_CHECK_CHUNK_S * rate_hz)
    quantities, posts = len(_QUANTITIES), len(drive.posts)
    floor = np.zeros((quantities, posts))  # the coarse pass's peaks
    if drive.bound(np.zeros(1), quantities) is not None:
        for k in range(0, n, chunk):
            t = np.arange(k, min(n, k + chunk), _COARSE) / rate_hz
            floor = np.maximum(floor, np.abs(drive(t, quantities)).max(axis=2))
    best = np.zeros((quantities, posts))
    when = np.zeros((quantities, posts))
    with tqdm(total=n, desc="check", unit="pt", unit_scale=True, disable=not progress) as bar:
        for k in range(0, n, chunk):
            bar.update(min(n, k + chunk) - k)
            t = np.arange(k, min(n, k + chunk)) / rate_hz
            bound = drive.bound(t, quantities)
            if bound is not None:
                t = t[np.logical_or.reduce(bound >= floor[..., None], axis=(0, 1))]
                if t.size == 0:
                    continue
            z = np.abs(drive(t, quantities))  # (3 quantities, posts, steps)
            i = np.argmax(z, axis=2)
            value = np.take_along_axis(z, i[..., None], axis=2)[..., 0]
            better = value > best
            best[better], when[better] = value[better], t[i][better]
    return {q: {w: (float(best[j, p]), float(when[j, p])) for p, w in enumerate(drive.posts)}
            for j, (_, q, _) in enumerate(_QUANTITIES)}


def _worst(found: dict, limits: RigLimits) -> tuple:
    """(ratio, limit, quantity, unit, post, allowed) of the peak nearest its limit."""
    allowed = {"stroke": limits.post_stroke_m, "velocity": limits.post_velocity_mps,
               "acceleration": limits.acceleration_mps2}
    worst = None
    for limit, quantity, unit in _QUANTITIES:
        for p, w in enumerate(limits.posts):
            ratio = found[quantity][w][0] / allowed[limit][p]
            if worst is None or ratio > worst[0]:
                worst = (ratio, limit, quantity, unit, w, allowed[limit][p])
    return worst


def _require_posts(drive: Drive, limits: RigLimits) -> None:
    """Refuses a drive whose posts are not the rig's, naming both."""
    if drive.posts != limits.posts:
        raise ValueError(f"drive {drive.name!r} has the posts {' '.join(drive.posts)}; allowed: the rig's, "
                         f"{' '.join(limits.posts)}")


def check(drive: Drive, limits: RigLimits, scale_to_fit: bool = False,
          played: Callable[[Drive], Drive] | None = None,
          hint: str = "--scale-to-fit would scale it by {scale:.3g}", progress: bool = False) -> tuple[Drive, dict]:
    """(the drive to play, a JSON-ready report: ``limits``, ``peaks`` per quantity and post
    as ``{"value", "t_s"}``, ``scale``). A drive beyond a limit raises ``DriveLimitError``
    naming the limit, the post, the time and both values, unless ``scale_to_fit``: then the
    drive is scaled by the largest factor <= 1 that fits every limit (the report's
    ``scale``). ``played`` (e.g. ``as_played`` of the drive's file): the peaks are those of
    ``played(drive)``, the drive as the rig will play it; its rounding does not scale with
    the drive bit for bit, so a scaled drive is checked again as played (and scaled again
    until it fits), and a drive that passes never fails its own replay. ``hint``: the
    refusal's advice, formatted with the ``scale`` that would fit. ``progress``: ``peaks``'
    progress bar."""
    _require_posts(drive, limits)
    found = peaks(drive if played is None else played(drive), progress=progress)
    ratio, limit, quantity, unit, w, allowed = _worst(found, limits)
    scale = 1.0
    if ratio > 1.0:
        value, t = found[quantity][w]
        if not scale_to_fit:
            name = drive.name if played is None else played(drive).name
            raise DriveLimitError(
                f"drive {name!r} exceeds the rig's {limit} limit at post {w}, t = {t:.3f} s: |{quantity}| "
                f"{value:.4g} {unit} against {allowed:.4g} {unit} ({hint.format(scale=1.0 / ratio)})")
        scale = 1.0 / ratio
        while played is not None and ratio > 1.0:
            found = peaks(played(drive.scaled(scale)), progress=progress)
            ratio = _worst(found, limits)[0]
            scale /= max(ratio, 1.0)
        drive = drive.scaled(scale)
    factor = scale if played is None else 1.0  # a played drive's peaks are already those of the scaled one
    report = {"limits": limits.as_dict(), "scale": scale,
              "peaks": {q: {w: {"value": v * factor, "t_s": t} for w, (v, t) in posts.items()}
                        for q, posts in found.items()}}
    return drive, report


def played_stretch(profile: RoadProfile, seconds: float, speed_mps: float, wheelbase: float) -> RoadProfile:
    """The part of ``profile`` that a drive of ``seconds`` at ``speed_mps`` [m/s] plays: the
    wheelbase (the rear axle's delay) and the front axle's ``seconds`` of road, to the first
    sample at or beyond them (all of ``profile`` if it is no longer). A lab prepares such a
    stretch as a road of its own (``prepare``: high-passed and tapered over its own length,
    so the fade-out lies within the seconds played), so its drive differs from the whole
    road's near the cut and its peaks lie within those seconds."""
    end = profile.x[0] + wheelbase + speed_mps * seconds
    last = int(np.searchsorted(profile.x, end * (1 - 1e-12)))  # the first sample at or beyond the end
    if last >= profile.x.size - 1:
        return profile
    last = max(last, 2)
    return RoadProfile(profile.x[:last + 1], profile.left[:last + 1], profile.right[:last + 1], name=profile.name)


def prepare(profile: RoadProfile, speed_mps: float, lags: dict[str, float],
            highpass_wavelength_m: float = DEFAULT_HIGHPASS_WAVELENGTH_M, cutoff_hz: float = CUTOFF_HZ,
            limits: RigLimits | None = None, scale_to_fit: bool = False,
            played: Callable[[Drive], Drive] | None = None, progress: bool = False) -> tuple[Drive, dict]:
    """The prepared drive of ``profile`` at ``speed_mps`` [m/s] and its check report
    (module docstring) under the wheels of ``lags`` (a vehicle model's ``lags()``):
    ``highpass`` at ``highpass_wavelength_m``, ``from_road``, ``tapered``, ``check``
    against ``limits`` (default ``RigLimits.of()``; ``played``: as a file plays it;
    ``progress``: the check's progress bar). The report adds ``highpass_wavelength_m``. A
    profile too short for the wheelbase and the fade-in and fade-out (which also cover the
    road metrics' settling skip) is refused with both lengths, as is a speed outside
    ``SPEED_RANGE_MPH``."""
    require_speed_mph(speed_mps / MPH, "speed")
    wheelbase = max(lags.values())
    require_length(profile, wheelbase + 2 * TAPER_S * speed_mps,
                   f"the wheelbase {wheelbase:g} m and the drive's fade-in and fade-out ({2 * TAPER_S:g} s at "
                   f"{speed_mps:.4g} m/s)")
    drive, report = check(tapered(from_road(highpass(profile, highpass_wavelength_m), speed_mps, lags, cutoff_hz)),
                          RigLimits.of() if limits is None else limits, scale_to_fit, played, progress=progress)
    return drive, {"highpass_wavelength_m": highpass_wavelength_m, **report}
