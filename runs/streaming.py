"""Running metrics of a long run, fed chunk by chunk in bounded memory.

``MeanSquare`` keeps running sums of squares per channel (the rms of Eq 5.14-5.15 over
everything fed after a skip). ``Welch`` is Welch's PSD estimate as ``scipy.signal.welch``
computes it with its defaults (Hann window, half-overlapping segments of ``nperseg``,
each segment's mean removed, one-sided density, the segments' periodograms averaged):
each segment's periodogram is added as soon as the segment is whole, so only the last
``nperseg`` samples are held; fed the whole record in any chunking, it returns what
``scipy.signal.welch`` returns on the record (tests/test_streaming.py).
"""

from __future__ import annotations

import numpy as np
from scipy import signal


class MeanSquare:
    """Running mean of squares per channel of the samples fed after the first ``skip``."""

    def __init__(self, channels: int, skip: int = 0):
        self.sum = np.zeros(channels)
        self.count = 0
        self._skip = skip
        self._seen = 0

    def add(self, values) -> None:
        """``values`` (samples, channels), the next samples of the run."""
        values = np.asarray(values, dtype=float)
        start = min(values.shape[0], max(0, self._skip - self._seen))
        self._seen += values.shape[0]
        kept = values[start:]
        self.sum += np.einsum("ij,ij->j", kept, kept)
        self.count += kept.shape[0]

    def rms(self) -> np.ndarray:
        """sqrt(mean of squares) per channel (NaN before any sample)."""
        return np.sqrt(self.sum / self.count) if self.count else np.full(self.sum.shape, np.nan)


class Welch:
    """``scipy.signal.welch(x, fs, nperseg=nperseg)`` of the samples fed after the first
    ``skip``, accumulated segment by segment (module docstring)."""

    def __init__(self, fs: float, nperseg: int, skip: int = 0):
        if nperseg < 2:
            raise ValueError(f"nperseg = {nperseg}; allowed: an integer >= 2")
        self.fs, self.nperseg, self._skip, self._seen = fs, nperseg, skip, 0
        self.step = nperseg - nperseg // 2  # scipy's default noverlap = nperseg // 2
        self.window = signal.get_window("hann", nperseg)
        self.scale = 1.0 / (fs * np.sum(self.window**2))  # scaling="density"
        self._buffer = np.empty(0)
        self._sum = np.zeros(nperseg // 2 + 1)
        self.segments = 0

    def add(self, values) -> None:
        """The next samples of the run (1-D)."""
        values = np.asarray(values, dtype=float)
        start = min(values.size, max(0, self._skip - self._seen))
        self._seen += values.size
        buffer = np.concatenate([self._buffer, values[start:]])
        count = 0 if buffer.size < self.nperseg else (buffer.size - self.nperseg) // self.step + 1
        if count:
            index = np.arange(count)[:, None] * self.step + np.arange(self.nperseg)
            segments = buffer[index]
            segments = (segments - segments.mean(axis=1, keepdims=True)) * self.window  # detrend="constant"
            self._sum += np.sum(np.abs(np.fft.rfft(segments, axis=1)) ** 2, axis=0)
            self.segments += count
        self._buffer = buffer[count * self.step:]

    def psd(self) -> tuple[np.ndarray, np.ndarray]:
        """(f [Hz], the one-sided PSD [unit^2/Hz]); raises before one whole segment."""
        if not self.segments:
            raise ValueError(f"Welch: fewer than nperseg = {self.nperseg} samples after the skip")
        p = self._sum / self.segments * self.scale
        p[1:-1 if self.nperseg % 2 == 0 else None] *= 2  # one-sided: all bins but DC (and Nyquist)
        return np.fft.rfftfreq(self.nperseg, 1.0 / self.fs), p
