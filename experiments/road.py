"""A vehicle on its rig tracking a road, against the vehicle on the road (Sec. 5.5).

The transit bus on the four-poster (or ``--vehicle``: any vehicle on one post per wheel),
each post tracking its wheel's road elevation under
the thesis's decentralized loops (``--controller``: the NLC, the valve-aware NLC or
PID+Delta p; native at 5 kHz), against the same bus driven on the road
(``roadsim.runs.road_evaluation``): the Euclidean plate error per post beside Table 5-1,
rms accelerations beside Table 5-2, the sprung-mass PSD error beside Table 5-3, the
real-time factor. Plots in the style of Fig 5.11 (rear-left plate tracking) and Fig 5.12
(sprung-mass PSDs), every post over the whole run and a 2 s zoom; ``--video`` renders
an MP4 from ``--camera`` (chase, side, free) beside the plates' tracking errors, the
displayed motion times ``--exaggerate`` (headless machines need MUJOCO_GL=egl).

Beyond the thesis, for sweeps (``roadsim sweep``): ``--road iso8608:<class>`` synthesizes
an ISO 8608 road of that class from ``--road-seed`` (``roads.spec.iso8608_profile``,
``--road-seconds`` long, 60 s by default), ``--road-seconds`` keeps a profile's first
seconds (the stretch they play, prepared and checked as a road of its own:
``roads.drive.played_stretch``), ``--plant-<parameter>`` changes a plant parameter against the controllers'
nominal model (``hydraulics.uncertainty``; -0.4 is -40 %), and ``--physics-step-ms`` steps the mechanics
coarser with the hydraulics, valves and loops substepped at 0.2 ms inside (the multi-rate rig,
docs/plugin.md).

The road is played as its prepared drive (``roads.drive``: high-passed at
``--highpass-wavelength-m``, tapered, checked against the rig's stroke, velocity and
acceleration limits; a drive beyond them is refused unless ``--scale-to-fit``). The run
reports per post what the rig could not do (``faults``: time in an end stop, at the
pressure floor, with the current saturated, and the plugin's fault bits); the command
exits with status 3 after writing its JSON when a post touched an end stop, unless
``--allow-faults``. ``--vehicle`` puts another vehicle (a bundled one or a file,
docs/vehicles.md) on the rig, one post under each wheel, and on the road, each axle's
wheels its distance behind the front axle. The thesis's columns are shown for the bus
on the whole bundled road at 35 and 55 mph only (the JSON's ``whole_road`` says whether the
run played the whole road).
"""

from __future__ import annotations

import dataclasses
import re
import pathlib
from dataclasses import dataclass

from roadsim import plotting
from roadsim.assets import catalog
from roadsim.assets.four_poster import PostRig
from roadsim.assets.vehicles import TRANSIT_BUS
from roadsim.envs.cameras import CAMERAS
from roadsim.controllers import kinds
from roadsim.roads import channels, spec
from roadsim.roads.drive import (DEFAULT_HIGHPASS_WAVELENGTH_M, HIGHPASS_WAVELENGTH_RANGE_M, SPEED_RANGE_MPH,
                                 played_stretch)
from roadsim.roads.road_profile import MPH, UNITS, RoadProfile
from roadsim.roads.spec import Road
from roadsim.runs.road_evaluation import RoadEvaluation, RoadSetup, evaluate, road_setup
from roadsim.experiments import road_video
from roadsim.experiments.protocol import Result
from roadsim.settings import SECONDS, SEED, Range, check_ranges, option
from roadsim.hydraulics.schema import SERVOACTUATOR_ATTRIBUTES
from roadsim.hydraulics.uncertainty import CHANGE_RANGE, PARAMETERS
from roadsim.setups import ROAD_SIMULATOR, SPOOL_FREQUENCY_RANGE_HZ

REPORTS_FAULTS = True
"""Its records hold ``faults`` (the CLI's exit status 3 on end-stop contact)."""

THESIS_SPEEDS_MPH = (35.0, 55.0)
"""The speeds of the thesis's Tables 5-1 to 5-3, on its road (our bundled stand-in)."""

THESIS_TABLE_5_1 = {  # Euclidean position error [mm], FL, FR, RR, RL
    (35, "pid_dp"): (0.166, 0.189, 0.645, 0.640), (35, "nlc"): (0.060, 0.072, 0.088, 0.072),
    (55, "pid_dp"): (0.338, 0.362, 0.897, 0.893), (55, "nlc"): (0.137, 0.162, 0.211, 0.177),
}
THESIS_TABLE_5_2 = {  # rms accelerations [g]: sprung, front unsprung, rear unsprung
    (35, "pid_dp"): (0.0116, 0.3242, 0.3926), (35, "nlc"): (0.0120, 0.3201, 0.4564),
    (35, "road"): (0.0119, 0.3176, 0.4377),
    # 55 mph NLC front unsprung reads 0.0538 in the thesis, a slip for 0.538 (beside 0.540, 0.5205)
    (55, "pid_dp"): (0.0172, 0.5400, 0.6089), (55, "nlc"): (0.0187, 0.538, 0.7022),
    (55, "road"): (0.0184, 0.5205, 0.6700),
}
THESIS_TABLE_5_3 = {  # Euclidean error of the sprung-mass acceleration PSD [g^2/Hz]
    (35, "pid_dp"): 8.3967e-6, (35, "nlc"): 4.0320e-6, (55, "pid_dp"): 16.7080e-6, (55, "nlc"): 4.5079e-6,
}


SYNTHESIZED_SECONDS = 60.0
"""Default length of a synthesized road [s at the speed]."""


def highpass_option():
    """The drive preparation's high-pass wavelength, an option of every road run."""
    return option(DEFAULT_HIGHPASS_WAVELENGTH_M, "drive preparation: the longest road wavelength kept [m] (roads.drive)",
                  allowed=HIGHPASS_WAVELENGTH_RANGE_M)


def scale_option():
    """Scale a drive beyond the rig's limits instead of refusing it, an option of every road run."""
    return option(False, "scale a drive beyond the rig's limits down to fit (reported) instead of refusing it")


def drive_format_option():
    """The sample format of a written RPC III drive (``time_history.FORMATS``), an option of
    every command that writes one."""
    from roadsim.roads.time_history import FORMATS

    return option("int16", "sample format of an RPC III drive file written (int16: each channel's peak to "
                           "+-32767; float32); its limit check is of the drive as played from it",
                  choices=tuple(FORMATS))


def channel_map_option():
    """Drive channels for posts a drive file names otherwise (``roads.channels``), an option
    of every command that plays one."""
    return option(None, "a drive file's channels for the posts, where its names do not say: POST=FILECHANNEL or "
                      "POST=-FILECHANNEL (sign flipped) ...", metavar="POST=FILECHANNEL")


def unit_option(what: str):
    """The unit of a profile file's ``what`` (``road_profile.UNITS``)."""
    return option("m", f"unit of a profile file's {what}", choices=tuple(UNITS))


def plant_option(what: str):
    """``--plant-<parameter>``: the plant's relative change of a parameter (``what``)
    against the controllers' model (``uncertainty.CHANGE_RANGE``)."""
    return option(0.0, f"plant {what}", allowed=CHANGE_RANGE)


PHYSICS_STEP_RANGE_MS = Range(1e3 * ROAD_SIMULATOR.timestep,
                              1e3 * ROAD_SIMULATOR.timestep * SERVOACTUATOR_ATTRIBUTES["substeps"].hi)
"""[ms] MuJoCo steps a road run may give the mechanics: from the 0.2 ms single-rate step to
the plugin's most hydraulic substeps of it (``PostRig.multirate``)."""


def physics_step_option():
    """MuJoCo's step for the mechanics, the hydraulics substepping inside it, an option of
    every road run."""
    return option(None, "MuJoCo's step for the mechanics [ms], a whole multiple of the 0.2 ms step at which the "
                        "hydraulics, valves and inner loops then substep inside it (multi-rate, docs/plugin.md; "
                        "default: 0.2 ms, single-rate)", allowed=PHYSICS_STEP_RANGE_MS)


def rig_with_step(rig: PostRig, physics_step_ms: float | None) -> PostRig:
    """``rig``, or with ``physics_step_ms`` its multi-rate form (``PostRig.multirate``)."""
    return rig if physics_step_ms is None else rig.multirate(1e-3 * physics_step_ms)


EXAGGERATE_RANGE = Range(0.0, 1000.0, low_open=True)
"""The video's motion factor: a shrink or a magnification, up to 1000x (the plates'
sub-millimetre errors made visible; beyond, the bus leaves the frame)."""


@dataclass(frozen=True)
class Settings:
    """Options of ``roadsim experiment road``."""

    controller: str = option(help="the posts' inner loops", choices=kinds.NAMES)
    speed_mph: float = option(35.0, "vehicle speed [mph]", allowed=SPEED_RANGE_MPH)
    vehicle: str = catalog.vehicle_option()
    rig: str | None = catalog.rig_option()
    road: str = option("default", "'default' (the bundled 500 m IRI-170 road), a profile file, "
                                  "'iso8608:<A-H>' (a synthesized road of that class), or a drive file "
                                  "(.drv, .rsp, .tim: RPC III, e.g. from roadsim drive prepare; played as it is)")
    spool_frequency: float | None = option(
        None, "spool natural frequency of plant and controllers [Hz] "
              f"(default: the actuator's, {ROAD_SIMULATOR.actuator.valve.frequency:g} Hz)",
        allowed=SPOOL_FREQUENCY_RANGE_HZ)
    video: str | None = option(None, "write an MP4 of the bus on the rig here (needs MUJOCO_GL=egl headless)",
                               metavar="PATH", output=True)
    video_seconds: float = option(10.0, "length of the video [s]", allowed=SECONDS)
    camera: str = option("chase", "the video's view: the bus on the rig, a close-up of the rear-left post, or "
                                  "the free camera", choices=CAMERAS)
    exaggerate: float = option(1.0, "the video's displayed motion times this factor about the rest pose "
                                    "(stated on the frames); the metrics are unchanged",
                                allowed=EXAGGERATE_RANGE)
    highpass_wavelength_m: float = highpass_option()
    scale_to_fit: bool = scale_option()
    physics_step_ms: float | None = physics_step_option()
    elevation_unit: str = unit_option("elevations")
    distance_unit: str = unit_option("distances")
    channel_map: tuple[str, ...] | None = channel_map_option()
    road_seed: int = option(0, "seed of a synthesized ISO 8608 road", allowed=SEED)
    road_seconds: float | None = option(
        None, f"only the road's first seconds [s] (default: all of a profile, {SYNTHESIZED_SECONDS:g} s of a synthesized road)",
        allowed=SECONDS)
    plant_bulk_modulus: float = plant_option("beta_e change against the controllers' model (-0.4: -40%)")
    plant_flow_coefficient: float = plant_option("C_v change against the controllers' model")
    plant_leakage_internal: float = plant_option("C_L change against the controllers' model")
    plant_friction: float = plant_option("friction change against the controllers' model")
    plant_supply_pressure: float = plant_option("p_S change against the controllers' model")

    def __post_init__(self):
        check_ranges(self)
        if self.video is not None and pathlib.Path(self.video).suffix.lower() != ".mp4":
            raise ValueError(f"video = {self.video!r}; allowed: an .mp4 path (the video is H.264 in MP4)")
        # an unknown or unreadable vehicle or rig file, or a step off the hydraulic grid, is refused before any work
        channels.parse_map(self.channel_map or (), self.post_rig().wheels, "channel_map")

    def plant(self) -> dict[str, float]:
        """The plant's factors against the nominal model (``uncertainty.perturbed``), the
        unchanged parameters left out."""
        return {name: 1.0 + change for name in PARAMETERS if (change := getattr(self, f"plant_{name}")) != 0.0}

    def model_vehicle(self):
        """The vehicle's model (``catalog.vehicle_model``)."""
        return catalog.vehicle_model(self.vehicle)

    def post_rig(self) -> PostRig:
        """The vehicle on its rig, changed by the rig file (``catalog.post_rig``), at the
        physics step (``rig_with_step``)."""
        return rig_with_step(catalog.post_rig(self.vehicle, self.rig), self.physics_step_ms)

    def played_road(self) -> Road:
        """The road (``roads.spec``): a synthesized ISO 8608 road long enough for
        ``road_seconds`` at ``speed_mph`` under the vehicle, from ``road_seed``; a drive file;
        a profile file in its units. With ``road_seconds``, a file profile is cut to the
        stretch those seconds play (``drive.played_stretch``), prepared as a road of its own,
        and is the whole road only if it was no longer."""
        seconds = SYNTHESIZED_SECONDS if self.road_seconds is None else self.road_seconds
        vehicle = self.model_vehicle()
        road_spec = spec.parse(self.road)
        road = spec.resolve(road_spec, seed=self.road_seed,
                            length_m=spec.synthesized_road_length_m(vehicle, self.speed_mph, seconds),
                            elevation_unit=self.elevation_unit, distance_unit=self.distance_unit,
                            channel_map=self.channel_map or (), track_m=spec.front_track_m(vehicle),
                            posts=vehicle.wheels)
        if self.road_seconds is None or road_spec.synthesized or not isinstance(road.source, RoadProfile):
            return road
        stretch = played_stretch(road.source, self.road_seconds, self.speed_mph * MPH, vehicle.wheelbase)
        return dataclasses.replace(road, source=stretch, whole=stretch is road.source)

    def setup(self) -> RoadSetup:
        """The run, built: the vehicle on the rig under ``controller``'s loops with the
        plant's changes and the spool frequency, and the road's drive."""
        return road_setup(self.controller, self.speed_mph, self.played_road(), rig=self.post_rig(),
                          spool_frequency=self.spool_frequency, plant=self.plant(),
                          highpass_wavelength_m=self.highpass_wavelength_m, scale_to_fit=self.scale_to_fit)


def record(evaluation: RoadEvaluation) -> dict:
    """The evaluation's metrics with the thesis's values beside them (Tables 5-1 to 5-3;
    None where the thesis has none, and for any road but the whole bundled one at any speed
    but exactly 35 or 55 mph), the PSDs last."""
    kind, speed = evaluation["controller"], evaluation["speed_mph"]
    if not (evaluation["bundled_road"] and evaluation["whole_road"] and speed in THESIS_SPEEDS_MPH and evaluation["vehicle"] == TRANSIT_BUS.name):
        speed = None
    out = {k: v for k, v in evaluation.items() if k != "psd"}
    posts, accels = list(evaluation["euclidean_position_error_mm"]), list(evaluation["rms_accel_g"])
    out["thesis_euclidean_position_error_mm"] = dict(zip(posts, THESIS_TABLE_5_1.get((speed, kind),
                                                                                     (None,) * len(posts))))
    out["thesis_rms_accel_g"] = dict(zip(accels, THESIS_TABLE_5_2.get((speed, kind), (None,) * len(accels))))
    out["thesis_rms_accel_on_road_g"] = dict(zip(accels, THESIS_TABLE_5_2.get((speed, "road"), (None,) * len(accels))))
    out["thesis_psd_euclidean_error"] = THESIS_TABLE_5_3.get((speed, kind))
    out["psd"] = evaluation["psd"]
    return out


def run(settings: Settings, progress: bool = True) -> Result:
    """The road on the rig and on the road (with ``settings.video``, the states the video
    needs; ``outputs`` writes it)."""
    setup = settings.setup()
    stride = road_video.frame_stride(setup.rig.timestep) if settings.video else None
    evaluation = evaluate(setup, t_end=settings.road_seconds, progress=progress, state_every=stride,
                          video_seconds=settings.video_seconds)
    out = record(evaluation) if settings.rig is None else {**record(evaluation), "rig_file": settings.rig}
    return Result(out, traces=evaluation)


def outputs(result: Result, settings: Settings, progress: bool = True) -> list[str]:
    """The video ``settings.video`` asks for (after the JSON and plots): what it wrote."""
    if not settings.video:
        return []
    frames = road_video.write(result.traces, settings.video, seconds=settings.video_seconds, progress=progress,
                              camera_name=settings.camera, exaggerate=settings.exaggerate)
    return [f"{settings.video} ({frames} frames)"]


def _cell(value, fmt: str) -> str:
    return "-" if value is None else fmt % value


def fault_lines(faults: dict) -> list[str]:
    """The console's lines of a run's ``faults``: one per post that had any, or one saying
    none."""
    lines = [f"{w:>5s}: end stop {f['end_stop_s']:.4g} s, cavitation {f['cavitation_s']:.4g} s, current saturated "
             f"{f['current_saturated_s']:.4g} s" + (f", fault bits {', '.join(f['fault_bits'])}" if f["fault_bits"] else "")
             for w, f in faults.items()
             if f["end_stop_s"] or f["cavitation_s"] or f["current_saturated_s"] or f["fault_bits"]]
    return ["faults: none"] if not lines else ["faults:"] + lines


def drive_line(report: dict) -> str:
    """The console's line of a drive's check (``drive.check``; from a road,
    ``drive.prepare``)."""
    peaks = {q: max(v["value"] for v in posts.values()) for q, posts in report["peaks"].items()}
    limits = report["limits"]
    source = f"high-pass {report['highpass_wavelength_m']:g} m" if "highpass_wavelength_m" in report else "as given"
    return (f"drive: {source}, scale {report['scale']:.4g}; peak "
            f"{1e3 * peaks['displacement']:.1f} mm (limit {1e3 * limits['stroke_m']:.1f}), "
            f"{peaks['velocity']:.3g} m/s (limit {limits['velocity_mps']:.3g}), {peaks['acceleration']:.3g} m/s^2 "
            f"(limit {min(limits['acceleration_mps2'].values()):.3g})")


def played(result) -> str:
    """What a run played, as its table and plots name it: the road at its speed, or a drive
    file under its own name and duration (its speed is no property of it)."""
    file = result["drive"].get("file")
    if file:
        return f"playing the drive file {file['name']} ({file['duration_s']:.1f} s)"
    return f"at {result['speed_mph']:g} mph on {result['road']}"


def table(result: Result) -> str:
    thesis = result["thesis_euclidean_position_error_mm"]
    vehicle = "" if result["vehicle"] == TRANSIT_BUS.name else f" with the {result['vehicle']}"
    lines = [f"{result['controller']}{vehicle} {played(result)}, spool "
             f"{result['spool_frequency_hz']:g} Hz, over {result['duration_s']:.1f} s (real-time factor "
             f"{result['realtime_factor']:.1f})", drive_line(result["drive"]),
             f"{'post':>5s} {'Euclidean error [mm]':>21s} {'thesis [mm]':>12s}"]
    for wheel, value in result["euclidean_position_error_mm"].items():
        lines.append(f"{wheel:>5s} {value:21.4f} {_cell(thesis[wheel], '%.3f'):>12s}")
    lines.append(f"{'rms accel [g]':>16s} {'rig':>8s} {'road':>8s} {'thesis rig':>11s} {'thesis road':>12s}")
    for key, value in result["rms_accel_g"].items():
        t_rig, t_road = result["thesis_rms_accel_g"][key], result["thesis_rms_accel_on_road_g"][key]
        lines.append(f"{key:>16s} {value:8.4f} {result['rms_accel_on_road_g'][key]:8.4f} "
                     f"{_cell(t_rig, '%.4f'):>11s} {_cell(t_road, '%.4f'):>12s}")
    t_psd = result["thesis_psd_euclidean_error"]
    lines.append(f"sprung-mass PSD Euclidean error {result['psd_euclidean_error'] * 1e6:.4f} x 1e-6 g^2/Hz"
                 f" (thesis {_cell(None if t_psd is None else t_psd * 1e6, '%.4f')})")
    return "\n".join(lines + fault_lines(result["faults"]))


def plot_run(evaluation: RoadEvaluation, plot_dir) -> None:
    """Fig 5.11-style plate tracking of every post, over the whole run (left; decimated
    to at most ``road_evaluation.TRACE_POINTS`` samples) and a 2 s zoom from mid-run (right,
    every step), the road drawn above the plate; and the sprung-mass PSDs on
    the rig and on the road (Fig 5.12). Legends and titles name the controller."""
    plt = plotting.pyplot()
    plot_dir = pathlib.Path(plot_dir)
    t, x, ref = evaluation.t, evaluation.x, evaluation.reference
    controller, speed = evaluation["controller"], evaluation["speed_mph"]
    label = kinds.label(controller)
    # a road other than the bundled one is named in the files, so runs on two roads can share a folder
    road_name = "" if evaluation["bundled_road"] else "_" + re.sub(r"[^\w.-]+", "_", pathlib.Path(str(evaluation["road"])).stem)
    file = evaluation["drive"].get("file")
    name = f"road{road_name}_{controller}" + ("" if file else f"_{speed:g}mph")
    what = f"drive {file['name']}" if file else f"{speed:g} mph"
    plotting.posts_whole_and_zoom(
        plot_dir / f"{name}_tracking.png", t, evaluation.zoom,
        [(1e3 * x, dict(lw=1.2, color="C0", label=f"plate, {label}")),
         (1e3 * ref, dict(color="k", linestyle="--", lw=0.8, zorder=3, label="road"))],
        evaluation.posts, "{post} position [mm]", (f"Load plates, {label}, {what}: whole run",
                                         "2 s from mid-run (cf. Fig 5.11)"))
    psd = evaluation["psd"]
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.semilogy(psd["f_hz"], psd["rig"], lw=1.2, color="C0", label=f"on the rig, {label}")
    ax.semilogy(psd["f_hz"], psd["road"], "k--", lw=0.8, zorder=3, label="on the road")
    ax.set(xlabel="frequency [Hz]", ylabel="PSD [g^2/Hz]",
           title=f"Sprung-mass vertical acceleration, {label}, {what} (cf. Fig 5.12)")
    plotting.save(fig, plot_dir / f"{name}_psd.png", [ax])


def plots(result: Result, plot_dir) -> None:
    """``plot_run`` of the run."""
    plot_run(result.traces, plot_dir)
