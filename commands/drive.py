"""``roadsim drive info`` and ``roadsim drive prepare``: the rig's drive and response time
histories (``roadsim.roads.time_history``, ``roadsim.roads.drive``).

``drive prepare``'s checks of its options (the file's suffix, the speed, the file rate)
are its settings' own, so they refuse a bad one before any output is tried or work done.
"""

from __future__ import annotations

from dataclasses import dataclass

from roadsim.assets import catalog
from roadsim.commands.protocol import Command, Group, json_option, quiet_option, write_json
from roadsim.commands.road import ProfileFile
from roadsim.experiments.road import drive_format_option, scale_option
from roadsim.roads import drive
from roadsim.settings import option

GROUP = Group("rig drive and response time histories (RPC III .rsp/.drv/.tim, CSV)", ("roadsim drive info run.rsp",))


@dataclass(frozen=True, kw_only=True)
class InfoSettings:
    """The options of ``roadsim drive info``."""

    file: str = option(help="an RPC III (.rsp, .drv, .tim) or CSV (time_s,name [unit],...) file", positional=True,
                       metavar="FILE")
    json: str | None = json_option("the summary")


def info(settings: InfoSettings) -> int:
    """Prints (and writes as JSON) the file's channels, rate, points and duration."""
    from roadsim.roads import time_history

    summary = time_history.read(settings.file).summary()
    print(f"{settings.file}: {summary['points']} points at {summary['rate_hz']:g} Hz, {summary['duration_s']:g} s")
    print(f"{'channel':24s} {'unit':8s} {'min':>12s} {'max':>12s} {'rms':>12s}")
    for c in summary["channels"]:
        print(f"{c['name']:24s} {c['unit']:8s} {c['min']:12.6g} {c['max']:12.6g} {c['rms']:12.6g}")
    write_json(summary, settings.json)
    return 0


INFO = Command("channels (name, unit, min, max, rms), rate, points and duration of a time-history file", InfoSettings,
               info, ("roadsim drive info drive.drv --json out/drive.json",))


@dataclass(frozen=True, kw_only=True)
class PrepareSettings:
    """The options of ``roadsim drive prepare``."""

    speed_mph: float = option(help="vehicle speed [mph]", allowed=drive.SPEED_RANGE_MPH)
    out: str = option(help="the drive file (.drv, .rsp, .tim: RPC III; .csv), one channel per post in m",
                      output=True, metavar="DRIVE")
    highpass_wavelength_m: float = option(drive.DEFAULT_HIGHPASS_WAVELENGTH_M, "the longest road wavelength kept [m]",
                                          allowed=drive.HIGHPASS_WAVELENGTH_RANGE_M)
    rate_hz: float = option(drive.FILE_RATE_HZ, "samples per second in the file [Hz]", allowed=drive.file_rate_range())
    scale_to_fit: bool = scale_option()
    drive_format: str = drive_format_option()
    vehicle: str = catalog.vehicle_option(what="the vehicle the drive is for (a post per wheel, each axle's delayed by "
                                       "its distance behind the front one; its loads set the posts' limits, its track picks an OpenCRG road's tracks)")
    rig: str | None = catalog.rig_option()
    json: str | None = json_option("the limit check")
    quiet: bool = quiet_option()
    road: ProfileFile

    def __post_init__(self):
        """Refuses a drive file of an unknown suffix and an unknown or unreadable vehicle,
        each in one line naming the option (the numbers' ranges are their fields',
        checked by ``settings_from``)."""
        from roadsim.roads import time_history

        time_history.require_suffix(self.out, "--out")
        catalog.post_rig(self.vehicle, self.rig)


def prepare(settings: PrepareSettings) -> int:
    """Writes the profile's prepared drive (``roads.drive.prepare``) as a time history, block
    by block (``Drive.write``); its limit check, of the drive as played from that file
    (``roads.drive.as_played``, also block by block), on the console and in the JSON. The
    check and the write show progress bars unless ``--quiet``."""
    from roadsim.experiments.road import drive_line
    from roadsim.roads import drive, spec, time_history
    from roadsim.roads.road_profile import MPH

    rig = catalog.post_rig(settings.vehicle, settings.rig)
    suffix = time_history.require_suffix(settings.out)

    def played(d):
        return drive.as_played(d, suffix, settings.drive_format, d.name, settings.rate_hz)

    prepared, report = drive.prepare(settings.road.load(spec.front_track_m(rig.vehicle)), settings.speed_mph * MPH,
                                     rig.vehicle.lags(), settings.highpass_wavelength_m, limits=drive.RigLimits.of(rig),
                                     scale_to_fit=settings.scale_to_fit, played=played, progress=not settings.quiet)
    points = prepared.write(settings.out, settings.rate_hz, time_history.FORMATS[settings.drive_format],
                            progress=not settings.quiet)
    duration_s = (points - 1) / settings.rate_hz  # as the file's time history gives it
    print(drive_line(report))
    print(f"wrote {settings.out} ({points} points at {settings.rate_hz:g} Hz, {duration_s:.3f} s)")
    write_json({"profile": settings.road.profile, "speed_mph": settings.speed_mph, "vehicle": rig.vehicle.name,
                "out": settings.out,
                "rate_hz": settings.rate_hz, "points": points, "duration_s": duration_s,
                "drive_format": settings.drive_format, **report},
               settings.json)
    return 0


PREPARE = Command("a road profile's drive for the rig: offset, grade and long wavelengths removed, faded in and out, "
                  "checked against the rig's stroke, velocity and acceleration (roads.drive)", PrepareSettings, prepare,
                  ("roadsim drive prepare road.csv --speed-mph 35 --out road_35mph.drv --json out/drive.json",))
