"""Time histories as the trade stores them: MTS RPC III files (.rsp, .drv, .tim) and CSV.

A ``TimeHistory`` is a (samples, channels) array at one sample rate with a name and a unit
per channel: a rig drive (post displacements) or a measured response. ``read(path)`` and
``write(path, history)`` pick the format by the file's suffix.

**RPC III** (MTS Systems' time-history format; layout as MTS documents it, read from the
public readers of the format, e.g. openfedem's FiRPC3File and the rpc3-file package):

* The header is ``NUM_HEADER_BLOCKS`` records of 512 bytes, each four 128-byte entries of a
  32-byte keyword and a 96-byte value, NUL padded; read as Latin-1 (nCode writes units such
  as ``m/s²``), keywords and the values of the enumerated keywords (FORMAT, FILE_TYPE,
  DATA_TYPE) case-insensitively. The first three entries are
  ``FORMAT``, ``NUM_HEADER_BLOCKS`` and ``NUM_PARAMS`` (the number of entries in use); the
  rest in any order. Numbers are written as text.
* ``FILE_TYPE`` = TIME_HISTORY; ``DATA_TYPE`` = SHORT_INTEGER (int16, value = int16 *
  ``SCALE.CHAN_n``) or FLOATING_POINT (float32, taken as is); ``DELTA_T`` [s];
  ``CHANNELS``; ``PTS_PER_FRAME`` (a power of 2, 256-2048), ``PTS_PER_GROUP`` (a whole
  number of frames), ``FRAMES``; ``HALF_FRAMES``; per channel ``DESC.CHAN_n``,
  ``UNITS.CHAN_n``, ``SCALE.CHAN_n``, ``LOWER_LIMIT.CHAN_n``, ``UPPER_LIMIT.CHAN_n``,
  ``MAP.CHAN_n``.
* The data follow the header in groups: each group holds ``PTS_PER_GROUP`` points of
  channel 1, then of channel 2, ...; the file holds ``FRAMES * PTS_PER_FRAME`` points per
  channel, the last group padded on disk to its full size (nCode's files count only the
  signal's frames in FRAMES and still pad the group: read too). ``SAMPLES`` (written by
  rpc3-file and by us; readers that do not know it ignore it) gives the number of points
  that are data.

Our writer writes whole groups and says so: FRAMES is a multiple of the frames per group
(``PTS_PER_GROUP / PTS_PER_FRAME``), because a reader that takes FRAMES at its word
(rpc-reader) otherwise reads a partial last group and returns a corrupted last frame. The
padding holds the last sample (a drive's rest value, zero after a fade), so that a reader
that plays it drives the rig to no new position, and SAMPLES is the signal's length.

Read: FORMAT BINARY or BINARY_IEEE_LITTLE_END (little-endian IEEE), one partition and no
half frames; anything else is refused in one line, as is a header whose integers are not
whole numbers in range (``PTS_PER_GROUP`` a multiple of ``PTS_PER_FRAME`` >= 1), that
announces more values than the file holds (checked before any data are read), that no data
follow, that is followed by more than a block of zeros or by data beyond what it announces,
or whose ``SCALE.CHAN_n`` is 0 or not finite. A file is returned as written: its channel
names, units and values (``roads.channels`` matches them to posts or responses and converts
the units). Write: FORMAT BINARY_IEEE_LITTLE_END,
``PTS_PER_FRAME`` 1024, ``PTS_PER_GROUP`` 2048 (the defaults of MTS's programs as openfedem
writes them), and no DATE entry, so that the same history gives the same bytes.

SHORT_INTEGER's scale maps each channel's largest magnitude to +-32767
(``INT_FULL_SCALE``): scale = max|x| / 32767 and int16 = round(x / scale), so a value is
stored to within scale / 2 = max|x| / 65534 (about 15 ppm of full scale).

**CSV**: a header line ``time_s,name [unit],...``, then one row per sample; times must be
uniform, the rate is their reciprocal spacing. A bad row (a count of columns other than
the header's, text, NaN, infinity) is reported as PATH:LINE.
"""

from __future__ import annotations

import dataclasses
import math
import pathlib
import re
from collections.abc import Callable

import numpy as np

RPC_SUFFIXES = (".rsp", ".drv", ".tim")
"""RPC III time histories: response, drive, and a time history of either kind."""
SUFFIXES = RPC_SUFFIXES + (".csv",)
DATA_TYPES = ("SHORT_INTEGER", "FLOATING_POINT")

BLOCK, ENTRY, KEY = 512, 128, 32
"""RPC III header: 512-byte records of 128-byte entries, of which 32 bytes keyword."""
VALUE = ENTRY - KEY
LITTLE_ENDIAN_FORMATS = ("BINARY", "BINARY_IEEE_LITTLE_END")
INT_FULL_SCALE = 32767
"""int16 code of a channel's full scale (the largest magnitude in the history)."""
HEADER_INT_FULL_SCALE = 32768
"""The header's INT_FULL_SCALE: the format's standard, so that a reader that scales values
by INT_FULL_SCALE / 32768 (rpc-reader) reads them as code * SCALE, as the others do."""
MAX_SCALE = 1e100 / INT_FULL_SCALE
"""Largest int16 scale read [units per count]: full scale then stays below 1e100, so
squares and sums of squares (rms, PSDs, damage) stay finite."""
FORMATS = {"int16": "SHORT_INTEGER", "float32": "FLOATING_POINT"}
"""``--drive-format``: the RPC III DATA_TYPE of each name a command takes."""
PTS_PER_FRAME, PTS_PER_GROUP = 1024, 2048
"""Written frame and group sizes [points] (MTS defaults; PTS_PER_GROUP = 2 frames)."""
_CSV_COLUMN = re.compile(r"^(?P<name>.*?)\s*\[(?P<unit>[^\[\]]*)\]$")


class TimeHistoryFormatError(ValueError):
    """A time-history file that cannot be read or written, with the file in the message."""


@dataclasses.dataclass(frozen=True)
class TimeHistory:
    """``data`` [samples, channels] in each channel's ``units``, sampled at ``rate_hz``."""

    data: np.ndarray
    rate_hz: float
    names: tuple[str, ...]
    units: tuple[str, ...]

    def __post_init__(self):
        data = np.array(self.data, dtype=float)
        if data.ndim != 2 or data.shape[0] < 1 or data.shape[1] < 1:
            raise ValueError(f"data shape {data.shape} must be (samples >= 1, channels >= 1)")
        if not np.all(np.isfinite(data)):
            bad = np.argwhere(~np.isfinite(data))[0]
            raise ValueError(f"data[{bad[0]}, {bad[1]}] = {data[tuple(bad)]!r} must be finite")
        try:
            rate = float(self.rate_hz)
        except (TypeError, ValueError):
            rate = math.nan
        if not (math.isfinite(rate) and rate > 0):
            raise ValueError(f"rate_hz = {self.rate_hz!r} must be a finite number > 0")
        for field in ("names", "units"):
            value = tuple(getattr(self, field))
            if len(value) != data.shape[1] or not all(isinstance(v, str) for v in value):
                raise ValueError(f"{field} = {value!r} must be {data.shape[1]} strings, one per channel")
            object.__setattr__(self, field, value)
        data.flags.writeable = False
        object.__setattr__(self, "data", data)
        object.__setattr__(self, "rate_hz", rate)

    @property
    def points(self) -> int:
        return self.data.shape[0]

    @property
    def duration_s(self) -> float:
        """Time from the first sample to the last [s]."""
        return (self.points - 1) / self.rate_hz

    def summary(self) -> dict:
        """Rate, points, duration and per channel its unit, min, max and rms."""
        return {"rate_hz": self.rate_hz, "points": self.points, "duration_s": self.duration_s,
                "channels": [{"name": n, "unit": u, "min": float(c.min()), "max": float(c.max()),
                              "rms": float(np.sqrt(np.mean(c**2)))}
                             for n, u, c in zip(self.names, self.units, self.data.T)]}


def read(path) -> TimeHistory:
    """The time history in ``path`` (.rsp/.drv/.tim: RPC III; .csv)."""
    path = pathlib.Path(path)
    suffix = require_suffix(path)
    if not path.is_file():
        raise FileNotFoundError(f"time history {path} does not exist")
    return _read_csv(path) if suffix == ".csv" else _read_rpc(path)


def write(path, history: TimeHistory, *, data_type: str = "SHORT_INTEGER") -> None:
    """Writes ``history`` to ``path`` by its suffix; ``data_type`` (RPC III only):
    SHORT_INTEGER (int16 per-channel scales, within max|x| / 65534) or FLOATING_POINT."""
    write_rows(path, lambda a, b: history.data[a:b], history.points, history.rate_hz, history.names, history.units,
               data_type=data_type)


def write_rows(path, rows: Callable[[int, int], np.ndarray], points: int, rate_hz: float, names, units, *,
               data_type: str = "SHORT_INTEGER") -> None:
    """Writes the time history whose samples ``a`` to ``b`` (exclusive) are ``rows(a, b)``,
    (b - a, channels), as ``write`` does, ``ROWS_PER_BLOCK`` at a time: one pass for the
    channels' extremes (the header's limits and int16 scales), one for the data, so that
    memory does not grow with the history's length. The same bytes as ``write`` of all
    rows at once (tests/test_time_history.py)."""
    path = pathlib.Path(path)
    suffix = require_suffix(path)
    if data_type not in DATA_TYPES:
        raise ValueError(f"data_type = {data_type!r}; allowed: {', '.join(DATA_TYPES)}")
    names, units = tuple(names), tuple(units)
    if suffix == ".csv":
        for text in names + units:
            if any(c in text for c in ",[]\n"):
                raise ValueError(f"{path}: channel name or unit {text!r} must not hold , [ ] or a line break")
    blocks = _Blocks(rows, points)
    part = path.with_name(path.name + ".part")  # renamed when whole, so an interrupted write leaves no torn file
    try:
        with part.open("wb") as f:
            if suffix == ".csv":
                _write_csv(f, blocks, rate_hz, names, units)
            else:
                f.write(_rpc_header(blocks, rate_hz, names, units, data_type,
                                    "DRIVE" if suffix == ".drv" else "RESPONSE"))
                for block in _rpc_body(blocks, data_type):
                    f.write(block.tobytes())
        part.replace(path)
    finally:
        part.unlink(missing_ok=True)


class _Blocks:
    """A history's rows ``ROWS_PER_BLOCK`` at a time (``blocks(start)``, from row
    ``start``) and its channels' extremes (``low``, ``high``, ``peak``), found in one pass."""

    def __init__(self, rows: Callable[[int, int], np.ndarray], points: int):
        self.rows, self.points = rows, points
        extremes = [(b.min(axis=0), b.max(axis=0)) for b in self.blocks()]
        self.low = np.min([lo for lo, _ in extremes], axis=0)
        self.high = np.max([hi for _, hi in extremes], axis=0)
        self.peak = np.maximum(np.abs(self.low), np.abs(self.high))

    def blocks(self):
        for a in range(0, self.points, ROWS_PER_BLOCK):
            yield np.asarray(self.rows(a, min(self.points, a + ROWS_PER_BLOCK)), dtype=float)


ROWS_PER_BLOCK = 64 * PTS_PER_GROUP
"""Rows ``write_rows`` takes at a time (a whole number of RPC III groups: 131,072, 4 MB of
four float64 channels)."""


def stored_rows(rows: Callable[[int, int], np.ndarray], points: int, rate_hz: float, suffix: str,
                data_type: str = "SHORT_INTEGER") -> tuple[Callable[[int, int], np.ndarray], float]:
    """(its rows, its rate) as ``read`` returns them from a file ending in ``suffix`` that
    ``write_rows`` wrote with ``data_type`` from ``rows``, ``points`` and ``rate_hz``:
    int16 quantization at the channels' scales (found in one pass) or float32 rounding (RPC
    III; the rate from the DELTA_T written), the values as they are and the rate as the
    CSV's times give it back (%.17g round-trips). The same bits as writing and reading the
    file (tests/test_time_history.py), without the file or the whole history in memory."""
    if suffix == ".csv":
        return rows, 1.0 / (((points - 1) / rate_hz) / (points - 1))  # read's (t[-1] - t[0]) / (points - 1)
    if data_type == "SHORT_INTEGER":
        scales = int16_scales(_Blocks(rows, points).peak)
        return (lambda a, b: int16_codes(np.asarray(rows(a, b), dtype=float), scales) * scales), 1.0 / float(
            repr(1.0 / rate_hz))
    return (lambda a, b: np.asarray(rows(a, b), dtype=float).astype("<f4") * 1.0), 1.0 / float(repr(1.0 / rate_hz))


def require_suffix(path, name: str = "path") -> str:
    """The lower-case suffix of ``path`` if ``read``/``write`` take it, else a ValueError
    naming ``name`` (a parameter or option)."""
    suffix = pathlib.Path(path).suffix.lower()
    if suffix not in SUFFIXES:
        raise ValueError(f"{name} = {str(path)!r} (suffix {pathlib.Path(path).suffix!r}); allowed: a file ending in "
                         f"{', '.join(SUFFIXES)}")
    return suffix


# --- RPC III ---------------------------------------------------------------------------

def rpc_bytes(history: TimeHistory, data_type: str = "SHORT_INTEGER", time_type: str = "RESPONSE") -> bytes:
    """The RPC III file of ``history`` (module docstring), TIME_TYPE ``time_type``."""
    blocks = _Blocks(lambda a, b: history.data[a:b], history.points)
    return _rpc_header(blocks, history.rate_hz, history.names, history.units, data_type, time_type) + b"".join(
        block.tobytes() for block in _rpc_body(blocks, data_type))


def int16_scales(peak: np.ndarray) -> np.ndarray:
    """SHORT_INTEGER's scale per channel of largest magnitude ``peak`` (module docstring)."""
    return np.where(peak > 0, peak / INT_FULL_SCALE, 1.0)


def int16_codes(data: np.ndarray, scales: np.ndarray) -> np.ndarray:
    """The int16 codes of ``data`` (samples, channels) at ``scales``."""
    return np.clip(np.rint(data / scales), -INT_FULL_SCALE, INT_FULL_SCALE).astype("<i2")


def _rpc_header(blocks: _Blocks, rate_hz: float, names, units, data_type: str, time_type: str) -> bytes:
    n, channels = blocks.points, blocks.peak.size
    groups = -(-n // PTS_PER_GROUP)
    frames = groups * (PTS_PER_GROUP // PTS_PER_FRAME)  # whole groups (module docstring)
    scales = int16_scales(blocks.peak) if data_type == "SHORT_INTEGER" else np.ones(channels)
    entries = [("FORMAT", LITTLE_ENDIAN_FORMATS[1]), ("NUM_HEADER_BLOCKS", None), ("NUM_PARAMS", None),
               ("FILE_TYPE", "TIME_HISTORY"), ("TIME_TYPE", time_type), ("DATA_TYPE", data_type),
               ("DELTA_T", repr(1.0 / rate_hz)), ("CHANNELS", channels),
               ("PTS_PER_FRAME", PTS_PER_FRAME), ("PTS_PER_GROUP", PTS_PER_GROUP), ("FRAMES", frames),
               ("SAMPLES", n), ("HALF_FRAMES", 0), ("REPEATS", 1), ("BYPASS_FILTER", 0),
               ("INT_FULL_SCALE", HEADER_INT_FULL_SCALE), ("PARTITIONS", 1), ("PART.CHAN_1", 1),
               ("PART.NCHAN_1", channels), ("OPERATION", "roadsim")]
    for c, (name, unit) in enumerate(zip(names, units), start=1):
        entries += [(f"DESC.CHAN_{c}", name), (f"UNITS.CHAN_{c}", unit), (f"MAP.CHAN_{c}", c),
                    (f"SCALE.CHAN_{c}", repr(float(scales[c - 1]))),
                    (f"LOWER_LIMIT.CHAN_{c}", repr(float(blocks.low[c - 1]))),
                    (f"UPPER_LIMIT.CHAN_{c}", repr(float(blocks.high[c - 1])))]
    count = -(-len(entries) // (BLOCK // ENTRY))
    entries[1:3] = [("NUM_HEADER_BLOCKS", count), ("NUM_PARAMS", len(entries))]
    return b"".join(_entry(k, str(v)) for k, v in entries).ljust(count * BLOCK, b"\0")


def _rpc_body(blocks: _Blocks, data_type: str):
    """The data's bytes block by block: group g holds PTS_PER_GROUP points of channel 1,
    then of channel 2, ...; the last group padded with the last sample."""
    scales = int16_scales(blocks.peak)
    n = blocks.points
    for start, block in zip(range(0, n, ROWS_PER_BLOCK), blocks.blocks()):
        if start + ROWS_PER_BLOCK >= n:  # the last block: padded to whole groups
            block = np.pad(block, ((0, -(-block.shape[0] // PTS_PER_GROUP) * PTS_PER_GROUP - block.shape[0]),
                                   (0, 0)), mode="edge")
        codes = int16_codes(block, scales) if data_type == "SHORT_INTEGER" else block.astype("<f4")
        yield codes.reshape(-1, PTS_PER_GROUP, block.shape[1]).transpose(0, 2, 1)


def _entry(key: str, value: str) -> bytes:
    out = b""
    for what, text, size in (("keyword", key, KEY), ("value", value, VALUE)):
        try:
            raw = text.encode("latin-1")
        except UnicodeEncodeError:
            raw = b"\0" * size
        if len(raw) >= size or b"\0" in raw:
            raise ValueError(f"RPC III {what} {text!r}: must be Latin-1 of at most {size - 1} characters")
        out += raw.ljust(size, b"\0")
    return out


def _read_rpc(path: pathlib.Path) -> TimeHistory:
    size = path.stat().st_size
    with path.open("rb") as f:
        first = f.read(3 * ENTRY)
        params = _entries(first)
        if list(params)[:3] != ["FORMAT", "NUM_HEADER_BLOCKS", "NUM_PARAMS"]:
            raise TimeHistoryFormatError(f"{path}: not an RPC III file (the first entries are not FORMAT, "
                                         "NUM_HEADER_BLOCKS, NUM_PARAMS)")
        blocks = _int(params, "NUM_HEADER_BLOCKS", path, 1, max(size // BLOCK, 1),
                      f" (the file's {size} bytes hold {size // BLOCK} blocks of {BLOCK})")
        count = _int(params, "NUM_PARAMS", path, 3, blocks * BLOCK // ENTRY)
        params = _entries(first + f.read(count * ENTRY - len(first)))
        _require(params, path, FORMAT=LITTLE_ENDIAN_FORMATS, FILE_TYPE=("TIME_HISTORY",), DATA_TYPE=DATA_TYPES,
                 HALF_FRAMES=("0",), PARTITIONS=("1",))
        dtype = np.dtype("<i2" if params.get("DATA_TYPE", "SHORT_INTEGER") == "SHORT_INTEGER" else "<f4")
        # each bound below the file's size: a header cannot announce more values than the file holds
        values_in_file = (size - blocks * BLOCK) // dtype.itemsize
        if values_in_file == 0:
            raise TimeHistoryFormatError(f"{path}: no data after the header ({blocks} blocks of {BLOCK} bytes, "
                                         f"the file's {size} bytes)")
        channels = _int(params, "CHANNELS", path, 1, max(values_in_file, 1))
        for key, expected in (("PART.CHAN_1", 1), ("PART.NCHAN_1", channels)):  # the one partition holds all
            if key in params and _float(params, key, path) != expected:
                raise TimeHistoryFormatError(f"{path}: {key} = {params[key]!r} contradicts CHANNELS = {channels}; "
                                             f"allowed: {expected} (one partition of every channel)")
        per_frame = _int(params, "PTS_PER_FRAME", path, 1, max(values_in_file, 1))
        # a group is a whole number of frames (module docstring), so at least one
        per_group = _int(params, "PTS_PER_GROUP", path, per_frame, max(values_in_file, per_frame))
        if per_group % per_frame:
            raise TimeHistoryFormatError(f"{path}: PTS_PER_GROUP = {per_group} must be a whole number of frames "
                                         f"(a multiple of PTS_PER_FRAME = {per_frame})")
        frames = _int(params, "FRAMES", path, 1, max(values_in_file, 1))
        points = frames * per_frame
        samples = _int(params, "SAMPLES", path, 1, points) if "SAMPLES" in params else points
        dt = _float(params, "DELTA_T", path)
        if not (math.isfinite(dt) and dt > 0):
            raise TimeHistoryFormatError(f"{path}: DELTA_T = {dt!r} must be > 0")
        groups = -(-points // per_group)
        announced = groups * per_group * channels
        if announced > values_in_file:
            raise TimeHistoryFormatError(f"{path}: truncated: {values_in_file} of the {announced} values the header "
                                         f"announces (CHANNELS = {channels}, FRAMES = {frames}, PTS_PER_FRAME = "
                                         f"{per_frame}, PTS_PER_GROUP = {per_group})")
        beyond = size - blocks * BLOCK - announced * dtype.itemsize
        f.seek(blocks * BLOCK + announced * dtype.itemsize)
        zeros = not f.read(beyond).strip(b"\0")
        if beyond >= BLOCK or not zeros:  # a writer may pad to a whole block with zeros
            layout = (f"the {announced} values the header announces (CHANNELS = {channels}, FRAMES = {frames}, "
                      f"PTS_PER_FRAME = {per_frame}, PTS_PER_GROUP = {per_group})")
            raise TimeHistoryFormatError(
                f"{path}: {beyond} bytes of zero padding after {layout}; allowed: at most a block's ({BLOCK - 1} "
                "bytes)" if zeros else f"{path}: {beyond} bytes of data beyond {layout}; allowed: at most a "
                "block's zero padding")
        f.seek(blocks * BLOCK)
        raw = np.fromfile(f, dtype=dtype, count=announced)
    data = raw.reshape(groups, channels, per_group).transpose(0, 2, 1).reshape(-1, channels)[:samples]
    names, units = [], []
    scales = np.ones(channels)
    for c in range(1, channels + 1):
        names.append(params.get(f"DESC.CHAN_{c}", f"channel {c}").strip('"'))
        units.append(params.get(f"UNITS.CHAN_{c}", ""))
        if dtype.kind == "i":
            scales[c - 1] = _float(params, f"SCALE.CHAN_{c}", path)
            if not (math.isfinite(scales[c - 1]) and 0 < abs(scales[c - 1]) <= MAX_SCALE):
                raise TimeHistoryFormatError(f"{path}: SCALE.CHAN_{c} = {params[f'SCALE.CHAN_{c}']!r} must be a "
                                             f"number other than 0 of magnitude at most {MAX_SCALE:g} (engineering "
                                             "units per int16 count)")
    try:
        return TimeHistory(data * scales, 1.0 / dt, tuple(names), tuple(units))
    except ValueError as err:
        raise TimeHistoryFormatError(f"{path}: {err}") from None


_ENUMERATED = ("FORMAT", "FILE_TYPE", "DATA_TYPE", "TIME_TYPE")
"""Keywords whose values are names of the format, read case-insensitively (upper case)."""


def _entries(raw: bytes) -> dict[str, str]:
    """Keyword (upper case) -> value of the 128-byte header entries in ``raw``, Latin-1
    (empty keywords skipped; ``_ENUMERATED`` values upper case)."""
    out = {}
    for k in range(0, len(raw) - ENTRY + 1, ENTRY):
        key = raw[k:k + KEY].split(b"\0")[0].decode("latin-1").strip().upper()
        value = raw[k + KEY:k + ENTRY].split(b"\0")[0].decode("latin-1").strip()
        if key:
            out[key] = value.upper() if key in _ENUMERATED else value
    return out


def _require(params, path, **allowed) -> None:
    for key, values in allowed.items():
        if key in params and params[key] not in values:
            raise TimeHistoryFormatError(f"{path}: {key} = {params[key]}; allowed: {', '.join(values)}")


def _float(params, key, path) -> float:
    try:
        return float(params[key])
    except KeyError:
        raise TimeHistoryFormatError(f"{path}: header lacks {key}") from None
    except ValueError:
        raise TimeHistoryFormatError(f"{path}: {key} = {params[key]!r} is not a number") from None


def _int(params, key, path, low: int, high: int, why: str = "") -> int:
    """The header's integer ``key``, refused unless a whole number in ``low``..``high``
    (``why``: where the bound comes from)."""
    value = _float(params, key, path)
    if not (math.isfinite(value) and value.is_integer() and low <= value <= high):
        raise TimeHistoryFormatError(f"{path}: {key} = {params[key]!r} must be an integer in {low}..{high}{why}")
    return int(value)


# --- CSV -------------------------------------------------------------------------------

def _write_csv(f, blocks: _Blocks, rate_hz: float, names: tuple, units: tuple) -> None:
    f.write((",".join(["time_s"] + [f"{n} [{u}]" for n, u in zip(names, units)]) + "\n").encode("latin-1"))
    for start, block in zip(range(0, blocks.points, ROWS_PER_BLOCK), blocks.blocks()):
        t = np.arange(start, start + block.shape[0]) / rate_hz
        np.savetxt(f, np.column_stack([t, block]), delimiter=",", fmt="%.17g")


def _read_csv(path: pathlib.Path) -> TimeHistory:
    with path.open("rb") as f:
        line = f.readline()
    try:  # UTF-8, else Latin-1 (numpy's savetxt writes Latin-1: m/s² either way)
        header = line.decode("utf-8").strip().split(",")
    except UnicodeDecodeError:
        header = line.decode("latin-1").strip().split(",")
    if len(header) == 1 and ";" in header[0]:
        raise TimeHistoryFormatError(f"{path}:1: a ';'-separated header {header[0]!r} (with decimal commas?); "
                                     "allowed: comma-separated columns with decimal points, time_s,name [unit],...")
    if header[0].strip() != "time_s" or len(header) < 2:
        raise TimeHistoryFormatError(f"{path}:1: header {','.join(header)!r} must be time_s,name [unit],...")
    columns = [_CSV_COLUMN.match(h.strip()) for h in header[1:]]
    names = tuple(m["name"] if m else h.strip() for m, h in zip(columns, header[1:]))
    units = tuple(m["unit"] if m else "" for m in columns)
    try:
        table = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2, encoding="latin-1")
    except ValueError as err:
        for lineno, fields in _csv_rows(path):
            if len(fields) != len(header):
                raise TimeHistoryFormatError(f"{path}:{lineno}: {len(fields)} columns; the header has "
                                             f"{len(header)}") from None
            try:
                [float(v) for v in fields]
            except ValueError:
                raise TimeHistoryFormatError(f"{path}:{lineno}: not a number in {','.join(fields)!r}") from None
        raise TimeHistoryFormatError(f"{path}: {err}") from None
    if table.shape[1] != len(header) or table.shape[0] < 2:
        raise TimeHistoryFormatError(f"{path}: {table.shape[0]} rows of {table.shape[1]} columns; need >= 2 rows "
                                     f"of the header's {len(header)}")
    bad = ~np.isfinite(table).all(axis=1)
    if bad.any():
        lineno, fields = next(r for k, r in enumerate(_csv_rows(path)) if k == int(np.argmax(bad)))
        raise TimeHistoryFormatError(f"{path}:{lineno}: {','.join(fields)!r} is not finite")
    t = table[:, 0]
    dt = (t[-1] - t[0]) / (t.size - 1)
    if not (dt > 0 and np.allclose(np.diff(t), dt, rtol=1e-6, atol=1e-9)):
        line = 2 + 1 + int(np.argmax(~np.isclose(np.diff(t), dt, rtol=1e-6, atol=1e-9))) if dt > 0 else 2
        raise TimeHistoryFormatError(f"{path}:{line}: time_s must increase uniformly (mean step {dt!r} s)")
    try:
        return TimeHistory(table[:, 1:], 1.0 / dt, names, units)
    except ValueError as err:
        raise TimeHistoryFormatError(f"{path}: {err}") from None


def _csv_rows(path: pathlib.Path):
    """(line number, fields) of each data line (the lines after the header, blank ones
    skipped as ``np.loadtxt`` skips them)."""
    with path.open(encoding="ascii", errors="replace") as f:
        for lineno, line in enumerate(f, start=1):
            if lineno > 1 and line.strip():
                yield lineno, [v.strip() for v in line.strip().split(",")]
