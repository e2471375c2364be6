"""Servo-actuator parameters (SI) and the thesis's parameter sets.

Tables B-1 and B-2 give the Ch. 3-4 test actuator, Table E-1 and Sec. 5.1 the
road-simulator actuator. Values the thesis does not give are named defaults with
their provenance in the comment beside them ("assumed", or the number they were
calibrated to). ``ServoActuatorParams.plugin_config()`` turns a parameter set into
the MJCF config attributes of the ``roadsim.servoactuator`` plugin, so the plugin
and the NumPy reference always run on the same numbers; ``with_attributes`` changes a
parameter set by those names (``attribute_fields``: each name's fields).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

from roadsim.hydraulics import schema
from roadsim.hydraulics import units as u
from roadsim.hydraulics.accumulator import Accumulator
from roadsim.hydraulics.supply_lines import HydraulicSupply, LineSide
from roadsim.hydraulics.transmission_line import LineSection


@dataclass(frozen=True)
class ServovalveParams:
    """Four-way servovalve (Eq 3.39-3.44).

    Attributes:
      gain: G_v, spool travel per current [m/A] (Eq 3.44, Table E-1 in cm/mA).
      kv: K_v,1..4, orifice coefficients [m^2/(s sqrt(Pa))] (Eq 3.42-3.43); orifice 1
        feeds the bottom chamber from supply, 2 drains it to return, 3 drains the top
        chamber, 4 feeds it.
      lap: u_1..4 [m], negative for overlap, positive for underlap (Eq 3.39-3.40).
      model: "second_order" (Eq 3.44) or "static" (x_v = G_v i, "valve dynamics neglected").
      frequency: omega_n,v / 2 pi [Hz]; damping: zeta_v [-].
      current_max: saturation +-i_max [A]; current_offset: null offset i_voff [A] (Eq 4.1).
      transition_pressure: half-width of the laminar region of the orifice law [Pa].
      travel: x_v,max, the spool's stops at +-travel [m]; None: G_v i_max.
    """

    gain: float
    kv: tuple[float, float, float, float]
    current_max: float
    model: str = "second_order"
    frequency: float = 0.0
    damping: float = 0.0
    lap: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)
    current_offset: float = 0.0
    transition_pressure: float = 1e4
    travel: float | None = None

    @property
    def cv(self) -> tuple[float, ...]:
        """C_v,i = G_v K_v,i [m^3/(s A sqrt(Pa))], the current-referenced coefficients (Eq 4.4)."""
        return tuple(self.gain * k for k in self.kv)


@dataclass(frozen=True)
class FrictionParams:
    """Piston friction of Eq 3.48 (``_up``: v > 0, ``_down``: v < 0) and smoothing gamma (Eq 4.47).

    ``model``: the plant's law. "stiction": Eq 3.48 exact; the joint's ``frictionloss``
    (F_s+ + F_s-)/2 holds the piston still (``hydraulics.friction.STICTION_SOLREF``), the
    plugin applies the rest. "smooth": Eq 3.48 with the smoothing of Eq 4.47-4.48, the law
    the controllers estimate with (``smoothing``) and the SciPy reference integrates."""

    viscous_up: float = 0.0  # F_v+ [N s/m]
    viscous_down: float = 0.0  # F_v- [N s/m]
    coulomb_up: float = 0.0  # F_c+ [N]
    coulomb_down: float = 0.0  # F_c- [N]
    static_up: float | None = None  # F_s+ [N]; None: equal to F_c+ (no Stribeck peak)
    static_down: float | None = None  # F_s- [N]; None: equal to F_c-
    stribeck_velocity_up: float = 0.0  # C_s+ [m/s]
    stribeck_velocity_down: float = 0.0  # C_s- [m/s]
    smoothing: float = 300.0  # gamma [s/m]; 0 keeps the exact sign function
    model: str = "stiction"  # the plant's law: "stiction" or "smooth"


@dataclass(frozen=True)
class ServoActuatorParams:
    """Double-ended actuator with its close-coupled servovalve (Sec. 3.3).

    Attributes:
      area_bottom, area_top: A_b, A_t [m^2].
      volume_bottom, volume_top: V_b, V_t at x_p = 0, lines to the valve included [m^3].
      bulk_modulus: beta_e [Pa].
      leakage_internal: C_L [m^3/(s Pa)] (Eq 3.38); leakage_external_*: to tank, same unit.
      supply_pressure, return_pressure: p_S, p_R [Pa].
      stroke: full stroke [m]; x_p = 0 is mid-stroke.
      endstop_stiffness [N/m], endstop_damping [N s/m]: cushions beyond +-stroke/2.
      pressure_floor: lowest chamber pressure [Pa] (cavitation; pressures are absolute).
      initial_load_pressure: p_L at reset [Pa] (chamber pressures by Eq 4.19-4.20).
      substeps: implicit pressure sub-steps per MuJoCo step.
      pressure_scheme: the chamber-pressure step, "rosenbrock" (the two-stage L-stable ROS2)
        or "richardson" (backward Euler over h and twice h/2, extrapolated); both second
        order and L-stable (``hydraulics/plugin/pressure_step.h``). "auto": Richardson
        without lines (the thesis NLC's limit-cycle statistics, which ROS2 moves by up to
        7.5 %), Rosenbrock with them (the lined step 1.2x faster; docs/plugin.md, Numerics).
      reset_spool: the spool at reset: "closed" (zero current) or "leakage_balance" (the
        opening that feeds the piston's leakage at initial_load_pressure, Eq 4.19-4.20; the
        current it takes is the plugin state ``rest_current``).
      lines: supply and return lines with accumulators (``HydraulicSupply``); None keeps
        p_S and p_R constant at the valve. With lines, the pump and tank pressures are the
        lines' source pressures and supply_pressure/return_pressure stay the controllers'
        nominal values.
    """

    area_bottom: float
    area_top: float
    volume_bottom: float
    volume_top: float
    bulk_modulus: float
    leakage_internal: float
    supply_pressure: float
    return_pressure: float
    stroke: float
    valve: ServovalveParams
    friction: FrictionParams = field(default_factory=FrictionParams)
    leakage_external_bottom: float = 0.0
    leakage_external_top: float = 0.0
    endstop_stiffness: float = 1e8
    endstop_damping: float = 2e4
    pressure_floor: float = 0.0
    initial_load_pressure: float = 0.0
    substeps: int = 1
    pressure_scheme: str = "auto"
    reset_spool: str = "closed"
    lines: HydraulicSupply | None = None

    def replace(self, **changes) -> "ServoActuatorParams":
        """A copy with fields changed (``valve=``/``friction=`` take whole sub-records)."""
        return dataclasses.replace(self, **changes)

    def plugin_config(self) -> dict[str, str]:
        """The MJCF config attributes of ``roadsim.servoactuator`` for these parameters.

        Attribute names are the field paths (``attribute_fields``); a field that is None (a
        default the plugin derives, e.g. F_s = F_c) is left out; every key is checked
        against the plugin's table."""
        values = {}
        for name, paths in attribute_fields(self).items():
            found = {_field(self, p) for p in paths}
            if len(found) != 1:  # only the oil is one attribute of several fields
                raise ValueError("all line sections must carry the same oil (density, viscosity)")
            value = found.pop()
            if value is not None:
                values[name] = value
        if self.valve.model != "second_order":  # a static valve has no spool dynamics
            del values["valve_frequency"], values["valve_damping"]
        return schema.config(schema.SERVOACTUATOR_ATTRIBUTES, values)

    def with_attributes(self, values: dict) -> "ServoActuatorParams":
        """A copy with plugin attributes changed by their names (``attribute_fields``:
        ``valve_kv1``, ``supply1_length``, ...); ValueError naming an attribute these
        parameters do not have (the lines' without lines)."""
        fields = attribute_fields(self)
        unknown = sorted(set(values) - set(fields))
        if unknown:
            raise ValueError(f"{unknown} are not attributes of these parameters; allowed: {', '.join(fields)}")
        params = self
        for name, value in values.items():
            for path in fields[name]:
                params = _replaced(params, path, value)
        return params


def attribute_fields(params: ServoActuatorParams) -> dict[str, tuple[tuple, ...]]:
    """The plugin attributes of ``params`` by name, each with the paths of the fields it is
    (field names, tuple indices): a field of ``ServoActuatorParams`` by its name, one of
    ``valve``/``friction`` with that prefix (tuples numbered from 1: ``valve_kv1``), the lines
    by ``_line_fields`` (none without lines); in the plugin config's order."""
    return _fields(params, "", ())


def _fields(record, prefix: str, path: tuple) -> dict[str, tuple[tuple, ...]]:
    """``record``'s fields as ``{prefix + name: (path,)}``, nested records with their name as
    prefix."""
    found = {}
    for fld in dataclasses.fields(record):
        value, at = getattr(record, fld.name), path + (fld.name,)
        if isinstance(value, HydraulicSupply) or fld.name == "lines":
            found.update(_line_fields(value, at) if value is not None else {})
        elif dataclasses.is_dataclass(value):
            found.update(_fields(value, f"{prefix}{fld.name}_", at))
        elif isinstance(value, tuple):
            found.update({f"{prefix}{fld.name}{k + 1}": (at + (k,),) for k in range(len(value))})
        else:
            found[prefix + fld.name] = (at,)
    return found


def _line_fields(lines: HydraulicSupply, path: tuple) -> dict[str, tuple[tuple, ...]]:
    """The lines' attributes: ``lines_`` + the options, ``oil_`` + the oil shared by every
    section (one attribute of every section's field), and per side (``supply``, ``return``)
    the hose sections numbered (``supply1_``), the accumulator line, the accumulator and the
    side's own fields by their names."""
    sections = ("section_1", "section_2") if lines.layout == "full" else ("section_1",)
    sides = {fld.name.rstrip("_"): fld.name for fld in dataclasses.fields(lines)
             if isinstance(getattr(lines, fld.name), LineSide)}
    found = {f"lines_{fld.name}": (path + (fld.name,),) for fld in dataclasses.fields(lines)
             if fld.name not in sides.values()}
    oil = ("density", "viscosity")
    for f in oil:
        found[f"oil_{f}"] = tuple(path + (side, sec, f) for side in sides.values()
                                  for sec in sections + ("accumulator_line",))
    for name, side_field in sides.items():
        side, at = getattr(lines, side_field), path + (side_field,)
        for fld in dataclasses.fields(side):
            value = getattr(side, fld.name)
            if isinstance(value, LineSection):
                if fld.name.startswith("section_") and fld.name not in sections:
                    continue
                label = name + fld.name.removeprefix("section_") if fld.name.startswith("section_") \
                    else f"{name}_{fld.name}"
                found.update({f"{label}_{f.name}": (at + (fld.name, f.name),)
                              for f in dataclasses.fields(value) if f.name not in oil
                              and not (fld.name == "accumulator_line" and f.name == "bulk_modulus")})
            elif isinstance(value, Accumulator):
                found.update(_fields(value, f"{name}_{fld.name}_", at + (fld.name,)))
            else:
                found[f"{name}_{fld.name}"] = (at + (fld.name,),)
    return found


def _field(record, path: tuple):
    """The value at ``path`` (field names, tuple indices) of ``record``."""
    for step in path:
        record = record[step] if isinstance(step, int) else getattr(record, step)
    return record


def _replaced(record, path: tuple, value):
    """A copy of ``record`` with ``value`` at ``path`` (nested frozen records and tuples)."""
    step, rest = path[0], path[1:]
    if isinstance(step, int):
        inner = value if not rest else _replaced(record[step], rest, value)
        return record[:step] + (inner,) + record[step + 1:]
    inner = value if not rest else _replaced(getattr(record, step), rest, value)
    return dataclasses.replace(record, **{step: inner})


_TEST_VALVE_GAIN = 1e-2
"""G_v of the test servovalve [m/A]: assumed (+-0.5 mm spool at +-50 mA). The thesis
identifies only C_v = G_v K_v (App. B), so G_v merely scales the reported spool position."""

TEST_ACTUATOR = ServoActuatorParams(
    area_bottom=5.03 * u.CM2,  # Table B-1, 5.03 cm^2
    area_top=5.03 * u.CM2,
    volume_bottom=40.48 * u.CM3,  # Table B-1, 40.48 cm^3
    volume_top=34.42 * u.CM3,  # Table B-1, 34.42 cm^3
    bulk_modulus=850 * u.MPA,  # Table B-2, 850 MPa
    leakage_internal=0.5 * u.LEAKAGE,  # Table B-2, 0.5 cm^3/(s MPa)
    supply_pressure=13.89 * u.MPA,  # Table B-1, 13.89 MPa
    return_pressure=0.1 * u.MPA,  # Table B-1, 0.1 MPa
    stroke=11.43 * u.CM,  # Table B-1, 11.43 cm
    valve=ServovalveParams(
        gain=_TEST_VALVE_GAIN,
        # Table B-2, C_v,1..4 = 2.80, 2.73, 2.77, 2.70 cm^3/(s mA sqrt(MPa)), K_v = C_v / G_v
        kv=tuple(c * u.VALVE_COEFFICIENT / _TEST_VALVE_GAIN for c in (2.80, 2.73, 2.77, 2.70)),
        current_max=50 * u.MA,  # Sec. 4.1.4.1, +-50 mA
        frequency=140.0,  # Sec. 3.4, 140 Hz
        damping=1.1,  # Sec. 3.4, zeta 1.1
    ),
    # Fig 3.13 is not in the text: assumed, about 1 % of the 7 kN force capacity, slightly
    # asymmetric as the thesis reports, Stribeck velocity 5 mm/s.
    friction=FrictionParams(
        viscous_up=300.0, viscous_down=250.0,
        coulomb_up=50.0, coulomb_down=40.0,
        static_up=70.0, static_down=55.0,
        stribeck_velocity_up=5e-3, stribeck_velocity_down=5e-3,
    ),
)
"""The Ch. 3-4 test actuator (Tables B-1, B-2)."""

ROAD_SIMULATOR_ACTUATOR = ServoActuatorParams(
    area_bottom=81.3 * u.CM2,  # Table E-1, 81.3 cm^2
    area_top=81.3 * u.CM2,
    # Table E-1, 877.5 cm^3, which equals A * stroke / 2 (no dead volume at the stops); the
    # plant adds an assumed 100 cm^3 of valve manifold and passages to each chamber
    volume_bottom=(877.5 + 100.0) * u.CM3,
    volume_top=(877.5 + 100.0) * u.CM3,
    bulk_modulus=850 * u.MPA,  # Table E-1, 850 MPa
    leakage_internal=3.0 * u.LEAKAGE,  # Table E-1, 3.0 cm^3/(s MPa) (a rate, as Table B-2's: docs/plugin.md)
    supply_pressure=20.7 * u.MPA,  # Table E-1, 20.7 MPa
    return_pressure=0.1 * u.MPA,  # Table E-1, 0.1 MPa
    stroke=21.6 * u.CM,  # Table E-1, 21.6 cm
    valve=ServovalveParams(
        gain=0.019 * u.VALVE_GAIN,  # Table E-1, 0.019 cm/mA
        kv=(3.4521e4 * u.ORIFICE_COEFFICIENT,) * 4,  # Table E-1, 3.4521e4 cm^2/(s sqrt(MPa))
        current_max=9 * u.MA,  # Sec. 5.1, +-9 mA
        frequency=66.0,  # Sec. 5.1, 66 Hz
        damping=0.7,  # Sec. 5.1, zeta 0.7
        travel=0.170 * u.CM,  # Table E-1, spool travel +-0.170 cm (at +-9 mA)
    ),
    # assumed: Coulomb friction about 0.5 % of the 167 kN force capacity; smoothing gamma
    # 300 s/m keeps the explicit friction slope (2 gamma F_c / pi) stable at 0.2 ms steps
    friction=FrictionParams(
        viscous_up=2000.0, viscous_down=1700.0,
        coulomb_up=800.0, coulomb_down=650.0,
        static_up=1100.0, static_down=900.0,
        stribeck_velocity_up=5e-3, stribeck_velocity_down=5e-3,
        smoothing=300.0,
    ),
)
"""The road-simulator actuator of Ch. 5 (Table E-1, Sec. 5.1)."""


OIL_DENSITY = 870.0
"""[kg/m^3], assumed mineral hydraulic oil."""
OIL_VISCOSITY = 44e-6
"""[m^2/s], 44 cSt (Sec. 3.2.2)."""


def _hose(bulk_modulus: float, diameter: float) -> LineSection:
    # 3.048 m SAE 100R2 hose sections (Sec. 3.1.2)
    return LineSection(3.048, diameter, OIL_DENSITY, OIL_VISCOSITY, bulk_modulus)


SUPPLY_HOSE_BULK_MODULUS = 238e6
"""[Pa], calibrated: the supply-port pressure ripple after a 50 mA step peaks at 40 Hz
(Sec. 3.4.1); ``roadsim experiment open-loop-step --lines full`` reports it."""
RETURN_HOSE_BULK_MODULUS = 148e6
"""[Pa], calibrated likewise to the 31 Hz return-port ripple."""

TEST_SYSTEM_LINES = HydraulicSupply(
    supply=LineSide(
        section_1=_hose(SUPPLY_HOSE_BULK_MODULUS, 0.0127),  # assumed 1/2 in hose
        section_2=_hose(SUPPLY_HOSE_BULK_MODULUS, 0.0127),
        # assumed: 0.15 m, 3/4 in connection to a 1 l accumulator precharged to 60 % of the line
        accumulator_line=LineSection(0.15, 0.019, OIL_DENSITY, OIL_VISCOSITY, 1.4e9),
        accumulator=Accumulator(capacity=1e-3, precharge=8.4e6, polytropic=1.4),
        hsm_resistance=9.5e8,  # assumed: 0.3 MPa at the rated 19 l/min (Eq 3.1)
        source_pressure=14.0 * u.MPA,  # Sec. 3.4: pump set to 14 MPa
    ),
    return_=LineSide(
        section_1=_hose(RETURN_HOSE_BULK_MODULUS, 0.01905),  # assumed 3/4 in return hose
        section_2=_hose(RETURN_HOSE_BULK_MODULUS, 0.01905),
        accumulator_line=LineSection(0.15, 0.019, OIL_DENSITY, OIL_VISCOSITY, 1.4e9),
        accumulator=Accumulator(capacity=1e-3, precharge=0.06 * u.MPA, polytropic=1.4),
        hsm_resistance=9.5e8,
        source_pressure=0.1 * u.MPA,  # tank, Table B-1 p_R
    ),
)
"""Supply and return of the Ch. 3 test system (Fig 3.1-3.2, interconnection Version II).
Lengths from Sec. 3.1.2; diameters, accumulators and R_HSM assumed (docs/plugin.md, Data the thesis does not give); hose bulk
moduli calibrated to the measured ripple frequencies."""
