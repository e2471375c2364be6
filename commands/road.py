"""``roadsim road info``: a road profile's length and IRI, and ``ProfileFile``, the
profile argument of every command that reads one (``roadsim drive prepare`` too).

``ProfileFile`` is a settings dataclass of its own (the file and the units it is in) so
that the commands that read a profile declare and load it one way.
"""

from __future__ import annotations

from dataclasses import dataclass

from roadsim.commands.protocol import Command, Group, json_option, write_json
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

    profile: str = option(help="'default', a CSV/whitespace table or an ERD file", positional=True, metavar="PROFILE")
    elevation_unit: str = _unit("elevation")
    distance_unit: str = _unit("distance")

    def load(self):
        """The profile (``road_profile.load``)."""
        from roadsim.roads.road_profile import load

        return load(self.profile, elevation_unit=self.elevation_unit, distance_unit=self.distance_unit)


@dataclass(frozen=True, kw_only=True)
class InfoSettings:
    """The options of ``roadsim road info``."""

    json: str | None = json_option()
    road: ProfileFile
    segment_m: float | None = option(None, "also the IRI of each L-metre segment, the quarter car carried on through "
                                           "them [m]", metavar="L", allowed=Range(0.0, 1e6, low_open=True))


def info(settings: InfoSettings) -> int:
    """Prints (and writes as JSON) the profile's length, spacing and IRI per wheel track,
    with ``--segment-m`` per segment too."""
    from roadsim.roads.iri import IN_PER_MI

    profile = settings.road.load()
    segments = None if settings.segment_m is None else profile.iri_segments(settings.segment_m)
    left, right = profile.iri()
    result = {"length_m": profile.length, "iri_left_m_per_km": left, "iri_right_m_per_km": right,
              "spacing_m": profile.spacing, "name": profile.name}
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
    return 0


INFO = Command("length and IRI (ASTM E1926) of a profile file or the bundled default", InfoSettings, info,
               ("roadsim road info default --json out/road.json",))
