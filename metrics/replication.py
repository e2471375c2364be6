"""How well a rig reproduces a target response, channel by channel (the replication
metrics of ``controllers.replication``; ``Target``, the target prepared once for every
iteration's response).

The first and last ``skip_s`` (the drive's fade-in and fade-out, where the rig cannot
follow the target) are left out: both records are set to zero there (``gate``) before
they are band-passed, so that the band pass, whose response at 0.5 Hz lasts seconds, does
not smear the fades' error into the compared record. Then both are band-passed to the
replication band (a zero-phase 4th-order Butterworth band pass, forward and backward, so
8th-order magnitude without phase): the drive holds nothing outside the band, so no
iteration can change what lies there (on the rig e.g. an inner loop's limit cycle at
220 Hz, on the road the response below 0.5 Hz to the grade), and a lab compares in the
band it replicates. Per channel, over the record less the skipped ends:

* ``rms_error_pct``: 100 rms(achieved - target) / rms(target);
* ``damage_ratio``: pseudo-damage of the achieved over the target's
  (``fatigue.pseudo_damage``, Basquin exponent m): 1 is the same fatigue damage;
* ``peak_ratio``: max |achieved| / max |target|.
"""

from __future__ import annotations

import numpy as np
from scipy import signal

from roadsim.metrics.fatigue import BASQUIN_EXPONENT, pseudo_damage

BAND_PASS_ORDER = 4
"""Order of the Butterworth band pass (applied twice, zero phase)."""


def band_pass(x, rate_hz: float, band_hz: tuple[float, float]) -> np.ndarray:
    """``x`` (samples along axis 0) band-passed to ``band_hz`` (low, high) [Hz], zero phase."""
    low, high = band_hz
    if not 0 < low < high < rate_hz / 2:
        raise ValueError(f"band_hz = {band_hz!r}; allowed: 0 < low < high < Nyquist ({rate_hz / 2:g} Hz)")
    sos = signal.butter(BAND_PASS_ORDER, (low, high), btype="bandpass", fs=rate_hz, output="sos")
    return signal.sosfiltfilt(sos, np.asarray(x, float), axis=0)


def gate(samples: int, rate_hz: float, skip_s: float) -> np.ndarray:
    """Weights (samples,): 0 in the first and last ``skip_s``, 1 between."""
    skip = int(round(skip_s * rate_hz))
    if samples <= 2 * skip + 1:
        raise ValueError(f"records of {samples / rate_hz:g} s; allowed: longer than twice the skipped {skip_s:g} s")
    w = np.zeros(samples)
    w[skip:samples - skip] = 1.0
    return w


def _rms(x) -> np.ndarray:
    return np.sqrt(np.mean(np.square(x), axis=0))


class Target:
    """A target response (samples, channels) at ``rate_hz`` as the metrics compare with it
    (module docstring), prepared once for any number of achieved responses: gated,
    band-passed, and its rms, pseudo-damage and peak per channel; ``metrics(achieved)``.
    A target channel without content in the band is an error naming it."""

    def __init__(self, target, names, rate_hz: float, band_hz: tuple[float, float], skip_s: float,
                 m: float = BASQUIN_EXPONENT):
        target = np.asarray(target, float)
        self.names, self.rate_hz, self.band_hz, self.m, self.shape = tuple(names), rate_hz, band_hz, m, target.shape
        self.weight = gate(target.shape[0], rate_hz, skip_s)[:, None]
        self.kept = self.weight[:, 0] > 0
        self.in_band = band_pass(self.weight * target, rate_hz, band_hz)[self.kept]
        self.rms = _rms(self.in_band)
        for name, value in zip(self.names, self.rms):
            if not value > 0:
                raise ValueError(f"target channel {name!r} has no content in {band_hz[0]:g}-{band_hz[1]:g} Hz")
        self.damage = [pseudo_damage(self.in_band[:, i], m) for i in range(self.in_band.shape[1])]
        self.peak = np.max(np.abs(self.in_band), axis=0)

    def metrics(self, achieved) -> dict:
        """``{"rms_error_pct": {name: ...}, "damage_ratio": {...}, "peak_ratio": {...}}`` of
        ``achieved`` (samples, channels), the target's shape, against the target."""
        achieved = np.asarray(achieved, float)
        if achieved.shape != self.shape:
            raise ValueError(f"target {self.shape} and achieved {achieved.shape} differ in shape")
        ab = band_pass(self.weight * achieved, self.rate_hz, self.band_hz)[self.kept]
        error = 100.0 * _rms(ab - self.in_band) / self.rms
        damage = [pseudo_damage(ab[:, i], self.m) / d for i, d in enumerate(self.damage)]
        peak = np.max(np.abs(ab), axis=0) / self.peak
        return {"rms_error_pct": {n: float(v) for n, v in zip(self.names, error)},
                "damage_ratio": {n: float(v) for n, v in zip(self.names, damage)},
                "peak_ratio": {n: float(v) for n, v in zip(self.names, peak)}}

