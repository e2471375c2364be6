"""roadsim: an electrohydraulic four-post road simulator in MuJoCo.

Subpackages: ``roadsim.hydraulics`` (the servo-actuator plugin, its NumPy reference and
accessor), ``roadsim.assets`` (MJCF mechanics and model builders), ``roadsim.benchmarks``.
"""

from roadsim.assets import load_model
from roadsim.hydraulics.plugin import PluginLoadError, load_plugin

__version__ = "0.1.0"

__all__ = ["load_model", "load_plugin", "PluginLoadError", "__version__"]
