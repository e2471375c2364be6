"""Gas-charged piston accumulator with polytropic gas, Eq 3.33-3.34.

The gas (volume V_g, pressure p_g) follows p_g V_g^m = const (Eq 3.33); oil flowing in at
q_a shrinks the gas, V_g' = -q_a, so p_g' = m p_g q_a / V_g (Eq 3.34). Before a run the
accumulator is charged slowly (isothermally, m = 1) from its precharge state (p_0 at the
full capacity V_0) to the line pressure: V_g = V_0 p_0 / p (Sec. 3.2.3).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Accumulator:
    """Attributes: capacity V_0 [m^3] (gas volume at precharge), precharge p_0 [Pa],
    polytropic exponent m [-] (1 isothermal ... 1.4 adiabatic nitrogen)."""

    capacity: float
    precharge: float
    polytropic: float = 1.4

    def __post_init__(self):
        for name in ("capacity", "precharge", "polytropic"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f"Accumulator.{name} = {value!r} must be a finite number > 0")

    def charged_gas_volume(self, pressure: float) -> float:
        """Gas volume after slow (isothermal) charging to ``pressure`` >= precharge [m^3]."""
        if pressure < self.precharge:
            raise ValueError(
                f"line pressure {pressure:g} Pa is below the accumulator precharge {self.precharge:g} Pa")
        return self.capacity * self.precharge / pressure

    def gas_pressure(self, gas_volume, charged_pressure: float):
        """p_g for the gas volume V_g, from the charged state (Eq 3.33)."""
        v0 = self.charged_gas_volume(charged_pressure)
        return charged_pressure * (v0 / np.asarray(gas_volume)) ** self.polytropic

    def capacitance(self, pressure: float) -> float:
        """dV_oil/dp = V_g / (m p_g) at the charged state [m^3/Pa]."""
        return self.charged_gas_volume(pressure) / (self.polytropic * pressure)
