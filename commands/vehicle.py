"""``roadsim vehicle list`` and ``roadsim vehicle info``: the bundled vehicles, and what a
vehicle file describes (``docs/vehicles.md``): its parameters, static wheel loads, design
heights and linear modes (``assets.vehicle_model.info``)."""

from __future__ import annotations

from dataclasses import dataclass

from roadsim.commands.protocol import Command, Group, json_option, write_json
from roadsim.settings import option

GROUP = Group("vehicles: the bundled ones and your own TOML files (docs/vehicles.md)",
              ("roadsim vehicle list", "roadsim vehicle info truck3"))


@dataclass(frozen=True, kw_only=True)
class ListSettings:
    """The options of ``roadsim vehicle list``."""

    json: str | None = json_option("the bundled vehicles")


def list_vehicles(settings: ListSettings) -> int:
    """Prints (and writes as JSON) each bundled vehicle: its file, axles and sprung mass."""
    from roadsim.assets import catalog

    rows = {name: {"file": v.source, "axles": [a.name for a in v.axles], "sprung_mass_kg": v.mass,
                   "wheelbase_m": v.wheelbase, "default": name == catalog.DEFAULT_VEHICLE}
            for name, v in catalog.VEHICLES.items()}
    for name, row in rows.items():
        print(f"{name:8s} {len(row['axles'])} axles, {row['sprung_mass_kg']:8.0f} kg sprung, wheelbase "
              f"{row['wheelbase_m']:.3f} m{' (default)' if row['default'] else ''}  {row['file']}")
    write_json(rows, settings.json)
    return 0


LIST = Command("the bundled vehicles (their files are the templates of your own)", ListSettings, list_vehicles,
               ("roadsim vehicle list",))


@dataclass(frozen=True, kw_only=True)
class InfoSettings:
    """The options of ``roadsim vehicle info``."""

    vehicle: str = option(help="a bundled vehicle's name (roadsim vehicle list) or a vehicle file (.toml)",
                          positional=True, metavar="NAME|FILE")
    json: str | None = json_option("the parameters, loads, heights and modes")


def info(settings: InfoSettings) -> int:
    """Prints (and writes as JSON) the vehicle's parameters, static wheel loads [N], design
    heights [m] and linear modes on fixed ground."""
    from roadsim.assets import catalog, vehicle_model

    vehicle = catalog.vehicle(settings.vehicle)
    print(vehicle_model.info_text(vehicle))
    write_json(vehicle_model.info(vehicle), settings.json)
    return 0


INFO = Command("a vehicle's parameters, static wheel loads, design heights and linear modes (frequency, damping "
               "ratio) on fixed ground", InfoSettings, info,
               ("roadsim vehicle info bus", "roadsim vehicle info my_van.toml --json out/van.json"))
