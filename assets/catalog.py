"""The bundled vehicles, rig setups and models, by name: the one catalog of them.

``VEHICLES`` (the vehicle files of ``assets/vehicles/``, by name; ``vehicle`` resolves a
name or a file), ``SETUPS`` (each rig with its actuator, moving
mass, physics step and inner-loop gains, ``roadsim.setups``), ``bundled_models()`` (the
compiled models ``load_model`` and ``roadsim info`` name).
"""

from __future__ import annotations

import os
import pathlib

import mujoco

from roadsim.assets import ASSETS_DIR, rig_file, vehicle_file
from roadsim.assets.four_poster import FourPosterRig, PostRig
from roadsim.assets.single_actuator import SingleActuatorRig
from roadsim.assets.vehicles import PASSENGER_CAR, TRANSIT_BUS, VehicleOnRoad, from_file
from roadsim.settings import option
from roadsim.setups import ROAD_SIMULATOR, TEST_SYSTEM

VEHICLES = {path.stem: vehicle_file.load(path) for path in sorted((ASSETS_DIR / "vehicles").glob("*.toml"))}
"""The bundled vehicles by name (docs/vehicles.md): ``bus``, the thesis's transit bus
(Table E-2, the default); ``car``, a passenger car; ``truck3``, a three-axle truck."""
DEFAULT_VEHICLE = "bus"


def vehicle(name_or_path: str | os.PathLike) -> vehicle_file.Vehicle:
    """A bundled vehicle by name, or a vehicle file (.toml) by path."""
    if str(name_or_path) in VEHICLES:
        return VEHICLES[str(name_or_path)]
    path = pathlib.Path(name_or_path)
    if path.suffix.lower() == ".toml" and path.is_file():
        return vehicle_file.load(path)
    raise ValueError(f"unknown vehicle {str(name_or_path)!r}: give a bundled name ({', '.join(VEHICLES)}) "
                     "or the path of an existing vehicle file (.toml, docs/vehicles.md)")

def vehicle_option(default: str | None = DEFAULT_VEHICLE, what: str = "the vehicle on the rig and on the road"):
    """The vehicle of a run, an option of every command that builds a rig (``settings.option``):
    a bundled name or a vehicle file."""
    return option(default, f"{what}: a bundled one (roadsim vehicle list) or a vehicle file (.toml, "
                           "docs/vehicles.md); the rig has a post under each wheel", metavar="NAME|FILE")


def rig_option():
    """A rig file changing the setup's actuators and plates, an option of every command that
    builds a multi-post rig (``post_rig``)."""
    return option(None, "a rig file (.toml, docs/rig.md) changing the setup's actuators (Table E-1) and plates, for "
                        "every post or per post", metavar="FILE")


def post_rig(vehicle: str | os.PathLike = DEFAULT_VEHICLE, rig_file_path: str | os.PathLike | None = None) -> PostRig:
    """The rig of a run: a post under each wheel of ``vehicle`` (``vehicle_model``), the
    setup's actuators and plates changed by the rig file at ``rig_file_path`` if given
    (``rig_file.load``)."""
    rig = PostRig(vehicle=vehicle_model(vehicle))
    return rig if rig_file_path is None else rig_file.load(rig_file_path, rig)


def vehicle_model(name_or_path: str | os.PathLike):
    """The MuJoCo model (``vehicles.from_file``) of a vehicle, bundled or a file: what the
    rigs (a post under each wheel), road runs, replications and envs carry."""
    return from_file(vehicle(name_or_path))


SETUPS = {"four_post": ROAD_SIMULATOR, "single_actuator": TEST_SYSTEM}
"""The rigs by the name the envs take (``rig=``): the Ch. 5 four-poster and the Ch. 3-4
single actuator."""


def bundled_models() -> dict:
    """Bundled model names and the rig descriptions they are built from."""
    return {
        # Ch. 5: the transit bus (Table E-2) on the four-post rig (Table E-1), at equilibrium
        # through the keyframe "equilibrium"
        "four_poster": FourPosterRig(),
        "four_poster_car": FourPosterRig(vehicle=PASSENGER_CAR),
        # the three-axle truck on six posts, one under each wheel
        "six_poster_truck3": PostRig(vehicle=from_file(VEHICLES["truck3"])),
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
