"""``roadsim road info``: a road profile's length and IRI, and ``ProfileFile``, the
profile argument of every command that reads one (``roadsim drive prepare`` too).

``ProfileFile`` is a settings dataclass of its own (the file and the units it is in) so
that the commands that read a profile declare and load it one way.
"""

from __future__ import annotations

import pathlib
from dataclasses import dataclass

from roadsim.commands.protocol import Command, Group, json_option, plot_dir_option, write_json
from roadsim.roads.road_profile import UNITS
from roadsim.settings import Range, option

GROUP = Group("road profiles", ("roadsim road info default",))


def _unit(what: str):
    """The unit of the profile file's ``what`` (``road_profile.UNITS``)."""
    return option("m", f"unit of the profile file's {what}s ('default' is in m; an ERD file's header units, where it "
                       "states them, must agree)", choices=tuple(UNITS))


@dataclass(frozen=True)
class ProfileFile:
    """A road profile file and the units of its columns."""

    profile: str = option(help="'default', a CSV/whitespace table, an ERD file or an OpenCRG surface (.crg)",
                          positional=True, metavar="PROFILE")
    elevation_unit: str = _unit("elevation")
    distance_unit: str = _unit("distance")

    def load(self, track_m: float | None = None):
        """The profile (``roads.spec.profile``; an OpenCRG surface's tracks at +-``track_m``
        / 2, by default the bus's)."""
        from roadsim.roads import spec

        return spec.profile(self.profile, elevation_unit=self.elevation_unit, distance_unit=self.distance_unit,
                            track_m=spec.BUS_TRACK_M if track_m is None else track_m)


@dataclass(frozen=True, kw_only=True)
class InfoSettings:
    """The options of ``roadsim road info``."""

    json: str | None = json_option()
    road: ProfileFile
    segment_m: float | None = option(None, "also the IRI of each L-metre segment, the quarter car carried on through "
                                           "them [m]", metavar="L", allowed=Range(0.0, 1e6, low_open=True))
    track_m: float | None = option(None, "an OpenCRG surface's track width: its tracks at v = +-T/2 [m] (default: the "
                                         "bundled car's wheels)", metavar="T", allowed=Range(0.0, 100.0, low_open=True))
    plot_dir: str | None = plot_dir_option()


def info(settings: InfoSettings) -> int:
    """Prints (and writes as JSON) the profile's length, spacing and IRI per wheel track,
    with ``--segment-m`` per segment too."""
    from roadsim.roads.iri import IN_PER_MI

    from roadsim.assets.vehicles import PASSENGER_CAR
    from roadsim.roads import crg, spec

    surface = crg.surface(settings.road.profile) if spec.is_crg(settings.road.profile) else None
    track = spec.front_track_m(PASSENGER_CAR) if settings.track_m is None else settings.track_m
    profile = settings.road.load(track)
    segments = None if settings.segment_m is None else profile.iri_segments(settings.segment_m)
    left, right = profile.iri()
    result = {"length_m": profile.length, "iri_left_m_per_km": left, "iri_right_m_per_km": right,
              "spacing_m": profile.spacing, "name": profile.name}
    if surface is not None:
        result["width_m"] = surface.width
        result["tracks"] = {side: {"lateral_m": sign * 0.5 * track, "min_m": float(z.min()), "max_m": float(z.max()),
                                   "mean_m": float(z.mean()), "iri_m_per_km": iri}
                            for side, sign, z, iri in (("left", 1, profile.left, left), ("right", -1, profile.right, right))}
        print(f"OpenCRG surface {surface.width:g} m wide; tracks at v = +-{0.5 * track:g} m")
    print(f"{profile.name}: {profile.length:.1f} m at {profile.spacing:g} m spacing; IRI left "
          f"{left:.3f} m/km ({left / IN_PER_MI:.1f} in/mi), right {right:.3f} m/km "
          f"({right / IN_PER_MI:.1f} in/mi)")
    if segments is not None:
        result["segments"] = segments
        print(f"{'start [m]':>10s} {'end [m]':>10s} {'left [m/km]':>12s} {'right [m/km]':>12s}")
        for seg in result["segments"]:
            print(f"{seg['start_m']:10.1f} {seg['end_m']:10.1f} {seg['iri_left_m_per_km']:12.3f} "
                  f"{seg['iri_right_m_per_km']:12.3f}")
    write_json(result, settings.json)
    if settings.plot_dir:
        print(f"wrote {plot(profile, surface, track, settings.plot_dir)} (and .svg)")
    return 0


def plot(profile, surface, track_m: float, plot_dir) -> pathlib.Path:
    """The road's plot in ``plot_dir``: an OpenCRG surface's height map with the two tracks
    drawn on it above their elevations, or a profile's two tracks."""
    from roadsim import plotting

    plt = plotting.pyplot()
    path = pathlib.Path(plot_dir) / f"road_{profile.name}.png"
    if surface is None:
        fig, ax = plt.subplots(figsize=(8, 3.5))
        axes = [ax]
    else:
        fig, (top, ax) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
        mesh = top.pcolormesh(surface.u, surface.v, 1e3 * surface.elevation.T, shading="nearest", cmap="terrain")
        fig.colorbar(mesh, ax=top, label="elevation [mm]")
        for v, label in ((0.5 * track_m, "left track"), (-0.5 * track_m, "right track")):
            top.axhline(v, color="k", lw=0.8, ls="--" if v < 0 else "-", label=label)
        top.set(ylabel="v, to the left [m]", title=f"OpenCRG surface {profile.name}")
        axes = [top, ax]
    ax.plot(profile.x, 1e3 * profile.left, lw=0.8, label="left track")
    ax.plot(profile.x, 1e3 * profile.right, lw=0.8, label="right track")
    ax.set(xlabel="distance [m]", ylabel="elevation [mm]", title=None if surface is not None else profile.name)
    plotting.save(fig, path, axes)
    return path


INFO = Command("length and IRI (ASTM E1926) of a profile file, an OpenCRG surface or the bundled default",
               InfoSettings, info, ("roadsim road info default --json out/road.json",
                                    "roadsim road info my_road.crg --track-m 1.6 --plot-dir out"))
