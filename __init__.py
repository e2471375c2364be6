"""roadsim: an electrohydraulic four-post road simulator in MuJoCo.

Subpackages: ``roadsim.hydraulics`` (the servo-actuator plugin, its NumPy reference and
accessor), ``roadsim.assets`` (MJCF mechanics and model builders), ``roadsim.controllers``,
``roadsim.envs`` (roads, the Ch. 5 evaluation, Gymnasium environments), ``roadsim.metrics``
(ISO 2631-1 weighted vibration, rainflow pseudo-damage), ``roadsim.train``,
``roadsim.benchmarks``.

Importing roadsim registers the Gymnasium environments ``roadsim/FourPost-v0`` and
``roadsim/SingleActuator-v0`` and the benchmark's tasks (``roadsim.envs.tasks``:
``roadsim/Track-v1`` ...; Gymnasium 1.x has no entry-point discovery). On Linux without a display (neither
``DISPLAY`` nor ``WAYLAND_DISPLAY``) it sets ``MUJOCO_GL=egl`` unless ``MUJOCO_GL`` is set,
so that ``rgb_array`` rendering works offscreen when roadsim is imported before mujoco.
"""

import os as _os
import sys as _sys

if _sys.platform.startswith("linux") and not (_os.environ.get("DISPLAY") or _os.environ.get("WAYLAND_DISPLAY")):
    _os.environ.setdefault("MUJOCO_GL", "egl")

from roadsim.assets.catalog import load_model
from roadsim.envs import tasks
from roadsim.hydraulics.plugin import PluginLoadError, load_plugin

__version__ = "0.1.0"


def _register_envs() -> None:
    import gymnasium

    for name, entry in (("FourPost-v0", "four_post"), ("SingleActuator-v0", "single_actuator")):
        env_id = f"roadsim/{name}"
        if env_id not in gymnasium.registry:
            cls = "FourPostEnv" if entry == "four_post" else "SingleActuatorEnv"
            gymnasium.register(id=env_id, entry_point=f"roadsim.envs.rig_env:{cls}",
                               vector_entry_point=f"roadsim.envs.vector:{entry}",
                               disable_env_checker=False)
    tasks.register()


_register_envs()

__all__ = ["load_model", "load_plugin", "PluginLoadError", "__version__"]
