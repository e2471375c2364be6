"""Time-history files: RPC III against bytes laid out here by the published format (MTS's
header of 128-byte keyword/value entries in 512-byte records, data in channel groups),
our writer's files parsed here at the byte level, CSV, and bad files."""

import json
import struct

import numpy as np
import pytest

from roadsim import cli
from roadsim.roads import time_history as th


def _header(entries: list[tuple[str, str]]) -> bytes:
    """FORMAT, NUM_HEADER_BLOCKS, NUM_PARAMS, then ``entries``, in 512-byte records."""
    count = len(entries) + 3
    blocks = -(-count // 4)
    records = [("FORMAT", "BINARY"), ("NUM_HEADER_BLOCKS", str(blocks)), ("NUM_PARAMS", str(count))] + entries
    raw = b"".join(struct.pack("32s96s", k.encode(), v.encode()) for k, v in records)
    return raw + b"\0" * (blocks * 512 - len(raw))


def _parse(raw: bytes) -> tuple[dict, dict]:
    """The header entries and per channel the values of an RPC III file, by the format."""
    count = int(struct.unpack_from("96s", raw, 2 * 128 + 32)[0].rstrip(b"\0"))
    head = {}
    for k in range(count):
        key, value = struct.unpack_from("32s96s", raw, 128 * k)
        head[key.rstrip(b"\0").decode()] = value.rstrip(b"\0").decode()
    chans, group = int(head["CHANNELS"]), int(head["PTS_PER_GROUP"])
    points = int(head["FRAMES"]) * int(head["PTS_PER_FRAME"])
    code = "h" if head["DATA_TYPE"] == "SHORT_INTEGER" else "f"
    size = struct.calcsize(code)
    values = {c: [] for c in range(1, chans + 1)}
    offset = int(head["NUM_HEADER_BLOCKS"]) * 512
    while len(values[chans]) < points:
        for c in range(1, chans + 1):
            values[c] += struct.unpack_from(f"<{group}{code}", raw, offset)
            offset += group * size
    return head, {c: np.array(v[:points]) for c, v in values.items()}


@pytest.mark.parametrize("data_type", ["SHORT_INTEGER", "FLOATING_POINT"])
def test_reader_reads_bytes_laid_out_by_the_format(tmp_path, data_type):
    per_frame, per_group, frames, chans = 256, 512, 3, 3  # 2 groups, the second half padding
    rng = np.random.default_rng(0)
    codes = rng.integers(-32767, 32768, size=(frames * per_frame, chans))
    scales = (1e-5, 2.5e-3, 0.125)
    entries = [("FILE_TYPE", "TIME_HISTORY"), ("DATA_TYPE", data_type), ("DELTA_T", "2.0E-03"),
               ("CHANNELS", str(chans)), ("PTS_PER_FRAME", str(per_frame)), ("PTS_PER_GROUP", str(per_group)),
               ("FRAMES", str(frames)), ("HALF_FRAMES", "0")]
    for c in range(chans):
        entries += [(f"DESC.CHAN_{c + 1}", f"post {c + 1}"), (f"UNITS.CHAN_{c + 1}", "mm"),
                    (f"SCALE.CHAN_{c + 1}", repr(scales[c])), (f"LOWER_LIMIT.CHAN_{c + 1}", "-1"),
                    (f"UPPER_LIMIT.CHAN_{c + 1}", "1")]
    body = b""
    padded = np.vstack([codes, np.full((per_group * 2 - codes.shape[0], chans), 7777)])
    for g in range(2):
        for c in range(chans):
            block = padded[g * per_group:(g + 1) * per_group, c]
            body += struct.pack(f"<{per_group}h", *block) if data_type == "SHORT_INTEGER" else \
                struct.pack(f"<{per_group}f", *block)
    path = tmp_path / "measured.rsp"
    path.write_bytes(_header(entries) + body)
    history = th.read(path)
    assert history.rate_hz == pytest.approx(500.0) and history.names == ("post 1", "post 2", "post 3")
    assert history.units == ("mm",) * 3 and history.points == frames * per_frame
    expected = codes * np.array(scales) if data_type == "SHORT_INTEGER" else codes  # float32: scale unused
    np.testing.assert_array_equal(history.data, expected)


def test_written_rpc_file_parsed_by_the_format_channel_for_channel(tmp_path):
    t = np.arange(3001) / 1000.0
    data = np.column_stack([0.05 * np.sin(2 * np.pi * 1.3 * t), -0.02 + 0.001 * t, 1e4 * np.cos(t)])
    history = th.TimeHistory(data, 1000.0, ("FL", "FR", "load"), ("m", "m", "N"))
    for data_type in th.DATA_TYPES:
        path = tmp_path / f"{data_type}.drv"
        th.write(path, history, data_type=data_type)
        raw = path.read_bytes()
        head, values = _parse(raw)
        assert len(raw) % 512 == 0 and head["FORMAT"] == "BINARY_IEEE_LITTLE_END"
        assert float(head["DELTA_T"]) == 1e-3 and head["TIME_TYPE"] == "DRIVE"
        n = int(head["SAMPLES"])
        # whole groups, and FRAMES says so: 2 groups of 2 frames of 1024 points, nothing more on disk
        frames, per_group = int(head["FRAMES"]), int(head["PTS_PER_GROUP"])
        assert n == 3001 and frames == 4 and frames * 1024 % per_group == 0
        size = 2 if data_type == "SHORT_INTEGER" else 4
        assert len(raw) == int(head["NUM_HEADER_BLOCKS"]) * 512 + frames * 1024 * 3 * size
        for c in (1, 2, 3):
            assert (head[f"DESC.CHAN_{c}"], head[f"UNITS.CHAN_{c}"]) == (history.names[c - 1], history.units[c - 1])
            x = data[:, c - 1]
            if data_type == "SHORT_INTEGER":
                scale = float(head[f"SCALE.CHAN_{c}"])
                assert scale == np.abs(x).max() / 32767  # full scale -> +-32767
                assert np.abs(values[c]).max() == 32767
                assert np.abs(values[c][:n] * scale - x).max() <= scale / 2 * (1 + 1e-9)
            else:
                np.testing.assert_array_equal(values[c][:n], x.astype(np.float32))
            assert np.all(values[c][n:] == values[c][n - 1])  # padding holds the last value
        back = th.read(path)
        assert back.points == 3001 and back.names == history.names
        tol = np.abs(data).max(axis=0) / 65534 if data_type == "SHORT_INTEGER" else np.abs(data).max(axis=0) * 6e-8
        assert np.all(np.abs(back.data - data).max(axis=0) <= tol * (1 + 1e-9))


def test_csv_round_trip_and_drive_info(tmp_path, capsys):
    t = np.arange(2000) / 200.0
    history = th.TimeHistory(np.column_stack([0.01 * np.sin(2 * np.pi * t), 0.003 + 0 * t]), 200.0,
                             ("FL disp", "FR disp"), ("m", "m"))
    path = tmp_path / "drive.csv"
    th.write(path, history)
    assert path.read_text().splitlines()[0] == "time_s,FL disp [m],FR disp [m]"
    back = th.read(path)
    np.testing.assert_array_equal(back.data, history.data)
    assert back.names == history.names and back.rate_hz == pytest.approx(200.0, rel=1e-12)
    out = tmp_path / "info.json"
    assert cli.main(["drive", "info", str(path), "--json", str(out)]) == 0
    info = json.loads(out.read_text())
    assert info["points"] == 2000 and info["duration_s"] == pytest.approx(1999 / 200.0)
    sine = info["channels"][0]
    assert sine["rms"] == pytest.approx(0.01 / np.sqrt(2), rel=1e-12)  # whole periods: A / sqrt 2
    assert sine["max"] == pytest.approx(0.01, rel=1e-6) and info["channels"][1]["rms"] == pytest.approx(0.003)


@pytest.mark.parametrize("raw,match", [
    (b"\x00\xff" * 700, "not an RPC III file"),
    (_header([("FILE_TYPE", "TIME_HISTORY")]).replace(b"BINARY\0", b"ASCII\0\0"), "FORMAT = ASCII; allowed"),
    (_header([("FILE_TYPE", "TIME_HISTORY"), ("DATA_TYPE", "SHORT_INTEGER"), ("DELTA_T", "0.001"),
              ("CHANNELS", "1"), ("PTS_PER_FRAME", "256"), ("PTS_PER_GROUP", "256"), ("FRAMES", "2"),
              ("SCALE.CHAN_1", "1")]) + b"\0" * 512, "truncated"),
])
def test_bad_rpc_files_are_one_line_errors(tmp_path, capsys, raw, match):
    path = tmp_path / "bad.rsp"
    path.write_bytes(raw)
    with pytest.raises(th.TimeHistoryFormatError, match=match):
        th.read(path)
    assert cli.main(["drive", "info", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and match.split(";")[0] in err


def test_time_history_validation():
    with pytest.raises(ValueError, match="finite"):
        th.TimeHistory(np.array([[0.0], [np.inf]]), 100.0, ("a",), ("m",))
    with pytest.raises(ValueError, match="rate_hz"):
        th.TimeHistory(np.zeros((3, 1)), 0.0, ("a",), ("m",))
    with pytest.raises(ValueError, match="names"):
        th.TimeHistory(np.zeros((3, 2)), 10.0, ("a",), ("m", "m"))
    with pytest.raises(ValueError, match="suffix"):
        th.write("x.txt", th.TimeHistory(np.zeros((3, 1)), 10.0, ("a",), ("m",)))


def _patched(tmp_path, key: str, value: str, *more: tuple[str, str]):
    """A valid file by our writer with the value of header entry ``key`` (and of each
    further (key, value) of ``more``) replaced."""
    t = np.arange(3000) / 500.0
    raw = bytearray(th.rpc_bytes(th.TimeHistory(np.column_stack([np.sin(t), np.cos(t)]), 500.0,
                                                ("a", "b"), ("m", "m"))))
    for key, value in ((key, value), *more):
        for k in range(0, int(struct.unpack_from("96s", raw, 128 + 32)[0].rstrip(b"\0")) * 512, 128):
            if raw[k:k + 32].rstrip(b"\0").decode() == key:
                raw[k + 32:k + 128] = value.encode().ljust(96, b"\0")
                break
        else:
            raise AssertionError(key)
    path = tmp_path / "patched.rsp"
    path.write_bytes(bytes(raw))
    return path


@pytest.mark.parametrize("key,value", [
    ("NUM_HEADER_BLOCKS", "inf"), ("NUM_PARAMS", "1e400"), ("PTS_PER_GROUP", "0"), ("PTS_PER_GROUP", "-2048"),
    ("PTS_PER_GROUP", "1536"), ("CHANNELS", "1e15"), ("CHANNELS", "nan"), ("FRAMES", "2.5"),
    ("SAMPLES", "0"), ("SCALE.CHAN_1", "0"), ("SCALE.CHAN_2", "inf"),
])
def test_odd_rpc_header_values_are_one_line_errors_naming_the_keyword(tmp_path, capsys, key, value):
    path = _patched(tmp_path, key, value)
    with pytest.raises(th.TimeHistoryFormatError) as err:
        th.read(path)
    message = str(err.value)
    assert str(path) in message and (key in message or "truncated" in message)
    assert cli.main(["drive", "info", str(path)]) == 2
    assert capsys.readouterr().err.count("\n") == 1


def test_a_header_contradicting_itself_or_its_data_is_refused_naming_the_fields(tmp_path):
    # two channels written; a header saying one partition of 4 channels, or 1 channel whose
    # announced groups leave the second channel's data beyond them
    with pytest.raises(th.TimeHistoryFormatError, match=r"PART.NCHAN_1 = '4' contradicts CHANNELS = 2"):
        th.read(_patched(tmp_path, "PART.NCHAN_1", "4"))
    with pytest.raises(th.TimeHistoryFormatError, match=r"8192 bytes of data beyond the 4096 values .*CHANNELS = 1"):
        th.read(_patched(tmp_path, "CHANNELS", "1", ("PART.NCHAN_1", "1")))
    padded = tmp_path / "padded.rsp"  # zeros to a whole block, as some writers pad, are read
    padded.write_bytes(_patched(tmp_path, "OPERATION", "x").read_bytes() + bytes(300))
    assert th.read(padded).points == 3000
    padded.write_bytes(_patched(tmp_path, "OPERATION", "x").read_bytes() + b"\1" + bytes(299))
    with pytest.raises(th.TimeHistoryFormatError, match="300 bytes of data beyond"):
        th.read(padded)
    with pytest.raises(th.TimeHistoryFormatError, match=r"SCALE.CHAN_1 = '1e\+300' must be a number other than 0 "
                                                        r"of magnitude at most"):
        th.read(_patched(tmp_path, "SCALE.CHAN_1", "1e+300"))


def test_lower_case_keys_and_names_and_latin1_units_are_read_as_written(tmp_path):
    """Keywords and the format's names in any case; a unit in Latin-1 (nCode's m/s²) kept as
    written, as are the channel names (matching and conversion are roads.channels')."""
    raw = bytearray(_patched(tmp_path, "DATA_TYPE", "short_integer", ("UNITS.CHAN_1", "m/s²")).read_bytes())
    for k in range(0, 8 * 512, 128):  # every keyword lower case; the value written in Latin-1
        raw[k:k + 32] = raw[k:k + 32].lower()
        raw[k + 32:k + 128] = raw[k + 32:k + 128].replace("m/s²".encode(), "m/s²".encode("latin-1") + b"\0")
    path = tmp_path / "lower.rsp"
    path.write_bytes(bytes(raw))
    history = th.read(path)
    assert history.names == ("a", "b") and history.units == ("m/s²", "m") and history.points == 3000
    np.testing.assert_allclose(history.data[:, 1], np.cos(np.arange(3000) / 500.0), atol=1 / 65534)


def test_a_header_without_data_and_zero_padding_get_their_own_messages(tmp_path):
    whole = _patched(tmp_path, "OPERATION", "x").read_bytes()
    blocks = int(struct.unpack_from("96s", whole, 128 + 32)[0].rstrip(b"\0"))
    path = tmp_path / "header_only.rsp"
    path.write_bytes(whole[:blocks * 512])
    with pytest.raises(th.TimeHistoryFormatError, match=rf"no data after the header \({blocks} blocks of 512 bytes"):
        th.read(path)
    path.write_bytes(whole + bytes(4096))
    with pytest.raises(th.TimeHistoryFormatError, match=r"4096 bytes of zero padding after the 8192 values .*"
                                                        r"allowed: at most a block's \(511 bytes\)"):
        th.read(path)


@pytest.mark.parametrize("delta_t", ["1e300", "1e-300", "0.1"])
def test_a_drive_file_at_an_implausible_rate_is_refused_naming_delta_t(tmp_path, delta_t):
    from roadsim.roads.drive import Drive

    t = np.arange(3000) / 1000.0
    history = th.TimeHistory(np.column_stack([0.001 * np.sin(t)] * 4), 1000.0, ("FL", "FR", "RR", "RL"), ("m",) * 4)
    path = tmp_path / "drive.drv"
    th.write(path, history)
    raw = path.read_bytes().replace(f"{1e-3!r}".encode().ljust(96, b"\0"), delta_t.encode().ljust(96, b"\0"), 1)
    path.write_bytes(raw)
    with pytest.raises(ValueError, match=r"1 / DELTA_T\) = .*allowed: a finite number >= 300 and <= 1000000 \[Hz\]"):
        Drive.from_history(th.read(path))


def test_header_announcing_more_than_the_file_holds_is_refused_before_reading(tmp_path):
    # 2 channels x 3072 points (3 frames of 1024, 2 groups of 2048 -> 4096 points) int16 in the file;
    # 1e9 frames would be 4e12 values: refused by the file's size, not by a failed allocation
    with pytest.raises(th.TimeHistoryFormatError, match="FRAMES = '1000000000' must be an integer in 1..8192"):
        th.read(_patched(tmp_path, "FRAMES", "1000000000"))
    with pytest.raises(th.TimeHistoryFormatError, match="truncated: 8192 of the 12288 values"):
        th.read(_patched(tmp_path, "CHANNELS", "3", ("PART.NCHAN_1", "3")))
    head = tmp_path / "head.rsp"  # the first 1000 bytes: less than the header (8 blocks for 2 channels)
    head.write_bytes(_patched(tmp_path, "CHANNELS", "2").read_bytes()[:1000])
    with pytest.raises(th.TimeHistoryFormatError, match=r"NUM_HEADER_BLOCKS = '\d+' must be an integer in 1..1 "
                                                        r"\(the file's 1000 bytes hold 1 blocks of 512\)"):
        th.read(head)


@pytest.mark.parametrize("rows,match", [
    ("0,1\n0.01,nan\n0.02,3\n", ":3: '0.01,nan' is not finite"),
    ("0,1\n0.01,2\n0.02,3,4\n", ":4: 3 columns; the header has 2"),
    ("0,1\n\n0.01,x\n0.02,3\n", ":4: not a number in '0.01,x'"),
])
def test_bad_csv_rows_are_named_by_their_line(tmp_path, capsys, rows, match):
    path = tmp_path / "bad.csv"
    path.write_text("time_s,a [m]\n" + rows)
    with pytest.raises(th.TimeHistoryFormatError, match=f"bad.csv{match}"):
        th.read(path)
    assert cli.main(["drive", "info", str(path)]) == 2
    assert capsys.readouterr().err.count("\n") == 1


def test_a_semicolon_file_with_decimal_commas_is_named_with_a_hint(tmp_path):
    path = tmp_path / "european.csv"
    path.write_text("time_s;FL [m]\n0,000;0,001\n0,001;0,002\n", encoding="latin-1")
    with pytest.raises(th.TimeHistoryFormatError, match=r"european.csv:1: a ';'-separated header .* decimal points"):
        th.read(path)


@pytest.mark.parametrize("suffix", [".drv", ".csv"])
@pytest.mark.parametrize("data_type", th.DATA_TYPES)
def test_write_rows_block_by_block_is_write_of_the_whole_and_stored_rows_is_its_reading(tmp_path, monkeypatch,
                                                                                       suffix, data_type):
    """Streamed over blocks of 3 groups (7000 rows: two whole blocks and a padded third),
    the file has the bytes of ``write`` of the whole history, and ``stored_rows`` gives
    back what ``read`` of it gives, bit for bit."""
    data = np.random.default_rng(3).normal(size=(7000, 4))
    history = th.TimeHistory(data, 1000.0, ("FL", "FR", "RR", "RL"), ("m",) * 4)
    whole = tmp_path / f"whole{suffix}"
    th.write(whole, history, data_type=data_type)
    monkeypatch.setattr(th, "ROWS_PER_BLOCK", 3 * th.PTS_PER_GROUP)
    streamed = tmp_path / f"streamed{suffix}"
    th.write_rows(streamed, lambda a, b: data[a:b], 7000, 1000.0, history.names, history.units, data_type=data_type)
    assert streamed.read_bytes() == whole.read_bytes()
    read = th.read(whole)
    rows, rate = th.stored_rows(lambda a, b: data[a:b], 7000, 1000.0, suffix, data_type)
    assert rate == read.rate_hz
    assert np.array_equal(np.concatenate([rows(0, 2500), rows(2500, 7000)]), read.data)
