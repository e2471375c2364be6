"""Road profiles: two wheel tracks on a distance grid, loaders for CSV and ERD files, the
bundled default road, IRI per track and per segment, and smooth time signals for the
wheels at a speed.

Files (``load``): distances and elevations in a unit of ``UNITS``; a bad row is reported as
PATH:LINE; a profile that no road in metres could be (``check_plausible``: spacing,
altitude, slope, IRI; each bound's provenance beside it) is refused with the unit it
looks like. ``require_length`` refuses a profile shorter than what a run needs.

Time signals: each track is low-passed in space by a zero-phase 2nd-order Butterworth
(applied forward and backward, so 4th-order magnitude, no phase) at the wavenumber that a
vehicle at ``speed`` sees as ``cutoff_hz``, then represented by a quintic spline, whose
derivatives up to the third (what the NLC needs, Eq 4.37) are continuous, fitted window by
window on a long road (``windowed_spline``). d/dt = V d/dx.
"""

from __future__ import annotations

import codecs
import dataclasses
import pathlib
import re

import numpy as np
from scipy import signal

from roadsim.roads.iri import base_samples, iri, iri_segments
from roadsim.roads.windowed_spline import SPLINE_WINDOW, WindowedSpline

DATA_DIR = pathlib.Path(__file__).with_name("data")
DEFAULT_ROAD = DATA_DIR / "default_road.csv"
WHEELS = ("FL", "FR", "RR", "RL")
"""The bus's wheels in the thesis's order (Table 5-1): front-left, front-right, rear-right,
rear-left. Any vehicle model's ``wheels`` name its rig's posts (FL FR ML MR RL RR)."""
TRACK_OF_SIDE = {"L": 0, "R": 1}
"""The track a wheel runs on (0 left, 1 right), by the last letter of its name."""
MPH = 0.44704
"""m/s per mile per hour (exact: 1609.344 m / 3600 s)."""


class ProfileFormatError(ValueError):
    """A profile file that cannot be read, with the file and line in the message."""


@dataclasses.dataclass(frozen=True)
class RoadProfile:
    """Elevations [m] of the left and right wheel tracks at distances x [m] (uniform grid)."""

    x: np.ndarray
    left: np.ndarray
    right: np.ndarray
    name: str = "road"

    def __post_init__(self):
        x, l, r = (np.asarray(a, dtype=float) for a in (self.x, self.left, self.right))
        if not (x.ndim == 1 and x.shape == l.shape == r.shape and x.size >= 3):
            raise ValueError("x, left and right must be 1-D arrays of one length >= 3")
        if not (np.all(np.isfinite(x)) and np.all(np.isfinite(l)) and np.all(np.isfinite(r))):
            raise ValueError("profile values must be finite")
        dx = np.diff(x)
        if not (np.all(dx > 0) and np.allclose(dx, dx[0], rtol=1e-6, atol=1e-9)):
            raise ValueError("profile distances must increase on a uniform grid")
        object.__setattr__(self, "x", x)
        object.__setattr__(self, "left", l)
        object.__setattr__(self, "right", r)

    @property
    def spacing(self) -> float:
        return float(self.x[1] - self.x[0])

    @property
    def length(self) -> float:
        return float(self.x[-1] - self.x[0])

    def iri(self) -> tuple[float, float]:
        """(left, right) IRI [m/km] (ASTM E1926)."""
        return iri(self.left, self.spacing), iri(self.right, self.spacing)

    def iri_segments(self, segment_m: float) -> list[dict]:
        """IRI per segment of ``segment_m`` [m] from the first sample, the quarter car
        carried on through the segment ends (``iri.iri_segments``); distances [m] as the
        profile's."""
        start, end, left = iri_segments(self.left, self.spacing, segment_m)
        right = iri_segments(self.right, self.spacing, segment_m)[2]
        return [{"start_m": float(self.x[0] + a), "end_m": float(self.x[0] + b), "iri_left_m_per_km": float(l),
                 "iri_right_m_per_km": float(r)} for a, b, l, r in zip(start, end, left, right)]

    def to_csv(self, path) -> None:
        header = "distance_m,left_m,right_m"
        np.savetxt(path, np.column_stack([self.x, self.left, self.right]), delimiter=",",
                   header=header, comments="", fmt="%.6f")


UNITS = {"mm": 1e-3, "cm": 1e-2, "m": 1.0, "in": 0.0254, "ft": 0.3048}
"""Metres per unit of a profile file's distances and elevations (inch and foot exact)."""

# Plausibility of a profile in metres (``check_plausible``): each bound is one a road on
# Earth cannot break, so that a profile beyond it was read in the wrong unit.
MAX_ALTITUDE = 9000.0
"""|elevation| [m]: Mount Everest is 8849 m; the highest roads lie near 5800 m, the lowest
(Dead Sea shore) at -430 m."""
MAX_SLOPE = 1.0
"""99th percentile of |dz/dx| between samples: a 45 degree slope; the steepest streets
have grades near 0.35, and a rough road's local slopes are a few per cent (the measured
profile in shared/ has 0.02 at 0.25 m)."""
MAX_IRI = 25.0
"""m/km: the World Bank IRI scale ends near 24 m/km for rough unpaved roads (Sayers et al.
1986, World Bank Technical Paper 46)."""
IRI_SAMPLES = 100_000
"""The slope and IRI checks use the profile's first samples (2.5 km at 25 mm) to stay cheap."""
MAX_SPACING = 1.0
"""m: a coarser profile cannot describe the wheel-hop wavelengths (10 Hz at 35 mph is 1.6
m; two samples a wave need 0.8 m); profilers report every 25-300 mm."""
TYPICAL_IRI, TYPICAL_SPACING = 3.0, 0.1
"""m/km, m: a paved road's (the bundled 2.7, the measured one in shared/ 3.3 m/km) and a
profiler's; of the units that make a refused profile plausible, the one nearest these is
suggested first."""
DECIMAL_COMMA = re.compile(r"\d,\d")
"""A comma between digits in a ';'-separated line: a decimal comma (a spreadsheet's export
in many locales), refused with a hint rather than misread."""
JITTER = 0.01
"""Distances may sit off the uniform grid by this share of the spacing (rounding of the
printed digits); farther is a jittered profile, to be resampled first."""


def load(path, elevation_unit: str = "m", distance_unit: str = "m") -> RoadProfile:
    """Reads a profile: ``default``, an ERD file (.erd) or a CSV / whitespace table with
    columns distance, left elevation and optionally right elevation (a single track is used
    for both wheels), in ``distance_unit`` and ``elevation_unit`` (``UNITS``; an ERD file's
    XUNITS/YUNITS, where it states them, hold, and a unit other than m given must agree).

    Table: lines blank or starting with # are skipped; the first other line is a header
    when none of its fields is a number, data when all are, and an error otherwise; fields
    are separated by commas, semicolons or whitespace, as in the first data line (where
    a delimiter ends the first data line, as a spreadsheet exports ``0,1,``, it is dropped
    from the end of every line). A bad row (text, NaN, infinity, an empty field, a count
    of columns other than the first row's) is reported as PATH:LINE, as are distances that
    do not increase or sit off a uniform grid (more than ``JITTER`` of the spacing). The
    profile is then checked for plausibility in metres (``check_plausible``)."""
    for name, unit in (("elevation_unit", elevation_unit), ("distance_unit", distance_unit)):
        if unit not in UNITS:
            raise ValueError(f"{name} = {unit!r}; allowed: {', '.join(UNITS)}")
    if str(path) == "default":
        if (elevation_unit, distance_unit) != ("m", "m"):
            raise ValueError("the bundled road is in metres: elevation_unit and distance_unit must be 'm'")
        path = DEFAULT_ROAD
    path = pathlib.Path(path)
    if path.is_dir():
        raise IsADirectoryError(f"road profile {path} is a directory; allowed: a profile file")
    if not path.is_file():
        raise FileNotFoundError(f"road profile {path} does not exist")
    _require_text(path)
    if path.suffix.lower() == ".erd":
        profile = _load_erd(path, elevation_unit, distance_unit)
    else:
        profile = _load_table(path, UNITS[elevation_unit], UNITS[distance_unit])
    check_plausible(profile, path, elevation_unit, distance_unit)
    return profile


def check_plausible(profile: RoadProfile, source, elevation_unit: str = "m", distance_unit: str = "m") -> None:
    """Raises ProfileFormatError, suggesting a unit, unless ``profile`` (read from
    ``source`` in the units given) is a road in metres: spacing <= ``MAX_SPACING``,
    |elevation| <= ``MAX_ALTITUDE``, and over the first ``IRI_SAMPLES`` the 99th
    percentile of the sample slopes <= ``MAX_SLOPE`` and IRI <= ``MAX_IRI``."""
    spacing = profile.spacing
    if spacing > MAX_SPACING:
        raise ProfileFormatError(
            f"{source}: spacing {spacing:g} m (distances read in {distance_unit}) is implausible for a road "
            f"profile, allowed up to {MAX_SPACING:g} m"
            + _suggest("distance_unit", distance_unit, lambda f: spacing * f <= MAX_SPACING, spacing / TYPICAL_SPACING))
    n = min(profile.x.size, IRI_SAMPLES)
    altitude = max(np.abs(profile.left).max(), np.abs(profile.right).max())
    slope = max(np.percentile(np.abs(np.diff(z[:n])), 99) / spacing for z in (profile.left, profile.right))
    rough = max(iri(z[:n], spacing) for z in (profile.left, profile.right)) if n > base_samples(spacing) + 1 else 0.0

    def plausible(f):
        return altitude * f <= MAX_ALTITUDE and slope * f <= MAX_SLOPE and rough * f <= MAX_IRI

    for what, value, limit in (("|elevation|", altitude, MAX_ALTITUDE), ("99th-percentile slope", slope, MAX_SLOPE),
                               ("IRI [m/km]", rough, MAX_IRI)):
        if value > limit:
            raise ProfileFormatError(
                f"{source}: {what} {value:.4g} (elevations read in {elevation_unit}) is implausible for a road, "
                f"allowed up to {limit:g}" + _suggest("elevation_unit", elevation_unit, plausible, rough / TYPICAL_IRI))


def _suggest(name: str, unit: str, plausible, ratio: float) -> str:
    """'; in X or Y? pass NAME='X' (--NAME X)' for the units in which the profile would be
    ``plausible`` (a function of their factor to ``unit``), the one that brings ``ratio``
    (value / typical value) nearest 1 first."""
    fits = [u for u in UNITS if u != unit and plausible(UNITS[u] / UNITS[unit])]
    if not fits:
        return ""
    fits.sort(key=lambda u: abs(np.log(max(ratio * UNITS[u] / UNITS[unit], 1e-300))))
    option = name.replace("_", "-")
    return f"; in {' or '.join(fits)}? pass {name}={fits[0]!r} (--{option} {fits[0]})"


def require_length(profile: RoadProfile, needed_m: float, why: str) -> None:
    """Raises ValueError unless ``profile`` is at least ``needed_m`` [m] long; ``why``
    names what needs that length (e.g. 'the wheelbase 6.2 m and the 0.5 s settling skip at
    15.6 m/s')."""
    if profile.length < needed_m:
        raise ValueError(f"road {profile.name}: {profile.length:.3f} m long, shorter than the {needed_m:.3f} m "
                         f"that {why} needs")


def _require_text(path: pathlib.Path, chunk: int = 1 << 24) -> None:
    """Raises ProfileFormatError for a binary (a NUL byte) or non-UTF-8 file."""
    decoder = codecs.getincrementaldecoder("utf-8")()
    offset = 0
    with path.open("rb") as f:
        while block := f.read(chunk):
            if (nul := block.find(b"\0")) >= 0:
                raise ProfileFormatError(f"{path}: a binary file (NUL byte at offset {offset + nul}), "
                                         "not a text profile")
            try:
                decoder.decode(block)
            except UnicodeDecodeError as err:
                raise ProfileFormatError(f"{path}: not UTF-8 text (byte 0x{block[err.start]:02x} at offset "
                                         f"{offset + err.start})") from None
            offset += len(block)


def _numbers(fields: list[str]) -> list[float] | None:
    """The fields as numbers, or None where one is not a number."""
    try:
        return [float(f) for f in fields]
    except ValueError:
        return None


def _fields(line: str) -> list[str]:
    return line.split("#")[0].replace(",", " ").replace(";", " ").split()


def _first_data_line(path: pathlib.Path, start: int = 0) -> tuple[int, str | None, str]:
    """(lines before the first data line, the header line or None, the first data line)
    from line ``start`` on (0-based)."""
    header = None
    with path.open(encoding="utf-8") as f:
        for lineno, line in enumerate(f):
            if lineno < start or not _fields(line):
                continue
            fields = _fields(line)
            values = _numbers(fields)
            if values is not None:
                return lineno, header, line
            if header is not None or any(_numbers([v]) is not None for v in fields):
                raise ProfileFormatError(f"{path}:{lineno + 1}: not a number in {line.strip()!r} (a header line "
                                         "has no numeric field, a data line no text field)")
            header = line
    raise ProfileFormatError(f"{path}: no data rows")


def _read_rows(path: pathlib.Path, skip: int, first_line: str) -> np.ndarray:
    """The numbers of the data lines from line ``skip`` (0-based) on, one row a line, by
    ``np.loadtxt``; where it fails, the slow per-line parse names the bad line. A
    delimiter ending the first data line (a spreadsheet's export of ``0,1,``) is taken as
    one trailing empty field on every line and dropped."""
    if ";" in first_line and DECIMAL_COMMA.search(first_line.split("#")[0]):
        raise ProfileFormatError(f"{path}:{skip + 1}: decimal commas in {first_line.strip()!r}; allowed: decimal "
                                 "points (save the table with '.' as the decimal sign, or convert it, e.g. "
                                 "sed 's/,/./g' for a ';'-separated file)")
    delimiter = "," if "," in first_line else ";" if ";" in first_line else None
    trailing = delimiter is not None and first_line.split("#")[0].rstrip().endswith(delimiter)
    try:
        if not trailing:
            return np.loadtxt(path, delimiter=delimiter, skiprows=skip, ndmin=2, encoding="utf-8")
        with path.open(encoding="utf-8") as f:
            return np.loadtxt((line.split("#")[0].rstrip().removesuffix(delimiter) for line in f),
                              delimiter=delimiter, skiprows=skip, ndmin=2)
    except ValueError as err:
        columns = None
        for lineno, row in _data_lines(path, skip):
            values = _numbers(row)
            if values is None:
                raise ProfileFormatError(f"{path}:{lineno}: not a number in {' '.join(row)!r}") from None
            if columns is not None and len(values) != columns:
                raise ProfileFormatError(f"{path}:{lineno}: {len(values)} columns after {columns}") from None
            columns = len(values)
        with path.open(encoding="utf-8") as f:
            for lineno, line in enumerate(f, start=1):
                fields = line.split("#")[0].strip()
                fields = (fields.removesuffix(delimiter) if trailing else fields).split(delimiter)
                if lineno > skip and fields != [""] and "" in (v.strip() for v in fields):
                    raise ProfileFormatError(f"{path}:{lineno}: an empty field in {line.strip()!r}") from None
        raise ProfileFormatError(f"{path}: {err}") from None


def _data_lines(path: pathlib.Path, skip: int):
    """(line number, fields) of each data line from line ``skip`` (0-based) on."""
    with path.open(encoding="utf-8") as f:
        for lineno, line in enumerate(f, start=1):
            if lineno > skip and (fields := _fields(line)):
                yield lineno, fields


def _line_of_row(path: pathlib.Path, skip: int, row: int) -> int:
    for k, (lineno, _) in enumerate(_data_lines(path, skip)):
        if k == row:
            return lineno
    raise IndexError(row)


def _grid(path: pathlib.Path, skip: int, data: np.ndarray, x: np.ndarray | None = None) -> np.ndarray:
    """The uniform distances of ``data``'s rows (its first column, or ``x``), after
    finite values and distances that increase on a uniform grid are checked, a bad row
    named by its line."""
    bad = ~np.isfinite(data).all(axis=1)
    if bad.any():
        row = int(np.argmax(bad))
        raise ProfileFormatError(f"{path}:{_line_of_row(path, skip, row)}: {data[row].tolist()} is not finite")
    if x is None:
        x = data[:, 0]
    step = np.diff(x)
    if (step <= 0).any():
        row = int(np.argmax(step <= 0)) + 1
        kind = "repeats" if step[row - 1] == 0 else "decreases from"
        raise ProfileFormatError(f"{path}:{_line_of_row(path, skip, row)}: distance {x[row]:g} {kind} "
                                 f"{x[row - 1]:g}: distances must increase")
    typical = np.median(step)
    jump = np.abs(step - typical) > 2 * JITTER * typical  # each of a step's two ends may be JITTER off the grid
    if jump.any():  # a missing or extra row: named at its own line, not where the drift it causes shows
        row = int(np.argmax(jump)) + 1
        raise ProfileFormatError(f"{path}:{_line_of_row(path, skip, row)}: distance {x[row]:g} is {step[row - 1]:g} "
                                 f"after {x[row - 1]:g} where the rows are {typical:g} apart (a missing or extra "
                                 "row?): resample the profile to a uniform spacing")
    spacing = (x[-1] - x[0]) / (x.size - 1)
    grid = x[0] + np.arange(x.size) * spacing
    off = np.abs(x - grid) > JITTER * spacing
    if off.any():
        row = int(np.argmax(off))
        raise ProfileFormatError(f"{path}:{_line_of_row(path, skip, row)}: distance {x[row]:g} is "
                                 f"{x[row] - grid[row]:+.3g} off the uniform grid of {spacing:g} (more than "
                                 f"{JITTER:.0%} of the spacing): resample the profile to a uniform spacing")
    return grid


def _load_table(path: pathlib.Path, elevation_scale: float, distance_scale: float) -> RoadProfile:
    skip, _, first_line = _first_data_line(path)
    data = _read_rows(path, skip, first_line)
    if data.shape[1] not in (2, 3):
        raise ProfileFormatError(f"{path}:{skip + 1}: expected 2 or 3 columns (distance, left[, right]), "
                                 f"found {data.shape[1]}")
    if data.shape[0] < 3:
        raise ProfileFormatError(f"{path}: fewer than 3 data rows")
    x = _grid(path, skip, data) * distance_scale
    left = data[:, 1] * elevation_scale
    right = data[:, 2] * elevation_scale if data.shape[1] == 3 else left
    del data
    return RoadProfile(x, left, right, name=path.stem)


def _load_erd(path: pathlib.Path, elevation_unit: str, distance_unit: str) -> RoadProfile:
    """University of Michigan ERD: header keyword lines up to ENDHEADER (NCHAN, DX or
    DXORDT, XUNITS/YUNITS in m, mm, ft or in), then one row of channel values per sample."""
    header, end = {}, None
    with path.open(encoding="utf-8") as f:
        for lineno, line in enumerate(f):
            if line.strip().upper().startswith("ENDHEADER"):
                end = lineno
                break
            if lineno > 0 and "," in line:
                key, _, value = line.partition(",")
                header[key.strip().upper()] = value.strip()
    if end is None:
        raise ProfileFormatError(f"{path}: no ENDHEADER line (not an ERD file)")
    try:
        dx = float((header.get("DXORDT") or header["DX"]).split(",")[0])
    except (KeyError, ValueError):
        raise ProfileFormatError(f"{path}: header lacks a numeric DX (or DXORDT)") from None
    if not (np.isfinite(dx) and dx > 0):
        raise ProfileFormatError(f"{path}: DX = {dx!r} must be a finite spacing > 0")
    erd_units = {"M": "m", "MM": "mm", "FT": "ft", "FEET": "ft", "IN": "in"}
    units = []
    for key, given in (("YUNITS", elevation_unit), ("XUNITS", distance_unit)):
        stated = header.get(key, "").split(",")[0].strip().upper()
        if stated and stated not in erd_units:
            raise ProfileFormatError(f"{path}: {key} = {stated!r}; allowed: {', '.join(erd_units)}")
        if stated and given != "m" and erd_units[stated] != given:
            raise ProfileFormatError(f"{path}: {key} = {stated} disagrees with the unit given, {given!r}")
        units.append(UNITS[erd_units[stated]] if stated else UNITS[given])
    skip, _, first_line = _first_data_line(path, start=end + 1)
    data = _read_rows(path, skip, first_line)
    if data.shape[0] < 3:
        raise ProfileFormatError(f"{path}: need >= 3 data rows")
    x = _grid(path, skip, data, x=np.arange(data.shape[0]) * dx) * units[1]
    left = data[:, 0] * units[0]
    right = data[:, 1] * units[0] if data.shape[1] > 1 else left
    return RoadProfile(x, left, right, name=path.stem)


class WheelInputs:
    """Wheel-base elevations and their time derivatives for a vehicle driving ``profile``
    at ``speed`` [m/s]: each wheel of ``lags`` (wheel name -> its distance behind the front
    axle [m], a vehicle model's ``lags()``, in the order of its ``wheels``) runs on the
    left track if its name ends in L, on the right if in R, ``lags[wheel]`` behind the
    front axle. Each track's spline is fitted ``window`` samples at a time
    (``windowed_spline``; up to 26 km at 0.1 m one window, the whole spline), so that a
    long road's splines take bounded memory."""

    def __init__(self, profile: RoadProfile, speed: float, lags: dict[str, float],
                 cutoff_hz: float = 30.0, start: float | None = None, window: int = SPLINE_WINDOW):
        for name, v in (("speed", speed), ("cutoff_hz", cutoff_hz)):
            if not (np.isfinite(v) and v > 0):
                raise ValueError(f"{name} = {v!r} must be a finite number > 0")
        if not lags or any(w[-1:] not in TRACK_OF_SIDE or not (np.isfinite(d) and d >= 0) for w, d in lags.items()):
            raise ValueError(f"wheel lags {dict(lags)!r}; allowed: wheel names ending in L or R, distances >= 0 m")
        self.profile, self.speed, self.lags = profile, speed, dict(lags)
        self.wheels = tuple(lags)
        self.wheelbase = max(self.lags.values())  # [m] the last axle's lag behind the front one
        # the front axle starts one wheelbase into the road so that the rear has road too
        self.start = profile.x[0] + self.wheelbase if start is None else start
        n_cut = cutoff_hz / speed  # cycles/m
        nyquist = 0.5 / profile.spacing
        x, tracks = profile.x, []
        for z in (profile.left, profile.right):
            if n_cut < nyquist:
                sos = signal.butter(2, n_cut, fs=1.0 / profile.spacing, output="sos")
                z = signal.sosfiltfilt(sos, z)
            tracks.append(WindowedSpline(lambda a, b: x[a:b], lambda a, b, z=z: z[a:b], x.size,
                                         (x.size - 1) / profile.length, x[0], window))
        self._tracks = tracks

    @property
    def duration(self) -> float:
        """Time until the front axle leaves the profile [s]."""
        return (self.profile.x[-1] - self.start) / self.speed

    def __call__(self, t, derivatives: int = 4) -> np.ndarray:
        """Shape (derivatives, wheels in ``wheels`` order) + t.shape: z, z', z'', z''' [m,
        m/s, ...], the first ``derivatives`` of them (each computed alone: the same bits)."""
        t = np.asarray(t, dtype=float)
        out = np.empty((derivatives, len(self.wheels)) + t.shape)
        for w, (track, x) in enumerate(self._wheel_positions(t)):
            z = self._tracks[track](x, derivatives)
            for k in range(derivatives):
                out[k, w] = z[k] * self.speed**k
        return out

    def _wheel_positions(self, t: np.ndarray) -> list:
        """(track, distance [m]) of each wheel at times ``t``, in ``wheels`` order: one
        distance array per axle's lag, shared by its wheels."""
        front = self.start + self.speed * t
        at = {lag: front - lag if lag else front for lag in set(self.lags.values())}
        return [(TRACK_OF_SIDE[w[-1]], at[self.lags[w]]) for w in self.wheels]

    def bound(self, t, derivatives: int = 4) -> np.ndarray:
        """Upper bounds of |z|, |z'|, ... (as ``__call__``) at times ``t``: the track
        splines' bounds at the wheels' distances (``WindowedSpline.bound``: per knot span,
        de Boor's convex hull plus the evaluation's rounding), times speed^k."""
        t = np.asarray(t, dtype=float)
        out = np.empty((derivatives, len(self.wheels)) + t.shape)
        for w, (track, x) in enumerate(self._wheel_positions(t)):
            bound = self._tracks[track].bound(x, derivatives)
            for k in range(derivatives):
                out[k, w] = bound[k] * self.speed**k
        return out
