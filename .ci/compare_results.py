"""compare_results.py BASE CHANGE [--rtol R] [--new-keys]: every JSON file of BASE against CHANGE's
(both written by capture_experiments.sh): the same keys, the same strings and integers, and
floats equal to R relative (default 1e-12; 0 asks for bit identity). Wall-clock keys
(``wall``, ``realtime``, ``elapsed``, ``steps_per_s``, ``timing``) are skipped. Prints one line a file
and the first differences; exits 1 if any file differs. ``--new-keys``: a key only in
CHANGE (new information, as a new feature adds) is listed but is no difference; every
value both hold is still compared."""

import argparse
import json
import math
import pathlib
import sys

WALL_CLOCK = ("wall", "realtime", "elapsed", "steps_per_s", "timing")


def differences(a, b, rtol, path="", out=None, new=None):
    """The differences of ``a`` (BASE) and ``b`` (CHANGE) as (path, what); where ``new`` is a
    list, keys only in CHANGE go there instead."""
    out = [] if out is None else out
    if isinstance(a, dict) and isinstance(b, dict):
        for k in sorted(set(a) | set(b)):
            if k not in a and new is not None:
                new.append(f"{path}/{k}")
            elif k not in a or k not in b:
                out.append((f"{path}/{k}", "only in " + ("BASE" if k in a else "CHANGE")))
            elif not any(s in k for s in WALL_CLOCK):
                differences(a[k], b[k], rtol, f"{path}/{k}", out, new)
    elif isinstance(a, list) and isinstance(b, list) and len(a) == len(b):
        for i, (x, y) in enumerate(zip(a, b)):
            differences(x, y, rtol, f"{path}[{i}]", out, new)
    elif isinstance(a, float) and isinstance(b, float):
        if not (math.isnan(a) and math.isnan(b)):
            rel = abs(a - b) / max(abs(a), abs(b), 1e-300)
            if rel > rtol:
                out.append((path, f"{a!r} vs {b!r} (relative {rel:.2e})"))
    elif a != b or type(a) is not type(b):
        out.append((path, f"{a!r} vs {b!r}"))
    return out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("base", type=pathlib.Path)
    parser.add_argument("change", type=pathlib.Path)
    parser.add_argument("--rtol", type=float, default=1e-12)
    parser.add_argument("--new-keys", action="store_true", help="keys only in CHANGE are listed, not differences")
    args = parser.parse_args()
    failed = False
    for f in sorted(args.base.glob("*.json")):
        g = args.change / f.name
        if not g.exists():
            print(f"{f.name}: missing in {args.change}")
            failed = True
            continue
        new = [] if args.new_keys else None
        found = differences(json.loads(f.read_text()), json.loads(g.read_text()), args.rtol, new=new)
        failed |= bool(found)
        added = f", new keys: {', '.join(new[:6])}{' ...' if len(new) > 6 else ''}" if new else ""
        print(f"{f.name}: " + (f"equal (rtol {args.rtol:g}){added}" if not found else f"{len(found)} differences"))
        for where, what in found[:8]:
            print(f"    {where}: {what}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
