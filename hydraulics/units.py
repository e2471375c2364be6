"""Conversions from the thesis's units to SI, used where a thesis value enters the code.

The thesis mixes cm, mA, MPa and kg cm/s^3; everything inside roadsim is SI
(m, kg, s, Pa, m^3/s, A). Multiply a thesis number by the named factor.
"""

CM = 1e-2
"""cm -> m"""
CM2 = 1e-4
"""cm^2 -> m^2"""
CM3 = 1e-6
"""cm^3 -> m^3"""
MA = 1e-3
"""mA -> A"""
MPA = 1e6
"""MPa -> Pa"""
LEAKAGE = CM3 / MPA
"""cm^3/(s MPa) -> m^3/(s Pa)  (C_L, Tables B-2 and E-1)"""
VALVE_COEFFICIENT = CM3 / (MA * MPA**0.5)
"""cm^3/(s mA sqrt(MPa)) -> m^3/(s A sqrt(Pa))  (C_v, Table B-2)"""
ORIFICE_COEFFICIENT = CM2 / MPA**0.5
"""cm^2/(s sqrt(MPa)) -> m^2/(s sqrt(Pa))  (K_v, Table E-1)"""
VALVE_GAIN = CM / MA
"""cm/mA -> m/A  (G_v, Table E-1)"""
