"""The plants of the Ch. 4 single-actuator runs: the test system (Tables B-1, B-2) with its
valve, lines and parameters varied as each experiment needs.

* ``plant(kind, mass)``: "ideal" (static valve, constant supply), "valve" (the 140 Hz,
  zeta 1.1 spool), "valve_lines" (spool and the full supply/return lines), Sec. 4.1.6.2.
* ``scaled_plant(...)``: the test system with the full lines and the 140 Hz valve, its
  friction, bulk modulus or valve flow gains scaled (Sec. 4.2, robustness runs).
* ``ideal_plant(...)``: the same scaled plant with a static valve and constant supply,
  the plant the controllers' model assumes (Eq 4.53-4.54's matched uncertainty).
"""

from __future__ import annotations

import dataclasses

from roadsim.assets.single_actuator import SingleActuatorRig
from roadsim.hydraulics.parameters import TEST_ACTUATOR, TEST_SYSTEM_LINES
from roadsim.settings import Range
from roadsim.setups import TEST_SYSTEM

PLANTS = ("ideal", "valve", "valve_lines")

CONTROL_RATE_RANGE_HZ = Range(1.0, TEST_SYSTEM.control_rate_hz)
"""[Hz] Control rates of the Ch. 4 runs: at most the physics rate (a controller samples
the plant once a step at the fastest)."""


def plant(kind: str, mass: float) -> SingleActuatorRig:
    """The test actuator as plant ``kind`` (``PLANTS``) with moving mass ``mass`` [kg]."""
    if kind not in PLANTS:
        raise ValueError(f"plant = {kind!r}; allowed: {', '.join(PLANTS)}")
    valve = dataclasses.replace(TEST_ACTUATOR.valve, model="static" if kind == "ideal" else "second_order")
    params = TEST_ACTUATOR.replace(valve=valve, lines=TEST_SYSTEM_LINES if kind == "valve_lines" else None)
    return SingleActuatorRig(params=params, piston_mass=mass)


def scaled_plant(valve_model: str = "second_order", friction_scale: float = 1.0, bulk_scale: float = 1.0,
                 kv_scale: float = 1.0, mass: float = TEST_SYSTEM.moving_mass, specimen=(0.0, 0.0)) -> SingleActuatorRig:
    """The test system (full lines, 140 Hz valve) with plant friction, beta_e and the valve
    flow gains K_v scaled, moving mass ``mass`` [kg] and specimen (K_L [N/m], B_L [N s/m])."""
    f = TEST_ACTUATOR.friction
    friction = dataclasses.replace(
        f, **{k: getattr(f, k) * friction_scale for k in
              ("viscous_up", "viscous_down", "coulomb_up", "coulomb_down", "static_up", "static_down")
              if getattr(f, k) is not None})
    valve = dataclasses.replace(TEST_ACTUATOR.valve, model=valve_model,
                                kv=tuple(k * kv_scale for k in TEST_ACTUATOR.valve.kv))
    params = TEST_ACTUATOR.replace(friction=friction, valve=valve, lines=TEST_SYSTEM_LINES,
                                   bulk_modulus=TEST_ACTUATOR.bulk_modulus * bulk_scale)
    return SingleActuatorRig(params=params, piston_mass=mass, specimen_stiffness=specimen[0],
                             specimen_damping=specimen[1])


def ideal_plant(**scales) -> SingleActuatorRig:
    """``scaled_plant(**scales)`` with a static valve and constant supply."""
    rig = scaled_plant(valve_model="static", **scales)
    return dataclasses.replace(rig, params=rig.params.replace(lines=None))
