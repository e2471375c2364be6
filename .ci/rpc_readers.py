"""rpc_readers.py READERS_PYTHON [DIR]: RPC III files written by roadsim, of odd lengths, in
int16 and float32, read by two independent readers from PyPI, ``rpc3-file`` (module rpc3)
and ``rpc-reader`` (module rpc_reader), in their own venv (not roadsim dependencies):

    python3 -m venv /tmp/rpcvenv && /tmp/rpcvenv/bin/pip install rpc3-file rpc-reader numpy
    .venv/bin/python .ci/rpc_readers.py /tmp/rpcvenv/bin/python

Run with roadsim's python, it writes the files into DIR (default: a temporary folder),
then runs itself under READERS_PYTHON with --read, which imports no roadsim. Per reader and
file it prints the points returned and the largest difference from roadsim's own reading
of the file, over the signal and over any padding a reader returns (which must hold the
last sample: the drive's rest value); exits 1 if a reader fails or differs by more than
float32's rounding of the stored values."""

import json
import pathlib
import subprocess
import sys
import tempfile

import numpy as np

LENGTHS = (1, 1023, 1025, 2047, 2049, 3001, 6143)
"""Points per file: around one frame (1024) and one group (2048), and a long odd one."""
TOLERANCE = 1e-6
"""Largest difference allowed, relative to a channel's peak (float32's rounding of int16
codes times their scale is ~6e-8)."""


def write(folder: pathlib.Path) -> list[dict]:
    from roadsim.roads import time_history

    files = []
    for n in LENGTHS:
        t = np.arange(n) / 1000.0
        data = np.column_stack([0.01 * np.sin(2 * np.pi * 1.7 * t), 0.02 * np.cos(2 * np.pi * 0.3 * t) - 0.005,
                                0.003 * np.sin(2 * np.pi * 11.0 * t + 1.0), 1e-3 + 0.0 * t])
        history = time_history.TimeHistory(data, 1000.0, ("FL", "FR", "RR", "RL"), ("m",) * 4)
        for name, data_type in time_history.FORMATS.items():
            path = folder / f"n{n}_{name}.drv"
            time_history.write(path, history, data_type=data_type)
            stored = time_history.read(path).data
            np.save(path.with_suffix(".npy"), stored)
            files.append({"path": str(path), "points": n, "format": name})
    return files


def read(files: list[dict]) -> list[dict]:
    """Each file by each reader: points returned and the largest differences."""
    import rpc3
    from rpc_reader.rpc_reader import ReadRPC

    def by_rpc3(path):
        channels, _ = rpc3.read(path)
        return np.column_stack([np.asarray(c.data, dtype=float) for c in channels])

    def by_rpc_reader(path):
        reader = ReadRPC(path)
        reader.import_rpc_data_from_file()
        return np.asarray(reader.get_data(), dtype=float)

    out = []
    for f in files:
        expected = np.load(pathlib.Path(f["path"]).with_suffix(".npy"))
        peak = np.abs(expected).max()
        for reader, load in (("rpc3-file", by_rpc3), ("rpc-reader", by_rpc_reader)):
            row = {"file": pathlib.Path(f["path"]).name, "reader": reader}
            try:
                got = load(f["path"])
            except Exception as e:  # a reader's refusal is a result
                out.append({**row, "error": f"{type(e).__name__}: {e}"})
                continue
            n = min(len(got), len(expected))
            pad = got[len(expected):]
            row.update(points=len(got), signal_diff=float(np.abs(got[:n] - expected[:n]).max()),
                       padding_diff=float(np.abs(pad - expected[-1]).max()) if len(pad) else 0.0, peak=float(peak))
            out.append(row)
    return out


def main() -> int:
    if sys.argv[1:2] == ["--read"]:
        print(json.dumps(read(json.loads(pathlib.Path(sys.argv[2]).read_text()))))
        return 0
    readers_python = sys.argv[1]
    folder = pathlib.Path(sys.argv[2]) if len(sys.argv) > 2 else pathlib.Path(tempfile.mkdtemp())
    folder.mkdir(parents=True, exist_ok=True)
    listing = folder / "files.json"
    listing.write_text(json.dumps(write(folder)))
    rows = json.loads(subprocess.run([readers_python, __file__, "--read", str(listing)], check=True,
                                     capture_output=True, text=True).stdout.splitlines()[-1])
    bad = 0
    worst = {}
    for r in rows:
        if "error" in r:
            print(f"{r['reader']:10s} {r['file']:22s} REFUSED {r['error']}")
            bad += 1
            continue
        diff = max(r["signal_diff"], r["padding_diff"])
        worst[r["reader"]] = max(worst.get(r["reader"], 0.0), diff)
        ok = diff <= TOLERANCE * r["peak"]
        bad += not ok
        print(f"{r['reader']:10s} {r['file']:22s} {r['points']:6d} points, max diff signal {r['signal_diff']:.3g}, "
              f"padding {r['padding_diff']:.3g} m{'' if ok else '  DIFFERS'}")
    for reader, diff in worst.items():
        print(f"{reader}: max difference {diff:.3g} m over {len(LENGTHS)} lengths x 2 formats")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
