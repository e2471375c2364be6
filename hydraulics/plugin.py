"""Finding and loading roadsim's native plugin library: ``roadsim.servoactuator`` (the
hydraulic actuator) and ``roadsim.suspension`` (tabulated spring-dampers between sites).

The library is compiled by ``pip install`` against the pinned mujoco wheel and
installed beside this file; nothing is compiled at import time. ``load_plugin()``
registers it with MuJoCo once per process and says why when it cannot.
"""

from __future__ import annotations

import functools
import pathlib

import mujoco

PLUGIN_NAME = "roadsim.servoactuator"
PLUGINS = ("roadsim.servoactuator", "roadsim.suspension")
"""Every plugin the library registers."""


class PluginLoadError(ImportError):
    """The plugin library is missing or was built for another MuJoCo: an install to mend
    (an ImportError, as Python's for an extension module it cannot load), not a run that
    failed."""


def library_path() -> pathlib.Path:
    """Path of the compiled plugin library inside the installed package."""
    try:
        from roadsim.hydraulics import _build_info
    except ImportError as err:
        raise PluginLoadError(
            f"roadsim's plugin build info is missing from {pathlib.Path(__file__).parent}: "
            "the package was not installed with `pip install` (which compiles the plugin)"
        ) from err
    return pathlib.Path(__file__).with_name(_build_info.LIBRARY)


def built_for_mujoco() -> str:
    """The MuJoCo version whose headers and library the plugin was compiled against."""
    from roadsim.hydraulics import _build_info

    return _build_info.MUJOCO_VERSION


@functools.cache
def load_plugin() -> pathlib.Path:
    """Registers the plugin with MuJoCo (idempotent) and returns the library path."""
    path = library_path()
    built = built_for_mujoco()
    if built != mujoco.__version__:
        raise PluginLoadError(
            f"{path} was built for MuJoCo {built}, but MuJoCo {mujoco.__version__} is "
            f"imported; reinstall roadsim (pip install --force-reinstall) or install "
            f"mujoco=={built}"
        )
    if not path.is_file():
        raise PluginLoadError(f"plugin library {path} does not exist; reinstall roadsim")
    try:
        mujoco.mj_loadPluginLibrary(str(path))
    except Exception as err:  # mujoco raises a bare Exception subclass with its message
        raise PluginLoadError(
            f"MuJoCo {mujoco.__version__} could not load {path}: {err}"
        ) from err
    return path
