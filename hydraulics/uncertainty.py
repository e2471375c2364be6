"""Plant-parameter perturbations for robustness studies and domain randomization.

The uncertain parameters of Ch. 4.2 and Sec. 5.4.2, each scaled by a factor (1 = nominal):
``bulk_modulus`` beta_e, ``flow_coefficient`` C_v (all four orifices), ``leakage_internal``
C_L, ``friction`` (every force coefficient of Eq 3.48 alike) and ``supply_pressure`` p_S.
The thesis's ranges (Ch. 4): beta_e +-40 %, C_v +-16 %, C_L +-200 %, friction +-100 %.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from roadsim.hydraulics.parameters import FrictionParams, ServoActuatorParams
from roadsim.settings import Range

PARAMETERS = ("bulk_modulus", "flow_coefficient", "leakage_internal", "friction", "supply_pressure")
CHANGE_RANGE = Range(-1.0, 10.0, low_open=True)
"""A plant parameter's relative change against the controllers' model (-0.4: -40 %):
the parameter kept positive (> -1), at most 11 times the model's (+10; the Ch. 4 ranges
reach +200 % of C_L, and beyond 11x no servo-actuator of the class is described)."""
THESIS_RANGES = {"bulk_modulus": 0.40, "flow_coefficient": 0.16, "leakage_internal": 2.0, "friction": 1.0}
"""Relative half-widths of the Ch. 4 uncertainty ranges."""
MISMATCH = {"bulk_modulus": -0.5, "flow_coefficient": 0.15}
"""The fixed plant mismatch of Sec. 5.4.2's robustness runs: beta_e -50 %, C_v +15 %
against the controllers' model (relative changes)."""

_FRICTION_FORCES = ("viscous_up", "viscous_down", "coulomb_up", "coulomb_down", "static_up", "static_down")


def scale_friction(friction: FrictionParams, factor: float) -> FrictionParams:
    """Every force coefficient of Eq 3.48 times ``factor`` (velocities and smoothing kept)."""
    return dataclasses.replace(friction, **{k: None if getattr(friction, k) is None else getattr(friction, k) * factor
                                           for k in _FRICTION_FORCES})


def friction_ratio(nominal: FrictionParams, plant: FrictionParams) -> float:
    """r with scale_friction(plant, r) == nominal, or ValueError if they differ otherwise."""
    if nominal == plant:
        return 1.0
    ref = next((k for k in _FRICTION_FORCES if getattr(plant, k)), None)
    r = getattr(nominal, ref) / getattr(plant, ref) if ref else 1.0
    scaled = scale_friction(plant, r)
    for k in dataclasses.fields(FrictionParams):
        if k.name == "model":  # the plant's law; the controllers' estimate is always smoothed
            continue
        a, b = getattr(scaled, k.name), getattr(nominal, k.name)
        if (a is None) != (b is None) or (a is not None and not np.isclose(a, b, rtol=1e-12, atol=0)):
            raise ValueError("the controller's friction law differs from the plant's by more than a scale")
    return float(r)


def perturbed(params: ServoActuatorParams, factors: dict[str, float]) -> ServoActuatorParams:
    """``params`` with each named parameter times its factor (> 0; C_L and friction >= 0)."""
    for name, f in factors.items():
        if name not in PARAMETERS:
            raise ValueError(f"parameter {name!r}; allowed: {', '.join(PARAMETERS)}")
        lo_ok = f >= 0 if name in ("leakage_internal", "friction") else f > 0
        if not (np.isfinite(f) and lo_ok):
            raise ValueError(f"factor for {name} = {f!r} must be finite and {'>= 0' if name in ('leakage_internal', 'friction') else '> 0'}")
    p = params
    if "bulk_modulus" in factors:
        p = p.replace(bulk_modulus=p.bulk_modulus * factors["bulk_modulus"])
    if "flow_coefficient" in factors:
        f = factors["flow_coefficient"]
        p = p.replace(valve=dataclasses.replace(p.valve, kv=tuple(k * f for k in p.valve.kv)))
    if "leakage_internal" in factors:
        p = p.replace(leakage_internal=p.leakage_internal * factors["leakage_internal"])
    if "friction" in factors:
        p = p.replace(friction=scale_friction(p.friction, factors["friction"]))
    if "supply_pressure" in factors:
        p = p.replace(supply_pressure=p.supply_pressure * factors["supply_pressure"])
        if not p.supply_pressure > p.return_pressure:
            raise ValueError("supply_pressure factor puts p_S at or below p_R")
    return p


def draw(rng: np.random.Generator, ranges: dict[str, float]) -> dict[str, float]:
    """Factors 1 + U(-w, w) for each parameter's relative half-width w (clipped at 0 for
    C_L and friction, at 5 % for the others)."""
    out = {}
    for name in sorted(ranges):
        w = float(ranges[name])
        if name not in PARAMETERS or not (np.isfinite(w) and w >= 0):
            raise ValueError(f"randomize[{name!r}] = {w!r}; allowed: parameters {', '.join(PARAMETERS)}, width >= 0")
        f = 1.0 + rng.uniform(-w, w)
        out[name] = max(f, 0.0 if name in ("leakage_internal", "friction") else 0.05)
    return out
