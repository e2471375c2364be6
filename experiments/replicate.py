"""Response replication: the drive iterated until the vehicle on the rig reproduces a target response.

What a road-simulator lab does with a measured vehicle (MTS RPC, Time Waveform
Replication): the vehicle (``--vehicle``, the bus by default) stands on a post per wheel;
the target is its response on a road (``--target onroad:default``,
the bundled 500 m road; ``onroad:PATH``, a profile file; ``onroad:iso8608:C:SEED``, a
synthesized ISO 8608 road of a class and seed, ``--target-seconds`` long, 60 s by
default) at ``--speed-mph``, starting settled (``runs.replication.settled``), or a file of measured responses (``FILE``: RPC III .rsp,
.drv, .tim or CSV holding the channels by name). ``--channels``: ``spindle_accel`` (the
wheel centres' vertical accelerations, ``spindle_accel_FL`` ..., the default), ``sprung_accel`` (body bounce,
pitch, roll), ``tire_force``, ``post_displacement`` (``runs.replication``).

The rig under ``--controller``'s inner loops first plays a band-limited random drive
(independent per post, ``--band-hz``, peak ``--excitation-level`` of the usable stroke,
``--identification-s`` long); H(f) is estimated by H1 with the multiple coherence of
every channel (``controllers.frf``) and inverted per frequency (``--regularization``
with ``--threshold``, relative to the largest singular value). Then x_0 = H^-1 y_target
(``--first-gain`` times it, if less than 1) and x_{k+1} = x_k + beta H^-1 (y_target -
y_k) (``--gain``, or one gain per ``--gain-frequencies-hz``), each drive faded in and
out and checked against the rig's stroke, velocity and acceleration (``roads.drive``),
until every channel is within ``--rms-error-pct`` of the target's rms with a damage
ratio in ``--damage-ratio``, or after ``--iterations`` corrections
(``controllers.replication``; ``--all-iterations`` goes on to the last).
``--reidentify`` adds every run to the identification; ``--coherence-min`` leaves the
lines where a response's multiple coherence is below it out of the corrections. H may
have more or fewer responses than posts (channel groups combined): the inverse is then
the least-squares or minimum-norm one. ``--frf-out`` saves the identification (.npz) and
``--frf`` reuses one instead of identifying, refused unless its posts, channels, rate,
frequency grid and band fit this run. ``--target-start-s`` starts a file target's window
of ``--target-seconds``. Metrics per channel and iteration
(``metrics.replication``, in the band, without the drive's 0.5 s fades): rms error [% of
the target's rms], damage ratio (rainflow pseudo-damage, Basquin ``--damage-exponent``),
peak ratio; ISO 2631-1 Wk (vertical) and Wd (horizontal) weighted rms and VDV of the
sprung mass, target and rig (``metrics.iso2631``). ``--drive-out`` writes the last drive
(RPC III or CSV by suffix); ``--time-road-run`` times one plain road run (``experiment
road``'s evaluation) beside the iterations.
Each run's ``faults`` per post (time in end-stop contact, at the pressure floor, with
the current saturated; the fault bits) are in the JSON and the table. A drive beyond a
rig limit or a divergence stops the iteration, says so and exits 1; an end-stop contact
stops it and exits 3 (unless ``--allow-faults``); the results so far are written first.
Cavitation and saturation are reported, not stopped on.
"""

from __future__ import annotations

import pathlib
import time
from dataclasses import dataclass

import numpy as np

from roadsim import plotting
from roadsim.assets import catalog
from roadsim.assets.four_poster import PostRig
from roadsim.controllers import frf, kinds, replication
from roadsim.runs import replication as responses
from roadsim.roads import channels, spec, time_history
from roadsim.roads import drive as drives
from roadsim.runs import road_evaluation
from roadsim.roads.drive import SPEED_RANGE_MPH, TAPER_S
from roadsim.experiments.protocol import EXIT_NOT_CONVERGED, EXIT_RUN_FAILED, Result, columns
from roadsim.settings import SECONDS, SEED, Range, check_ranges, option
from roadsim.experiments.road import SYNTHESIZED_SECONDS, drive_format_option, unit_option
from roadsim.metrics import iso2631
from roadsim.metrics.replication import Target

NYQUIST_HZ = responses.RATE_HZ / 2
"""[Hz] The highest frequency of the responses' rate."""

BAND_RANGE_HZ = Range(0.0, NYQUIST_HZ / 2**(1 / 3), low_open=True, high_open=True)
"""[Hz] The replication band's edges: above 0 and a third of an octave below the
responses' Nyquist frequency (the band's third-octave metrics stay below it)."""

SHARE = Range(0.0, 1.0, low_open=True)
"""A share of a whole (a gain, the first drive's share, the excitation level): > 0, <= 1."""

REPORTS_FAULTS = True
"""Every run's ``faults`` are in the record; an end stop exits with status 3."""

ISO_AXES = (("x", "Wd"), ("y", "Wd"), ("z", "Wk"))
"""The sprung mass's axes and their ISO 2631-1 weightings (Clause 8.2, Table 1: Wd
horizontal, Wk vertical)."""


@dataclass(frozen=True)
class Settings:
    """Options of ``roadsim replicate``."""

    controller: str = option(help="the posts' inner loops", choices=kinds.NAMES)
    target: str = option("onroad:default", "onroad:default | onroad:PATH | onroad:iso8608:<A-H>:SEED | FILE "
                                           "(RPC III or CSV of measured responses)")
    speed_mph: float = option(35.0, "vehicle speed of an on-road target [mph]", allowed=SPEED_RANGE_MPH)
    vehicle: str = catalog.vehicle_option()
    rig: str | None = catalog.rig_option()
    target_vehicle: str | None = catalog.vehicle_option(None, "the vehicle that makes an on-road target (default: --vehicle; "
                                                      "another one is a model error the iteration must overcome)")
    target_noise_pct: float = option(0.0, "measurement noise added to the target, band-limited to --band-hz, per "
                                          "channel this share of its rms [%] (seeded by --seed)",
                                     allowed=Range(0.0, 100.0))
    target_seconds: float | None = option(
        None, f"only the target's first seconds [s] (default: all of a road or file, {SYNTHESIZED_SECONDS:g} s of "
              "a synthesized road)", allowed=SECONDS)
    target_start_s: float = option(0.0, "a target file's window starts here (with --target-seconds: [start, start + "
                                        "seconds)) [s]", allowed=Range(0.0, SECONDS.high))
    channels: tuple[str, ...] = option(("spindle_accel",), "channel groups to replicate",
                                       choices=tuple(responses.CHANNELS))
    iterations: int = option(10, "drive corrections at most (runs: one more)", allowed=Range(0, 1000))
    gain: tuple[float, ...] = option((replication.DEFAULT_GAIN,), "beta, or one per --gain-frequencies-hz",
                                     allowed=SHARE)
    gain_frequencies_hz: tuple[float, ...] = option((), "frequencies of a frequency-dependent gain [Hz]",
                                                    allowed=Range(0.0, NYQUIST_HZ))
    first_gain: float = option(1.0, "the first drive as this share of H^-1 y_target (below 1: a first drive "
                                    "beyond the rig's limits started lower)", allowed=SHARE)
    band_hz: tuple[float, ...] = option((0.5, 30.0), "replication band: low high [Hz]", allowed=BAND_RANGE_HZ)
    regularization: str = option("tikhonov", "regularized inverse per frequency", choices=frf.METHODS)
    threshold: float = option(0.05, "regularization threshold, relative to each frequency's largest singular value",
                              allowed=Range(0.0, 1.0, low_open=True, high_open=True))
    coherence_min: float = option(0.0, "no correction at frequencies where a response's multiple coherence is below "
                                       "this (0: off)", allowed=Range(0.0, 1.0))
    identification_s: float = option(60.0, "length of the random identification drive [s]", allowed=SECONDS)
    excitation_level: float = option(0.25, "peak of the random drive, as a fraction of the usable stroke",
                                     allowed=SHARE)
    frf_resolution_hz: float = option(0.25, "frequency resolution of the FRF (Welch segments of rate/resolution) "
                                            "[Hz]", allowed=Range(0.0, responses.RATE_HZ / frf.MIN_NPERSEG,
                                                                  low_open=True))
    reidentify: bool = option(False, "add every iteration's drive and response to the identification")
    all_iterations: bool = option(False, "run all --iterations even after the criteria are met")
    rms_error_pct: float = option(5.0, "done when every channel's rms error is at most this [%]",
                                  allowed=Range(0.0, 100.0, low_open=True))
    damage_ratio: tuple[float, ...] = option((0.8, 1.25), "... and its damage ratio within low high",
                                             allowed=Range(0.0, 1000.0, low_open=True))
    damage_exponent: float = option(5.0, "Basquin exponent m of the pseudo-damage", allowed=Range(1.0, 20.0))
    seed: int = option(0, "seed of the random identification drive", allowed=SEED)
    target_channels: tuple[str, ...] | None = option(
        None, "a target file's channels for the response channels, where its names differ: RESPONSE=FILECHANNEL or "
            "RESPONSE=-FILECHANNEL (sign flipped) ...", metavar="RESPONSE=FILECHANNEL")
    drive_out: str | None = option(None, "write the last drive here (.rsp/.drv/.tim: RPC III, .csv)", output=True,
                                   metavar="FILE")
    drive_format: str = drive_format_option()
    time_road_run: bool = option(False, "also time one plain road run (on-road targets)")
    elevation_unit: str = unit_option("elevations (onroad:PATH)")
    distance_unit: str = unit_option("distances (onroad:PATH)")
    frf_out: str | None = option(None, "write the identified FRF here (.npz; for --frf)", output=True, metavar="FILE")
    frf: str | None = option(None, "use this FRF (.npz of --frf-out) instead of identifying one (--seed, "
                                   "--identification-s, --excitation-level unused)", metavar="FILE")

    def __post_init__(self):
        check_ranges(self)
        if len(self.damage_ratio) != 2 or not self.damage_ratio[0] <= 1 <= self.damage_ratio[1]:
            raise ValueError(f"damage_ratio = {self.damage_ratio!r}; allowed: low <= 1 <= high")
        if len(self.band_hz) != 2 or not self.band_hz[0] < self.band_hz[1]:
            raise ValueError(f"band_hz = {self.band_hz!r}; allowed: low < high")
        if self.target_seconds is not None and not self.target_seconds > 2 * TAPER_S:
            raise ValueError(f"target_seconds = {self.target_seconds:g}; allowed: > {2 * TAPER_S:g} s (the drive's "
                             f"fade-in and fade-out, roads.drive.TAPER_S = {TAPER_S:g} s each)")
        if not self.frf_resolution_hz <= self.band_hz[0]:
            raise ValueError(f"frf_resolution_hz = {self.frf_resolution_hz:g}; allowed: <= the band's low edge "
                             f"{self.band_hz[0]:g} Hz")
        if self.identification_s * self.frf_resolution_hz < 4:
            raise ValueError(f"identification_s = {self.identification_s:g}; allowed: at least 4 FRF segments, "
                             f"{4 / self.frf_resolution_hz:g} s at {self.frf_resolution_hz:g} Hz resolution")
        self.design()  # gain, frequencies, threshold
        # an unknown vehicle, or a target vehicle of other wheels, is refused before any work
        wheels = self.post_rig().wheels
        if set(self.target_model().wheels) != set(wheels):
            raise ValueError(f"target_vehicle = {self.target_vehicle!r}: wheels {' '.join(self.target_model().wheels)}; "
                             f"allowed: a vehicle with the rig vehicle's wheels, {' '.join(wheels)}")
        channels.parse_map(self.target_channels or (), responses.channel_names(self.channels, wheels)[0],
                           "target_channels")
        self.target_kind()
        if self.drive_out is not None:
            time_history.require_suffix(self.drive_out, "drive_out")
        if self.frf_out is not None and not self.frf_out.endswith(".npz"):
            raise ValueError(f"frf_out = {self.frf_out!r}; allowed: a path ending .npz")
        if self.frf is not None and not (self.frf.endswith(".npz") and pathlib.Path(self.frf).is_file()):
            raise ValueError(f"frf = {self.frf!r}; allowed: an .npz file that exists (written by --frf-out)")
        if self.target_start_s and self.target_kind()[0] != "file":
            raise ValueError(f"target_start_s = {self.target_start_s:g}; allowed: 0 with an on-road target (a "
                             "window of a --target FILE)")

    def design(self) -> replication.InverseDesign:
        return replication.InverseDesign(tuple(self.band_hz), self.regularization, self.threshold, tuple(self.gain),
                                         tuple(self.gain_frequencies_hz), self.coherence_min)

    def nperseg(self) -> int:
        """Samples per Welch segment of the FRF at ``frf_resolution_hz``."""
        return frf.segment_samples(responses.RATE_HZ, self.frf_resolution_hz)

    def target_kind(self):
        """("road", (the road's ``RoadSpec``, its synthesis seed)) or ("file", the path)."""
        if not self.target.startswith("onroad:"):
            if not pathlib.Path(self.target).is_file():
                raise ValueError(f"target = {self.target!r}; allowed: onroad:default, onroad:PATH, "
                                 "onroad:iso8608:<A-H>:SEED or a time-history file that exists")
            return "file", self.target
        road = self.target.split(":", 1)[1]
        seed = 0
        if road.startswith(spec.ISO_PREFIX):
            road, _, seed = road.rpartition(":")
            if not (seed.isdigit() and road.startswith(spec.ISO_PREFIX) and len(spec.parse(road).iso_classes) == 1):
                raise ValueError(f"target = {self.target!r}; allowed: onroad:iso8608:<one class A-H>:<seed >= 0>")
        return "road", (spec.parse(road), int(seed))

    def target_road(self) -> spec.Road:
        """An on-road target's road (``target_kind``): a synthesized one long enough for
        ``target_seconds`` at ``speed_mph`` under the target's vehicle."""
        road, seed = self.target_kind()[1]
        seconds = SYNTHESIZED_SECONDS if self.target_seconds is None else self.target_seconds
        vehicle = self.target_model()
        length = spec.synthesized_road_length_m(vehicle, self.speed_mph, seconds)
        return spec.resolve(road, seed=seed, length_m=length, elevation_unit=self.elevation_unit,
                            distance_unit=self.distance_unit, track_m=spec.front_track_m(vehicle))

    def post_rig(self) -> PostRig:
        """The rig under ``vehicle``, a post per wheel, changed by the rig file ``rig`` (``catalog.post_rig``)."""
        return catalog.post_rig(self.vehicle, self.rig)

    def target_model(self):
        """The vehicle of an on-road target: ``target_vehicle``, or ``vehicle``."""
        if self.target_vehicle is None:
            return catalog.vehicle_model(self.vehicle)
        return catalog.vehicle_model(self.target_vehicle)


def _iso(sprung, rate_hz: float) -> dict:
    """Weighted rms [m/s^2] and VDV [m/s^1.75] per axis of the sprung mass (``ISO_AXES``)."""
    out = {}
    for i, (axis, name) in enumerate(ISO_AXES):
        out[f"{axis}_{name}_rms_mps2"] = float(iso2631.weighted_rms(sprung[:, i], rate_hz, name))
        out[f"{axis}_{name}_vdv_mps175"] = float(iso2631.vdv(sprung[:, i], rate_hz, name))
    return out


def measurement_noise(data: np.ndarray, rate_hz: float, band_hz, pct: float, seed: int) -> np.ndarray:
    """Seeded measurement noise for ``data`` (samples, channels): white noise band-passed to
    ``band_hz`` (a 4th-order Butterworth, forward and backward), each channel's scaled to
    ``pct`` % of that channel's rms; its own stream (``seed``, 1), apart from the
    identification drive's."""
    from scipy import signal

    noise = np.random.default_rng([seed, 1]).standard_normal(data.shape)
    sos = signal.butter(4, band_hz, btype="bandpass", fs=rate_hz, output="sos")
    noise = signal.sosfiltfilt(sos, noise, axis=0)
    rms = np.sqrt(np.mean(np.square(data), axis=0))
    return noise * (0.01 * pct * rms / np.sqrt(np.mean(np.square(noise), axis=0)))


def _target(settings: Settings, names):
    """(target history, the sprung mass's acceleration or None, the road or None), with
    ``target_noise_pct`` of measurement noise (``measurement_noise``)."""
    kind, what = settings.target_kind()
    if kind == "file":
        history = responses.file_target(what, names, settings.target_channels or (), tuple(settings.band_hz),
                                        settings.target_start_s, settings.target_seconds)
        sprung, road = None, None
    else:
        road = settings.target_road()
        history, resp = responses.road_target(road.source, settings.speed_mph, names, settings.target_seconds,
                                              settings.target_model())
        sprung = resp.sprung
    if settings.target_noise_pct:
        noisy = history.data + measurement_noise(history.data, history.rate_hz, settings.band_hz,
                                                 settings.target_noise_pct, settings.seed)
        history = time_history.TimeHistory(noisy, history.rate_hz, history.names, history.units)
    return history, sprung, road


def post_names(rig: PostRig) -> tuple[str, ...]:
    """The drive's channels: ``post_<wheel>`` of each of ``rig``'s posts."""
    return tuple(f"post_{w}" for w in rig.wheels)


def read_identification(settings: Settings, names) -> frf.Identification:
    """``--frf``'s identification, refused (one line naming the file and what differs)
    unless it has this run's posts, response channels ``names``, rate and frequency grid,
    and was identified over the replication band."""
    known = frf.Identification.read(settings.frf)
    rate = responses.RATE_HZ
    known.require_fits(settings.frf, post_names(settings.post_rig()), names, rate,
                       np.fft.rfftfreq(settings.nperseg(), 1.0 / rate))
    band = known.provenance.get("identified_by", {}).get("band_hz")
    if band is None:
        raise ValueError(f"FRF file {settings.frf}: no identified_by band_hz; allowed: a file written by --frf-out")
    low, high = band
    if not low <= settings.band_hz[0] < settings.band_hz[1] <= high:
        raise ValueError(f"FRF file {settings.frf}: identified in {low:g}-{high:g} Hz; this run's band "
                         f"{settings.band_hz[0]:g}-{settings.band_hz[1]:g} Hz (--band-hz) is not within it")
    return known


def identification(settings: Settings, plant: responses.RigPlant, band_hz, progress: bool) -> frf.Identification:
    """The rig plays the random drive (module docstring) and H is identified from it; the
    provenance holds the drive's peak, its scale to the rig's limits, the rig's faults and
    what identified it."""
    rate = responses.RATE_HZ
    excitation = plant.identification_drive(settings.identification_s, settings.excitation_level, band_hz,
                                            settings.seed)
    scale = plant.report["scale"]
    plant.progress = progress
    spectra, _ = replication.identify(plant, excitation, rate, settings.nperseg())
    plant.progress = False
    provenance = {"excitation_peak_m": settings.excitation_level * plant.limits.stroke_m * scale,
                  "excitation_scale": scale, "identification_s": settings.identification_s, "faults": plant.faults,
                  "identified_by": {"controller": settings.controller, "vehicle": plant.rig.vehicle.name,
                                    "seed": settings.seed, "band_hz": list(band_hz),
                                    "excitation_level": settings.excitation_level}}
    return frf.Identification(spectra, post_names(plant.rig), plant.names, rate, provenance)


def run(settings: Settings, progress: bool = True) -> Result:
    """Identification (or ``--frf``'s), then the drive iteration (module docstring)."""
    names, units = responses.channel_names(settings.channels, settings.post_rig().wheels)
    known = read_identification(settings, names) if settings.frf else None
    target, target_sprung, road = _target(settings, names)
    rate = responses.RATE_HZ
    design = settings.design()
    # the target as every iteration's metrics compare with it, made once (and a target
    # without content in the band refused before any rig run)
    compared = Target(target.data, names, rate, design.band_hz, TAPER_S, settings.damage_exponent)
    plant = responses.RigPlant(settings.controller, names, rig=settings.post_rig(),
                               limit_hint="it fits at {scale:.3g} of itself: a lower --first-gain (the first drive) "
                                          "or --gain (the corrections)")

    start = time.perf_counter()
    identified = known or identification(settings, plant, design.band_hz, progress)
    spectra = identified.spectra
    identification_s = time.perf_counter() - start
    model = frf.FRF.from_spectra(spectra)
    band = (model.f >= design.band_hz[0]) & (model.f <= design.band_hz[1])

    stamps = [time.perf_counter()]

    def evaluate(y):
        metrics = compared.metrics(y)
        stamps.append(time.perf_counter())
        return {**metrics, "faults": plant.faults}

    def end_stop(metrics):
        posts = [f"{w} {f['end_stop_s']:.4g} s" for w, f in metrics["faults"].items() if f["end_stop_s"]]
        return f"end-stop contact ({', '.join(posts)}): the rig could not follow the drive" if posts else None

    result = replication.replicate(
        plant, target.data, spectra, rate, design, evaluate, iterations=settings.iterations,
        criteria=replication.Criteria(settings.rms_error_pct, tuple(settings.damage_ratio)),
        condition=plant.condition, first_gain=settings.first_gain, error_weight=compared.weight[:, 0],
        reidentify=settings.reidentify, stop_when_met=not settings.all_iterations, halt=end_stop, progress=progress)
    iteration_s = np.diff(stamps).tolist()

    timing = {"identification_s": identification_s, "iteration_s": iteration_s,
              "rig_run_s": plant.wall_s, "road_run_s": None}
    if settings.time_road_run and road is not None:
        begin = time.perf_counter()
        road_evaluation.evaluate(road_evaluation.road_setup(settings.controller, settings.speed_mph, road, rig=settings.post_rig()),
                                 t_end=settings.target_seconds)
        timing["road_run_s"] = time.perf_counter() - begin
    failed = result.stop not in ("converged", "iteration_limit")
    end_stopped = failed and "end-stop contact" in result.stop  # exit status 3 (``REPORTS_FAULTS``)
    iso = {"target": None if target_sprung is None else _iso(target_sprung, rate),
           "rig": None if result.drive is None else _iso(plant.last.sprung, rate)}  # the last run played
    if target_sprung is None:
        iso["target_reason"] = "a file target has no sprung-mass record"
    if result.drive is None:
        iso["rig_reason"] = "no drive was played"
    record = {
        "controller": settings.controller, "target": settings.target, "speed_mph": settings.speed_mph,
        "vehicle": plant.rig.vehicle.name, **({} if settings.rig is None else {"rig_file": settings.rig}),
        "target_vehicle": None if target_sprung is None else settings.target_model().name,
        "target_noise_pct": settings.target_noise_pct, "target_start_s": settings.target_start_s,
        "channels": list(names), "units": list(units), "duration_s": target.duration_s,
        "iterations": result.history,
        "converged_iteration": result.converged_iteration,
        "stop": result.stop, "failed": failed,
        "criteria": {"rms_error_pct": settings.rms_error_pct, "damage_ratio": list(settings.damage_ratio)},
        "frf": {"coherence_min": float(np.min(model.coherence[band])),
                "coherence_min_per_channel": dict(zip(names, np.min(model.coherence[band], axis=0).tolist())),
                "band_hz": list(design.band_hz), "resolution_hz": float(model.f[1]),
                "regularization": design.method, "threshold": design.threshold,
                **design.summary(result.model), "coherence_exclusion": design.coherence_min,
                **identified.provenance, "read_from": settings.frf,
                "reidentified": settings.reidentify},
        "gain": list(settings.gain), "gain_frequencies_hz": list(settings.gain_frequencies_hz),
        "first_gain": settings.first_gain,
        "iso2631": iso, "timing": timing,
        "drive_peak_m": None if result.drive is None else dict(zip(plant.rig.wheels,
                                                                   np.max(np.abs(result.drive), 0).tolist())),
    }
    traces = {"target": target.data, "first": result.first_response, "final": result.response, "rate_hz": rate,
              "f": model.f, "coherence": model.coherence, "drive": result.drive, "limits": plant.limits,
              "identification": identified}
    if failed and not end_stopped:
        return Result(record, traces, EXIT_RUN_FAILED, f"stopped: {result.stop}")
    if result.converged_iteration is None and result.history:
        record["not_converged"] = not_converged_line(result.history, settings)
        return Result(record, traces, EXIT_NOT_CONVERGED, record["not_converged"])
    return Result(record, traces)


def not_converged_line(history: list[dict], settings: Settings) -> str:
    """Why the last iteration of ``history`` missed the criteria: its worst channel's rms
    error above ``--rms-error-pct``, or a damage ratio outside ``--damage-ratio``."""
    last, runs = history[-1], len(history) - 1
    head = f"not converged after {runs} iteration{'s' if runs != 1 else ''} (--iterations)"
    channel, error = max(last["rms_error_pct"].items(), key=lambda item: item[1])
    if error > settings.rms_error_pct:
        return f"{head}: worst {channel} rms error {error:.3g} % > {settings.rms_error_pct:g} % (--rms-error-pct)"
    low, high = settings.damage_ratio
    channel, ratio = max(last["damage_ratio"].items(), key=lambda item: max(low / item[1], item[1] / high))
    return f"{head}: {channel} damage ratio {ratio:.3g} outside {low:g}-{high:g} (--damage-ratio)"


def outputs(result: Result, settings: Settings, progress: bool = False) -> list[str]:
    """``--frf-out``: the identification (``frf.Identification``, also where the iteration
    stopped). ``--drive-out``: the last drive played, a channel per post (``post_FL`` ...) [m] at 1 kHz, in
    ``--drive-format``; refused (``DriveLimitError``) unless it is within the rig's limits
    as played from that file (``roads.drive.as_played``)."""
    from roadsim.files import write_whole

    written = []
    identified = result.traces["identification"]
    if settings.frf_out:
        write_whole(settings.frf_out, identified.to_bytes())
        written.append(settings.frf_out)
    drive = result.traces["drive"]
    if not settings.drive_out or drive is None:
        return written
    posts = result.traces["limits"].posts
    history = time_history.TimeHistory(drive, responses.RATE_HZ, identified.inputs, ("m",) * len(identified.inputs))
    played = drives.as_played(history, time_history.require_suffix(settings.drive_out), settings.drive_format,
                              "the last drive", posts=posts)
    path = settings.drive_out.replace("{", "{{").replace("}", "}}")  # the hint is a format string
    drives.check(played, result.traces["limits"], hint=f"{path} not written; --drive-format float32 rounds it less")
    time_history.write(settings.drive_out, history, data_type=time_history.FORMATS[settings.drive_format])
    return written + [settings.drive_out]


def table(result: Result) -> str:
    label = kinds.label(result["controller"])
    rows = [{"iteration": h["iteration"], "worst rms error %": max(h["rms_error_pct"].values()),
             "damage ratio min": min(h["damage_ratio"].values()), "damage ratio max": max(h["damage_ratio"].values()),
             "peak ratio max": max(h["peak_ratio"].values()),
             "cavitation s (worst post)": max(f["cavitation_s"] for f in h["faults"].values()),
             "end stop s (worst post)": max(f["end_stop_s"] for f in h["faults"].values())}
            for h in result["iterations"]]
    frf_ = result["frf"]
    timing = result["timing"]
    lines = [f"replication of {result['target']} ({', '.join(result['channels'])}) under {label}, "
             f"{result['duration_s']:.1f} s",
             f"FRF: coherence min {frf_['coherence_min']:.3f} in {frf_['band_hz'][0]:g}-{frf_['band_hz'][1]:g} Hz, "
             f"{frf_['regularization']} threshold {frf_['threshold']:g}, random drive peak "
             f"{1e3 * frf_['excitation_peak_m']:.1f} mm",
             columns(rows, list(rows[0]) if rows else ["iteration"])]
    converged = result["converged_iteration"]
    lines.append(f"converged at iteration {converged}" if converged is not None else f"not converged: {result['stop']}")
    for side in ("target", "rig"):
        iso = result["iso2631"][side]
        if iso:
            lines.append(f"ISO 2631-1 {side:>6s}: " + ", ".join(f"{k} {v:.4f}" for k, v in iso.items()))
    lines.append(f"wall time: identification {timing['identification_s']:.1f} s, per iteration "
                 + " ".join(f"{s:.1f}" for s in timing["iteration_s"]) + " s"
                 + ("" if timing["road_run_s"] is None else f"; one plain road run {timing['road_run_s']:.1f} s"))
    if result["failed"]:
        lines.append(f"STOPPED: {result['stop']}")
    return "\n".join(lines)


def plots(result: Result, plot_dir) -> None:
    """Per channel the target and the first and last achieved responses (whole run and a
    2 s zoom) and their PSDs; rms error and damage ratio against iteration; the FRF's
    multiple coherence."""
    from scipy import signal

    plt = plotting.pyplot()
    plot_dir = pathlib.Path(plot_dir)
    tr = result.traces
    label = kinds.label(result["controller"])
    names, rate = result["channels"], tr["rate_hz"]
    name = f"replicate_{result['controller']}"
    if tr["final"] is not None:
        t = np.arange(tr["target"].shape[0]) / rate
        zoom = (t >= t[-1] / 2) & (t <= t[-1] / 2 + 2.0)
        labelled = [f"{channel} [{unit}]" for channel, unit in zip(names, result["units"])]
        plotting.posts_whole_and_zoom(
            plot_dir / f"{name}_time.png", t, zoom,
            [(tr["target"], dict(color="k", lw=0.8, label="target")),
             (tr["first"], dict(color="C1", lw=0.7, alpha=0.7, label=f"rig, iteration 0, {label}")),
             (tr["final"], dict(color="C0", lw=0.9, label=f"rig, last iteration, {label}"))],
            labelled, "{post}", (f"Replication, {label}: whole run", "2 s from mid-run"))
        fig, axes = plt.subplots(len(names), 1, figsize=(7, 2.2 * len(names)), sharex=True, squeeze=False)
        for i, (ax, channel, unit) in enumerate(zip(axes[:, 0], names, result["units"])):
            for data, style in ((tr["target"], dict(color="k", lw=0.8, label="target")),
                                (tr["first"], dict(color="C1", lw=0.7, label="rig, iteration 0")),
                                (tr["final"], dict(color="C0", lw=0.9, label="rig, last iteration"))):
                f, p = signal.welch(data[:, i], fs=rate, nperseg=min(4096, data.shape[0]))
                ax.semilogy(f, p, **style)
            ax.set(xlim=(0, 2 * result["frf"]["band_hz"][1]), ylabel=f"{channel}\nPSD [({unit})^2/Hz]")
        axes[0, 0].set_title(f"Replication, {label}: PSDs")
        axes[-1, 0].set_xlabel("frequency [Hz]")
        plotting.save(fig, plot_dir / f"{name}_psd.png", axes[:, 0])
    fig, (ax_e, ax_d) = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    k = [h["iteration"] for h in result["iterations"]]
    for channel in names:
        ax_e.semilogy(k, [h["rms_error_pct"][channel] for h in result["iterations"]], "o-", label=channel)
        ax_d.plot(k, [h["damage_ratio"][channel] for h in result["iterations"]], "o-", label=channel)
    ax_e.axhline(result["criteria"]["rms_error_pct"], color="k", ls="--", lw=0.8)
    for bound in result["criteria"]["damage_ratio"]:
        ax_d.axhline(bound, color="k", ls="--", lw=0.8)
    ax_e.set(ylabel="rms error [% of target rms]", title=f"Replication, {label}")
    ax_d.set(xlabel="iteration", ylabel="damage ratio rig / target")
    plotting.save(fig, plot_dir / f"{name}_convergence.png", [ax_e, ax_d])
    fig, ax = plt.subplots(figsize=(7, 3.5))
    for i, channel in enumerate(names):
        ax.plot(tr["f"], tr["coherence"][:, i], label=channel)
    ax.set(xlim=(0, 2 * result["frf"]["band_hz"][1]), ylim=(0, 1.05), xlabel="frequency [Hz]",
           ylabel="multiple coherence", title=f"FRF identification, {label}")
    plotting.save(fig, plot_dir / f"{name}_coherence.png", [ax])
