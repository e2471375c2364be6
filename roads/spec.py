"""A road as the command line, a sweep spec or an env names it, parsed in one place.

A road spec is one of

* ``default``: the bundled 500 m IRI-170 road (``roads.default_road``);
* ``iso8608:<class>`` or ``iso8608:<low>-<high>``: a road synthesized from ISO 8608's
  displacement PSD of that class (A-H), one class of the range drawn per env episode;
* a profile file (CSV, whitespace table or ERD; ``road_profile.load``);
* an OpenCRG surface (``.crg``; ``roads.crg``), its wheel tracks at +-track / 2 of the
  vehicle that runs on it;
* a drive file (RPC III ``.rsp``, ``.drv``, ``.tim``; e.g. from ``roadsim drive prepare``),
  played as it is.

``parse`` is the only function that reads a spec string; what comes after it takes the
``RoadSpec``. ``resolve`` makes a spec the ``Road`` a single run plays: the profile or
drive, with the name its results carry.
"""

from __future__ import annotations

import pathlib
from dataclasses import dataclass
from functools import lru_cache

from roadsim.assets.vehicles import TRANSIT_BUS
from roadsim.roads import crg, iso8608, time_history
from roadsim.roads.drive import Drive
from roadsim.roads.road_profile import DEFAULT_ROAD, MPH, WHEELS, RoadProfile, load

ISO_PREFIX = "iso8608:"
CLASSES = "ABCDEFGH"
"""ISO 8608's road classes, smoothest first."""

SYNTHESIS_SPACING_M = 0.05
"""[m] grid of a synthesized road: 20 samples per metre, above the 30 Hz drive low-pass's
wavelength at every speed up to 150 mph (2.2 m)."""
SYNTHESIS_TRACK_WIDTH_M = 2.1
"""[m] left/right coherence width of a synthesized road (assumed: about a bus's track, as the
bundled road's, ``default_road.TRACK_WIDTH``)."""
SYNTHESIS_HARMONICS = 800
"""Harmonics of a synthesized road (``iso8608.synthesize``)."""

ALLOWED = ("'default', a profile path, an OpenCRG file (.crg), a drive file (.rsp, .drv, .tim), "
           "'iso8608:<A-H or range>'")


@dataclass(frozen=True)
class RoadSpec:
    """A parsed road spec.

    Attributes:
      text: the spec as given.
      iso_classes: the ISO 8608 classes of a synthesized road, () for a file road.
    """

    text: str
    iso_classes: tuple[str, ...] = ()

    @property
    def synthesized(self) -> bool:
        return bool(self.iso_classes)

    @property
    def drive_file(self) -> bool:
        """A drive file, played as it is (not a profile)."""
        return not self.synthesized and pathlib.Path(self.text).suffix.lower() in time_history.RPC_SUFFIXES

    @property
    def bundled(self) -> bool:
        """The bundled road (the thesis's road stand-in, whose tables are shown beside it)."""
        return self.text == "default" or (not self.synthesized and
                                           pathlib.Path(self.text).resolve() == DEFAULT_ROAD.resolve())


def parse(road) -> RoadSpec:
    """``road`` parsed; ValueError naming it where it is no road spec (module docstring)."""
    if not isinstance(road, str) or not road:
        raise ValueError(f"road = {road!r}; allowed: {ALLOWED}")
    if not road.startswith(ISO_PREFIX):
        return RoadSpec(road)
    classes = road[len(ISO_PREFIX):].upper()
    if len(classes) == 1 and classes in CLASSES:
        return RoadSpec(road, (classes,))
    if len(classes) == 3 and classes[1] == "-" and classes[0] in CLASSES and classes[2] in CLASSES \
            and classes[0] <= classes[2]:
        return RoadSpec(road, tuple(CLASSES[CLASSES.index(classes[0]):CLASSES.index(classes[2]) + 1]))
    raise ValueError(f"road = {road!r}: ISO 8608 classes must be a letter A-H or a range like B-D")


def iso8608_profile(road_class: str, seed: int, length: float) -> RoadProfile:
    """A synthesized ISO 8608 road of class ``road_class`` (A-H), ``length`` [m] long, from
    ``seed``: both tracks on the ``SYNTHESIS_*`` grid, width and harmonics."""
    x, left, right = iso8608.synthesize(length, SYNTHESIS_SPACING_M, iso8608.class_psd(road_class), seed=seed,
                                        track_width=SYNTHESIS_TRACK_WIDTH_M, harmonics=SYNTHESIS_HARMONICS)
    return RoadProfile(x, left, right, name=f"iso8608_{road_class}_{seed}")


def is_crg(path: str) -> bool:
    """Whether ``path`` names an OpenCRG file (by its suffix)."""
    return pathlib.Path(path).suffix.lower() == crg.SUFFIX


def front_track_m(vehicle) -> float:
    """The track width of ``vehicle``'s front wheels [m] (a vehicle model's
    ``wheel_positions``): where its wheels run on an OpenCRG surface."""
    positions = vehicle.wheel_positions()
    return float(positions["FL"][1] - positions["FR"][1])


BUS_TRACK_M = front_track_m(TRANSIT_BUS)
"""[m] the bus's front track (Table E-2's b_lf + b_rf): the tracks of a CRG road by default."""


def profile(path: str, *, elevation_unit: str = "m", distance_unit: str = "m",
            track_m: float = BUS_TRACK_M) -> RoadProfile:
    """The profile of a road file: an OpenCRG surface's tracks at +-``track_m`` / 2
    (``crg.tracks``), or a profile file in its units (``road_profile.load``)."""
    if is_crg(path):
        return crg.tracks(path, track_m)
    return load(path, elevation_unit=elevation_unit, distance_unit=distance_unit)


@lru_cache(maxsize=8)
def file_profile(path: str, track_m: float = BUS_TRACK_M) -> RoadProfile:
    """The profile of a road file (or ``"default"``) in metres, read once (``profile``);
    ValueError naming ``path`` if it is missing or unreadable."""
    try:
        return profile(path, track_m=track_m)
    except (OSError, ValueError) as e:
        raise ValueError(f"road = {path!r}: {e}; allowed: {ALLOWED}") from None


@dataclass(frozen=True)
class Road:
    """A road resolved for one run.

    Attributes:
      source: what is played: a profile (prepared for the rig by ``drive.prepare``) or a
        drive (checked against the rig's limits, played as it is).
      name: how results name it: the spec for a file road, the synthesized profile's or
        the drive's name otherwise.
      bundled: the bundled road in metres (the thesis's columns are shown beside it
        when ``whole``).
      whole: the whole road is played (False for a profile cut to the seconds played,
        ``drive.played_stretch``).
    """

    source: RoadProfile | Drive
    name: str
    bundled: bool = False
    whole: bool = True


def resolve(spec: RoadSpec, *, seed: int = 0, length_m: float | None = None, elevation_unit: str = "m",
            distance_unit: str = "m", channel_map=(), track_m: float = BUS_TRACK_M,
            posts: tuple[str, ...] = WHEELS) -> Road:
    """The ``Road`` of ``spec``: a synthesized road (one class) from ``seed``, ``length_m``
    long; a drive file read, its channels matched to the rig's ``posts`` by name or
    ``channel_map`` (``Drive.from_history``); a profile file read in its units, an OpenCRG surface at the
    tracks of a vehicle of front track ``track_m`` (``profile``)."""
    if spec.synthesized:
        if len(spec.iso_classes) != 1:
            raise ValueError(f"road = {spec.text!r}; allowed: one ISO 8608 class, 'iso8608:A' ... 'iso8608:H'")
        road = iso8608_profile(spec.iso_classes[0], seed, length_m)
        return Road(road, road.name)
    if spec.drive_file:
        if pathlib.Path(spec.text).is_dir():  # time_history.read would say it does not exist
            raise IsADirectoryError(f"drive file {spec.text} is a directory; allowed: an RPC III file")
        drive = Drive.from_history(time_history.read(spec.text), pathlib.Path(spec.text).stem, channel_map, posts)
        return Road(drive, drive.name)
    in_metres = elevation_unit == distance_unit == "m"
    return Road(profile(spec.text, elevation_unit=elevation_unit, distance_unit=distance_unit, track_m=track_m),
                spec.text, spec.bundled and in_metres)


def synthesized_road_length_m(vehicle, speed_mph: float, seconds: float) -> float:
    """The length [m] of a synthesized road for ``seconds`` driven at ``speed_mph`` under
    ``vehicle``: its wheelbase, the distance driven and 5 m more."""
    return vehicle.wheelbase + speed_mph * MPH * seconds + 5.0
