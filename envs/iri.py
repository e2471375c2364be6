"""International Roughness Index by ASTM E1926 (Sayers' quarter-car algorithm).

The Golden Car (k1 = k_t/m_s = 653, k2 = k_s/m_s = 63.3, c = c_s/m_s = 6.0 1/s,
mu = m_u/m_s = 0.15) runs at 80 km/h over the profile's slope, smoothed by a 250 mm
moving average, with an 11 m lead-in that sets the initial states. The states are
integrated exactly per sample (state-transition matrices); IRI is the mean rectified
suspension slope |z_s' - z_u'| in m/km.
"""

from __future__ import annotations

import numpy as np
from scipy import linalg

K1, K2, C, MU = 653.0, 63.3, 6.0, 0.15
SPEED = 80.0 / 3.6  # m/s
BASE_LENGTH = 0.25  # m, moving-average base
LEAD_IN = 11.0  # m

IN_PER_MI = 0.0254 / 1.609344
"""m/km in one in/mi (170 in/mi = 2.683 m/km)."""


def golden_car():
    """(A, B, C) of the Golden Car with slope input and output z_s' - z_u' (per unit time)."""
    a = np.array([[0.0, 1.0, 0.0, 0.0],
                  [-K2, -C, K2, C],
                  [0.0, 0.0, 0.0, 1.0],
                  [K2 / MU, C / MU, -(K1 + K2) / MU, -C / MU]])
    b = np.array([0.0, 0.0, 0.0, K1 / MU])
    c = np.array([1.0, 0.0, -1.0, 0.0])
    return a, b, c


def response(wavenumber):
    """|H(n)|: rectified-slope gain of the Golden Car at spatial frequency n [cycles/m]."""
    a, b, c = golden_car()
    s = 2j * np.pi * np.asarray(wavenumber, dtype=float) * SPEED
    return np.abs([c @ np.linalg.solve(si * np.eye(4) - a, b) for si in np.atleast_1d(s)])


def iri(elevation, spacing: float) -> float:
    """IRI [m/km] of a profile sampled every ``spacing`` [m]."""
    z = np.asarray(elevation, dtype=float)
    if z.ndim != 1 or z.size < 3 or not np.all(np.isfinite(z)):
        raise ValueError("elevation must be a finite 1-D array of at least 3 samples")
    if not spacing > 0:
        raise ValueError(f"spacing = {spacing!r} must be > 0")
    base = max(1, int(round(BASE_LENGTH / spacing)))
    lead = max(1, int(round(LEAD_IN / spacing)))
    if z.size <= base + 1:
        raise ValueError("profile shorter than the 250 mm moving-average base")
    # 250 mm moving average of the slope = difference over the base length
    slope = (z[base:] - z[:-base]) / (base * spacing)
    a, b, c = golden_car()
    dt = spacing / SPEED
    st = linalg.expm(a * dt)
    pr = np.linalg.solve(a, (st - np.eye(4)) @ b)
    first = min(lead, z.size - 1)
    y0 = (z[first] - z[0]) / (first * spacing)
    x = np.array([y0, 0.0, y0, 0.0])
    total = 0.0
    for u in slope:
        x = st @ x + pr * u
        total += abs(x[0] - x[2])
    return 1000.0 * total / slope.size
