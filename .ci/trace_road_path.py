"""trace_road_path.py: the modules that ``roadsim experiment road``'s settings pass through,
from ``Settings`` to its ``Result``: every call into a roadsim module (sys.setprofile)
while the settings are made and ``run`` runs 1 s of the bundled road, as calls between
modules. Prints the distinct modules, the climbs (a call from a module into one of a
higher layer, the layers of tests/test_layout.py: a callback) and the returns (a call into
a module that had been left), and the modules in the order first entered. Run with the installed roadsim's python."""

import sys

LAYERS = ("settings files plotting hydraulics metrics", "controllers", "assets setups", "roads", "runs", "envs",
          "train", "experiments benchmarks", "commands cli")
LEVEL = {part: level for level, parts in enumerate(LAYERS) for part in parts.split()}


def level(module: str) -> int:
    parts = module.split(".")
    return LEVEL.get(parts[1], len(LAYERS)) if len(parts) > 1 else len(LAYERS)


def main() -> int:
    from roadsim.experiments import road

    path, stack, left, counts, climbs = [], [], set(), {"climbs": 0, "returns": 0}, set()

    def profile(frame, event, arg):
        module = frame.f_globals.get("__name__", "")
        if not module.startswith("roadsim."):
            return
        if event == "call":
            caller = stack[-1] if stack else None
            if caller != module:
                if caller is not None and level(module) > level(caller):
                    counts["climbs"] += 1  # a lower layer calling a higher one (a callback)
                    climbs.add(f"{caller.removeprefix('roadsim.')} -> {module.removeprefix('roadsim.')}")
                if module in left and module not in stack:
                    counts["returns"] += 1  # a module entered again after it was left
                path.append(module)
            stack.append(module)
        elif event == "return" and stack:
            gone = stack.pop()
            if gone not in stack:
                left.add(gone)

    sys.setprofile(profile)
    settings = road.Settings(controller="nlc_valve", road_seconds=1.0)
    road.run(settings, progress=False)
    sys.setprofile(None)
    print(f"{len(set(path))} modules, {counts['climbs']} climbs, {counts['returns']} returns to a module left")
    print("climbs: " + "; ".join(sorted(climbs)))
    first = list(dict.fromkeys(path))
    print("entered first in this order: " + " -> ".join(m.removeprefix("roadsim.") for m in first))
    return 0


if __name__ == "__main__":
    sys.exit(main())
