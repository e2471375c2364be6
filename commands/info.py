"""``roadsim info``: what is installed: versions, the plugin library, the bundled models,
environments and policies."""

from __future__ import annotations

import json
import sys
from dataclasses import dataclass

from roadsim.commands.protocol import Command
from roadsim.settings import option


@dataclass(frozen=True, kw_only=True)
class Settings:
    """The options of ``roadsim info``."""

    json: bool = option(False, "print JSON")


def run(settings: Settings) -> int:
    """Prints the versions and what is bundled, as a table or JSON; loading the plugin
    (a plugin built for another MuJoCo is bad input)."""
    import gymnasium
    import mujoco
    import numpy
    import scipy

    import roadsim
    from roadsim.assets.catalog import bundled_models
    from roadsim.hydraulics import plugin
    from roadsim.train import evaluation

    path = plugin.load_plugin()
    info = {
        "roadsim": roadsim.__version__,
        "python": sys.version.split()[0],
        "mujoco": mujoco.__version__,
        "plugin_built_for_mujoco": plugin.built_for_mujoco(),
        "numpy": numpy.__version__,
        "scipy": scipy.__version__,
        "plugins": list(plugin.PLUGINS),
        "plugin_library": str(path),
        "bundled_models": sorted(bundled_models()),
        "environments": sorted(k for k in gymnasium.registry if k.startswith("roadsim/")),
        "bundled_policies": ["bundled:" + p for p in evaluation.bundled()],
    }
    if settings.json:
        print(json.dumps(info, indent=2))
    else:
        for key, value in info.items():
            print(f"{key:24s} {', '.join(value) if isinstance(value, list) else value}")
    return 0


COMMAND = Command("versions, plugin library, bundled models and policies", Settings, run, ("roadsim info --json",))
