"""Whole-body vibration after ISO 2631-1:1997: the frequency weightings Wk (vertical,
z-axis) and Wd (horizontal, x- and y-axis), the frequency-weighted rms acceleration
(Clause 6.1, Eq 1) and the vibration dose value (Clause 6.3.2, Eq 5).

**The weightings** (Annex A, the filter definition; ISO 8041 Table 3.1 gives the same
parameters) are the product of four analog filters in s = j 2 pi f, omega_i = 2 pi f_i:

* band limiting (A.2.1), a two-pole Butterworth high pass at f1 = 0.4 Hz and low pass at
  f2 = 100 Hz (Q1 = Q2 = 1/sqrt 2):
  H_h = 1 / (1 + omega_1 / (Q1 s) + (omega_1 / s)^2), H_l = 1 / (1 + s / (Q2 omega_2) + (s / omega_2)^2);
* the acceleration-velocity transition (A.2.2), proportional to acceleration below f4 and
  to velocity above: H_t = (1 + s / omega_3) / (1 + s / (Q4 omega_4) + (s / omega_4)^2);
* the upward step (A.2.3, Wk only), +6 dB per octave between f5 and f6, unit gain above:
  H_s = (1 + s / (Q5 omega_5) + (s / omega_5)^2) / (1 + s / (Q6 omega_6) + (s / omega_6)^2) (omega_5 / omega_6)^2.

Wk: f3 = f4 = 12.5 Hz, Q4 = 0.63, f5 = 2.37 Hz, Q5 = 0.91, f6 = 3.35 Hz, Q6 = 0.91.
Wd: f3 = f4 = 2.0 Hz, Q4 = 0.63, no upward step. ``weighting`` is |H_h H_l H_t H_s|; the
standard's Table 3 tabulates it at the one-third-octave frequencies 10^(n/10) Hz
(``tests/test_metrics.py`` checks them).

**Filtering** (``weighted``) is done in the frequency domain: the record, zero-padded by
``PAD_S`` so that the filter's response to its end cannot wrap round onto its start, is
multiplied by the analog H(j 2 pi f) at every FFT bin and transformed back, and the first
len(record) samples are kept. That is the causal analog filter started from rest, as a
time-domain filter from zero initial state gives it, with the standard's exact magnitude
and phase at every frequency up to Nyquist; the bilinear transform would warp the
frequency axis (at 1 kHz sampling, f2 = 100 Hz moves by 3 %) unless prewarped at one
frequency only. The phase matters for the dose value (a fourth power), not for the rms.
"""

from __future__ import annotations

import numpy as np

Q_BUTTERWORTH = 1.0 / np.sqrt(2.0)
"""Q1 = Q2 of the band-limiting filters (Annex A, Table A.1)."""

PARAMETERS = {
    # f1, f2 [Hz] band limiting; f3, f4 [Hz], Q4 a-v transition; f5, Q5, f6, Q6 upward step
    # (None: no upward step). ISO 2631-1:1997 Annex A, Table A.1 (ISO 8041 Table 3.1).
    "Wk": dict(f1=0.4, f2=100.0, f3=12.5, f4=12.5, q4=0.63, step=(2.37, 0.91, 3.35, 0.91)),
    "Wd": dict(f1=0.4, f2=100.0, f3=2.0, f4=2.0, q4=0.63, step=None),
}
"""The weightings' filter parameters."""

PAD_S = 20.0
"""Zero padding of ``weighted`` [s]: the slowest pole (the 0.4 Hz high pass, decay rate
2 pi 0.4 / sqrt 2 = 1.78 1/s) has decayed to 4e-16 of its start in 20 s."""


def _check(name: str) -> dict:
    if name not in PARAMETERS:
        raise ValueError(f"weighting = {name!r}; allowed: {', '.join(PARAMETERS)}")
    return PARAMETERS[name]


def response(name: str, frequency_hz) -> np.ndarray:
    """The complex frequency response H(j 2 pi f) of weighting ``name`` ("Wk" or "Wd") at
    ``frequency_hz`` (array in, array out; Annex A, the product of the four filters)."""
    p = _check(name)
    f = np.asarray(frequency_hz, dtype=float)
    s = 2j * np.pi * f
    w1, w2, w3, w4 = (2 * np.pi * p[k] for k in ("f1", "f2", "f3", "f4"))
    with np.errstate(divide="ignore", invalid="ignore"):
        high = np.where(f == 0, 0.0, 1.0 / (1.0 + w1 / (Q_BUTTERWORTH * s) + (w1 / s) ** 2))  # A.2.1
    low = 1.0 / (1.0 + s / (Q_BUTTERWORTH * w2) + (s / w2) ** 2)  # A.2.1
    transition = (1.0 + s / w3) / (1.0 + s / (p["q4"] * w4) + (s / w4) ** 2)  # A.2.2
    h = high * low * transition
    if p["step"] is not None:  # A.2.3
        f5, q5, f6, q6 = p["step"]
        w5, w6 = 2 * np.pi * f5, 2 * np.pi * f6
        h = h * (1.0 + s / (q5 * w5) + (s / w5) ** 2) / (1.0 + s / (q6 * w6) + (s / w6) ** 2) * (w5 / w6) ** 2
    return h


def weighting(name: str, frequency_hz) -> np.ndarray:
    """|W(f)| of weighting ``name`` ("Wk" or "Wd") at ``frequency_hz`` [Hz] (array in,
    array out): the weighting factor of ISO 2631-1 Table 3."""
    return np.abs(response(name, frequency_hz))


def weighted(acceleration, rate_hz: float, name: str) -> np.ndarray:
    """``acceleration`` (samples along the last axis, any unit) frequency-weighted by
    ``name`` at ``rate_hz`` [Hz], in the frequency domain (module docstring)."""
    a = np.asarray(acceleration, dtype=float)
    if not (np.isfinite(rate_hz) and rate_hz > 0):
        raise ValueError(f"rate_hz = {rate_hz!r}; allowed: a finite number > 0")
    n = a.shape[-1]
    size = 1 << int(np.ceil(np.log2(n + PAD_S * rate_hz)))
    spectrum = np.fft.rfft(a, size, axis=-1) * response(name, np.fft.rfftfreq(size, 1.0 / rate_hz))
    return np.fft.irfft(spectrum, size, axis=-1)[..., :n]


def weighted_rms(acceleration, rate_hz: float, name: str) -> np.ndarray:
    """The frequency-weighted rms acceleration a_w = (1/T int a_w(t)^2 dt)^(1/2) (Clause
    6.1, Eq 1), in the unit of ``acceleration``, over its last axis."""
    aw = weighted(acceleration, rate_hz, name)
    return np.sqrt(np.mean(aw**2, axis=-1))


def vdv(acceleration, rate_hz: float, name: str) -> np.ndarray:
    """The vibration dose value VDV = (int a_w(t)^4 dt)^(1/4) (Clause 6.3.2, Eq 5, the
    fourth-power method), [m/s^1.75] for ``acceleration`` in m/s^2, over its last axis."""
    aw = weighted(acceleration, rate_hz, name)
    return (np.sum(aw**4, axis=-1) / rate_hz) ** 0.25
