"""ISO 8608 road profiles: displacement PSD classes and seeded harmonic synthesis.

G_d(n) = G_d(n0) (n / n0)^-w with n0 = 0.1 cycles/m (w = 2 by default); the classes A-H
are given by the geometric mean of G_d(n0) in each class. A track is the superposition
z(x) = sum_k sqrt(2 G_d(n_k) dn) cos(2 pi n_k x + phi_k) with seeded uniform phases.
Left and right tracks share each harmonic with amplitude weight g(n) and carry an
independent part with weight sqrt(1 - g(n)^2), so both keep the PSD G_d; g(n) = u K1(u),
u = 2 pi n B (B: track width) is the isotropic-surface coherence for w = 2.

The harmonics sit on a uniform grid n_k = n_1 + k dn and the profile on x_j = j dx, so the
sum is Re[e^{i 2 pi n_1 x_j} sum_k c_k w^{jk}] with c_k = a_k e^{i phi_k}, w = e^{i 2 pi dn dx}:
a chirp-z transform (Bluestein, ``scipy.signal.czt``), O((N + K) log(N + K)) instead of the
direct O(N K) sum, equal to it to rounding (~1e-13 m on a 1 km road; tests/test_roads_synthesis.py).
"""

from __future__ import annotations

import numpy as np
from scipy import signal, special

N0 = 0.1  # cycles/m
CLASSES = {c: 16e-6 * 4.0**k for k, c in enumerate("ABCDEFGH")}
"""Geometric-mean G_d(n0) [m^3] of ISO 8608 classes A (16e-6) to H (262144e-6)."""


def class_psd(road_class: str) -> float:
    try:
        return CLASSES[road_class.upper()]
    except (KeyError, AttributeError):
        raise ValueError(f"road class {road_class!r}; allowed: {', '.join(CLASSES)}") from None


def psd(n, gd_n0: float, waviness: float = 2.0):
    """G_d(n) [m^3] for spatial frequency n [cycles/m]."""
    return gd_n0 * (np.asarray(n, dtype=float) / N0) ** (-waviness)


def coherence(n, track_width: float):
    """g(n) = u K1(u), u = 2 pi n B; 1 at n -> 0, -> 0 for short waves."""
    u = 2 * np.pi * np.asarray(n, dtype=float) * track_width
    return np.where(u > 0, u * special.k1(np.maximum(u, 1e-300)), 1.0)


def synthesize(length: float, spacing: float, gd_n0: float, *, seed: int, waviness: float = 2.0,
               track_width: float | None = None, n_min: float = 0.01, n_max: float = 10.0,
               harmonics: int = 2000):
    """(x, left[, right]) profiles [m]; right only when track_width [m] is given."""
    for name, v in (("length", length), ("spacing", spacing), ("gd_n0", gd_n0)):
        if not (np.isfinite(v) and v > 0):
            raise ValueError(f"{name} = {v!r} must be a finite number > 0")
    n_max = min(n_max, 0.5 / spacing)  # no harmonics above the grid's Nyquist wavenumber
    if not 0 < n_min < n_max:
        raise ValueError(f"need 0 < n_min < n_max (<= 0.5/spacing), got {n_min}, {n_max}")
    rng = np.random.default_rng(seed)
    edges = np.linspace(n_min, n_max, harmonics + 1)
    n = 0.5 * (edges[1:] + edges[:-1])
    dn = edges[1] - edges[0]
    amp = np.sqrt(2 * psd(n, gd_n0, waviness) * dn)
    x = np.arange(0.0, length + 0.5 * spacing, spacing)
    phase_l = rng.uniform(0, 2 * np.pi, n.size)
    left = superpose(x.size, spacing, n[0], dn, amp, phase_l)
    if track_width is None:
        return x, left
    g = coherence(n, track_width)
    phase_i = rng.uniform(0, 2 * np.pi, n.size)
    right = superpose(x.size, spacing, n[0], dn, amp * g * np.exp(1j * phase_l)
                      + amp * np.sqrt(1 - g**2) * np.exp(1j * phase_i), 0.0)
    return x, left, right


def superpose(points: int, spacing: float, n_first: float, dn: float, amp, phase):
    """sum_k amp_k cos(2 pi (n_first + k dn) x_j + phase_k) at x_j = j spacing, j < points
    (amp may be complex, its argument adding to phase), by the chirp-z transform (module
    docstring). SciPy's FFT runs on one thread unless asked, so a seed's road is the same
    bit for bit in any process."""
    c = np.asarray(amp) * np.exp(1j * np.asarray(phase))
    s = signal.czt(c, points, np.exp(2j * np.pi * dn * spacing), 1.0)
    j = np.arange(points)
    # the carrier's phase reduced to one turn first, so it stays exact for long roads
    return (np.exp(2j * np.pi * ((n_first * spacing * j) % 1.0)) * s).real
