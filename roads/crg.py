"""OpenCRG road surfaces (ASAM OpenCRG ``.crg``) as the wheel tracks a vehicle runs on.

A CRG file is a grid of elevations z(u, v) along a reference line: u [m] along it, v [m]
across it, positive to the left. It is read with pycrg, Python bindings over ASAM's
reference C library, so the standard's own loader reads every data format (binary KRBI /
KDBI, text LRFI / LDFI), applies the file's modifiers, checks it and evaluates it. A
vehicle's left wheels run on the long section at v = +track / 2 and its right wheels on
v = -track / 2, each evaluated by the library (its interpolation across v) at the file's
own u increment: a ``road_profile.RoadProfile`` whose left and right tracks differ as the
surface does, so the rig gets the road's roll input. The profile holds the surface
relative to the reference line's elevation at the start (slope and banking included, as
the standard's evaluation gives them); the drive preparation removes the grade as it does
for any profile (``roads.drive``).
"""

from __future__ import annotations

import pathlib
from dataclasses import dataclass

import numpy as np

from roadsim.roads.road_profile import ProfileFormatError, RoadProfile

SUFFIX = ".crg"


@dataclass(frozen=True)
class Surface:
    """A CRG file's surface as the library evaluates it.

    Attributes:
      u: the cross sections' positions along the reference line [m], uniform.
      v: the long sections' lateral positions [m], positive to the left.
      elevation: absolute elevation at the grid nodes [m], (len(u), len(v)).
      name: the file's stem.
    """

    u: np.ndarray
    v: np.ndarray
    elevation: np.ndarray
    name: str

    @property
    def width(self) -> float:
        """From the rightmost long section to the leftmost [m]."""
        return float(self.v[-1] - self.v[0])


def _open(path):
    """pycrg's data set of ``path``; ProfileFormatError naming the file where the library
    refuses it (ImportError with the install command without pycrg)."""
    try:
        import pycrg
    except ImportError:  # a dependency: only a broken install lacks it
        raise ImportError("reading OpenCRG files needs pycrg: pip install pycrg") from None
    path = pathlib.Path(path)
    if path.is_dir():
        raise ProfileFormatError(f"OpenCRG file {path} is a directory; allowed: a .crg file")
    try:
        return pycrg.DataSet.open(str(path), check=True)
    except (pycrg.OpenCRGError, OSError) as e:
        first = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
        raise ProfileFormatError(f"{path}: not a readable OpenCRG file ({first})") from None


def surface(path) -> Surface:
    """The surface of the CRG file ``path`` (``DataSet.grid``: the values evaluation uses)."""
    with _open(path) as dataset:
        grid = dataset.grid()
        return Surface(np.array(grid.u, float), np.array(grid.v, float), np.array(grid.elevation, float),
                       pathlib.Path(path).stem)


def tracks(path, track_m: float) -> RoadProfile:
    """The left and right wheel tracks of a vehicle of track width ``track_m`` [m] on the
    CRG file ``path``: the library's elevations at v = +-track_m / 2 on the file's u grid,
    relative to the reference line's start elevation; ValueError naming the track where it
    lies beyond the surface's width."""
    with _open(path) as dataset:
        grid = dataset.grid()
        u, v = np.array(grid.u, float), np.array(grid.v, float)
        half = 0.5 * track_m
        if not (np.isfinite(half) and half > 0 and v[0] <= -half and half <= v[-1]):
            raise ValueError(f"track_m = {track_m!r}: the tracks at v = +-{half:g} m lie beyond {pathlib.Path(path)}'s "
                             f"long sections ({v[0]:g} to {v[-1]:g} m); allowed: a track width within them, > 0")
        contact = dataset.create_contact_point()
        left = np.asarray(contact.uv_to_z_many(u, np.full(u.size, half)), float)
        right = np.asarray(contact.uv_to_z_many(u, np.full(u.size, -half)), float)
        start = float(grid.ref_z[0])
    return RoadProfile(u - u[0], left - start, right - start, name=pathlib.Path(path).stem)
