"""Mechanics (MJCF) of roadsim's rigs and the models built from them.

MJCF files here hold mechanics only; the builders beside them add the hydraulics from
parameter records, so the plugin and the NumPy reference share one source of numbers.
"""

from __future__ import annotations

import os
import pathlib

import mujoco

ASSETS_DIR = pathlib.Path(__file__).parent


def asset_path(name: str) -> pathlib.Path:
    """Path of a bundled asset file."""
    return ASSETS_DIR / name


def bundled_models() -> dict:
    """Bundled model names and the rig descriptions they are built from."""
    from roadsim.assets.four_poster import FourPosterRig
    from roadsim.assets.single_actuator import SingleActuatorRig
    from roadsim.assets.vehicles import PASSENGER_CAR, TRANSIT_BUS, VehicleOnRoad

    return {
        # Ch. 5: the transit bus (Table E-2) on the four-post rig (Table E-1), at equilibrium
        # through the keyframe "equilibrium"
        "four_poster": FourPosterRig(),
        "four_poster_car": FourPosterRig(vehicle=PASSENGER_CAR),
        # the bus on the road: mocap tire bases follow a profile (Sec. 5.5)
        "transit_bus_on_road": VehicleOnRoad(TRANSIT_BUS),
        # Tables B-1/B-2, 11.12 kg, free piston (Ch. 3 open-loop runs)
        "single_actuator": SingleActuatorRig(),
        # Ch. 4: 12 kg piston against the 950 kN/m, 500 N s/m specimen (Sec. 4.2.1.2.2)
        "single_actuator_specimen": SingleActuatorRig(
            piston_mass=12.0, specimen_stiffness=950e3, specimen_damping=500.0),
    }


def load_model(name_or_path: str | os.PathLike) -> mujoco.MjModel:
    """Compiles a bundled model by name, or an MJCF file that uses roadsim's plugins.

    The plugin library is loaded first, so a file may use ``roadsim.servoactuator``.
    """
    from roadsim.hydraulics.plugin import load_plugin

    load_plugin()
    models = bundled_models()
    if str(name_or_path) in models:
        return models[str(name_or_path)].model()
    path = pathlib.Path(name_or_path)
    if path.suffix.lower() == ".xml" and path.is_file():
        return mujoco.MjModel.from_xml_path(str(path))
    raise ValueError(
        f"unknown model {str(name_or_path)!r}: give a bundled name "
        f"({', '.join(sorted(models))}) or the path of an existing MJCF .xml file")
