"""Multi-input multi-output frequency responses from random excitation, and their
regularized inverses as non-causal FIR filters: the system identification of response
replication (``controllers.replication``).

**H1 estimator** (Bendat & Piersol, *Random Data*, 4th ed., Ch. 7, multiple-input/output
relationships): with Welch
averages (Hann window, 50 % overlap, segment means removed) of the cross-spectral matrices
S_xx[f] = E[X X^H] (inputs x inputs) and S_yx[f] = E[Y X^H] (outputs x inputs),

    H(f) = S_yx(f) S_xx(f)^-1                                   (H1)

is the least-squares frequency response from the inputs to each output; noise on the
outputs does not bias it. The **multiple coherence** of output i,

    gamma_i^2(f) = S_yx,i S_xx^-1 S_xy,i / S_yy,ii              (multiple coherence)

is the share of its power that the inputs explain linearly: 1 for a linear noise-free
system, lower where noise or nonlinearity enters. The inputs must not be fully coherent
with each other (S_xx invertible): uncorrelated random drives per input.

**Regularized inverse** per frequency, from the singular values s_k of H(f) =
U diag(s) V^H: ``tikhonov`` H^+ = V diag(s / (s^2 + lambda^2)) U^H with lambda =
``threshold`` s_max(f); ``tsvd`` keeps the s_k >= ``threshold`` s_max(f) and drops the
rest (the truncated SVD pseudo-inverse). Both are relative to each frequency's largest
singular value, so the threshold is a bound on the inverse's condition number, not a unit.
H need not be square: with more outputs than inputs H^+ is the least-squares inverse
(the inputs that minimize the sum of the outputs' squared errors, each in its own unit),
with fewer the minimum-norm one; the regularization acts on the min(outputs, inputs)
singular values alike. ``singular_values_kept`` counts the s_k >= ``threshold`` s_max(f):
those ``tsvd`` keeps, and those ``tikhonov`` passes at more than half their plain
inverse's gain (s^2 / (s^2 + lambda^2) >= 1/2 where s >= lambda).

**Identification file** (``Identification``): the cross-spectra with the names of the
inputs and outputs, the rate and what identified them, as NumPy ``.npz`` (H and the
coherence beside them for other tools): a lab identifies once and iterates many targets
on it, re-identifying when the specimen changes.

**FIR form.** A response R(f) (inputs x outputs) given on the Welch grid (nperseg points)
becomes a two-sided FIR filter of nperseg taps, the inverse FFT centred on its middle tap
and tapered by a Hann window (so the filter's circular wrap-round is cut smoothly);
``apply`` convolves a whole record with it (FFT, zero-padded: no wrap-round), the middle
tap at the present sample.
"""

from __future__ import annotations

import dataclasses
import io
import json
import zipfile

import numpy as np

METHODS = ("tikhonov", "tsvd")
"""Regularizations of the inverse."""


@dataclasses.dataclass(frozen=True)
class Spectra:
    """Welch sums over ``segments`` segments of the cross-spectral matrices (a common
    scale left out: only ratios enter H and the coherence): ``sxx`` (f, inputs, inputs),
    ``syx`` (f, outputs, inputs), ``syy`` (f, outputs) the output auto spectra; on the grid
    ``f`` [Hz]."""

    f: np.ndarray
    sxx: np.ndarray
    syx: np.ndarray
    syy: np.ndarray
    segments: int

    def __add__(self, other: "Spectra") -> "Spectra":
        """The averages over both records' segments (the same grid)."""
        if self.f.shape != other.f.shape or not np.allclose(self.f, other.f):
            raise ValueError("spectra on different frequency grids cannot be averaged")
        return Spectra(self.f, self.sxx + other.sxx, self.syx + other.syx, self.syy + other.syy,
                       self.segments + other.segments)


MIN_NPERSEG = 8
"""Least samples per Welch segment (``spectra``): 5 frequency bins, DC to Nyquist."""


def segment_samples(rate_hz: float, resolution_hz: float) -> int:
    """Samples per Welch segment (even) for lines ``resolution_hz`` [Hz] apart at ``rate_hz``."""
    return 2 * int(round(rate_hz / resolution_hz / 2))


def spectra(x, y, rate_hz: float, nperseg: int) -> Spectra:
    """Welch sums of ``x`` (samples, inputs) and ``y`` (samples, outputs) sampled at
    ``rate_hz`` [Hz], segments of ``nperseg`` samples overlapping by half."""
    x, y = np.atleast_2d(np.asarray(x, float).T).T, np.atleast_2d(np.asarray(y, float).T).T
    if x.shape[0] != y.shape[0]:
        raise ValueError(f"inputs ({x.shape[0]} samples) and outputs ({y.shape[0]}) differ in length")
    if not MIN_NPERSEG <= nperseg <= x.shape[0]:
        raise ValueError(f"nperseg = {nperseg}; allowed: {MIN_NPERSEG} ... the record's {x.shape[0]} samples")
    starts = np.arange(0, x.shape[0] - nperseg + 1, nperseg // 2)
    window = np.hanning(nperseg + 2)[1:-1]

    def segments(z):
        seg = np.stack([z[s:s + nperseg] for s in starts])  # (segments, nperseg, channels)
        seg = (seg - seg.mean(axis=1, keepdims=True)) * window[None, :, None]
        return np.fft.rfft(seg, axis=1)  # (segments, f, channels)

    xf, yf = segments(x), segments(y)
    sxx = np.einsum("sfi,sfj->fij", xf, xf.conj())
    syx = np.einsum("sfi,sfj->fij", yf, xf.conj())
    syy = np.einsum("sfi,sfi->fi", yf, yf.conj()).real
    return Spectra(np.fft.rfftfreq(nperseg, 1.0 / rate_hz), sxx, syx, syy, len(starts))


@dataclasses.dataclass(frozen=True)
class FRF:
    """H(f) (f, outputs, inputs) on the grid ``f`` [Hz] and each output's multiple
    coherence (f, outputs), from ``spectra`` (module docstring: H1, multiple coherence)."""

    f: np.ndarray
    h: np.ndarray
    coherence: np.ndarray

    @classmethod
    def from_spectra(cls, s: Spectra) -> "FRF":
        h = np.linalg.solve(s.sxx.transpose(0, 2, 1), s.syx.transpose(0, 2, 1)).transpose(0, 2, 1)  # S_yx S_xx^-1
        explained = np.einsum("fij,fij->fi", h, s.syx.conj()).real  # S_yx,i S_xx^-1 S_xy,i
        with np.errstate(divide="ignore", invalid="ignore"):
            coherence = np.where(s.syy > 0, explained / s.syy, 0.0)
        return cls(s.f, h, np.clip(coherence, 0.0, 1.0))

    @property
    def nperseg(self) -> int:
        return 2 * (self.f.size - 1)


def _svd(h, threshold: float):
    """(U, s, V^H, ``threshold`` s_max) per frequency of ``h`` (f, outputs, inputs)."""
    if not (np.isfinite(threshold) and 0 < threshold < 1):
        raise ValueError(f"threshold = {threshold!r}; allowed: 0 < threshold < 1 (of the largest singular value)")
    u, s, vh = np.linalg.svd(h, full_matrices=False)
    return u, s, vh, threshold * s[:, :1]


def regularized_inverse(h, method: str = "tikhonov", threshold: float = 0.05) -> np.ndarray:
    """Per frequency the regularized inverse (f, inputs, outputs) of ``h`` (f, outputs,
    inputs), ``method`` and relative ``threshold`` as the module docstring says."""
    if method not in METHODS:
        raise ValueError(f"method = {method!r}; allowed: {', '.join(METHODS)}")
    u, s, vh, floor = _svd(h, threshold)
    if method == "tikhonov":
        with np.errstate(divide="ignore", invalid="ignore"):
            inv_s = np.where(s > 0, s / (s**2 + floor**2), 0.0)
    else:
        with np.errstate(divide="ignore"):
            inv_s = np.where((s >= floor) & (s > 0), 1.0 / s, 0.0)
    return np.einsum("fji,fj,fkj->fik", vh.conj(), inv_s, u.conj())  # V diag(.) U^H


def singular_values_kept(h, threshold: float) -> np.ndarray:
    """Per frequency (f,) the number of singular values of ``h`` (f, outputs, inputs) at
    least ``threshold`` times the largest (module docstring)."""
    _, s, _, floor = _svd(h, threshold)
    return np.count_nonzero((s >= floor) & (s > 0), axis=1)


def fir(response) -> np.ndarray:
    """The two-sided FIR taps (nperseg, inputs, outputs) of ``response`` (f, inputs,
    outputs) on a Welch grid of nperseg = 2 (f - 1) points; tap nperseg // 2 is lag 0."""
    nperseg = 2 * (response.shape[0] - 1)
    taps = np.fft.irfft(response, nperseg, axis=0)
    taps = np.roll(taps, nperseg // 2, axis=0)
    return taps * np.hanning(nperseg + 1)[:nperseg, None, None]


def apply(taps, signal) -> np.ndarray:
    """``signal`` (samples, outputs) through the FIR ``taps`` (ntaps, inputs, outputs):
    (samples, inputs), tap ntaps // 2 at the present sample, zero outside the record."""
    signal = np.asarray(signal, float)
    n, ntaps = signal.shape[0], taps.shape[0]
    size = 1 << int(np.ceil(np.log2(n + ntaps)))
    spectrum = np.einsum("fio,fo->fi", np.fft.rfft(taps, size, axis=0), np.fft.rfft(signal, size, axis=0))
    return np.fft.irfft(spectrum, size, axis=0)[ntaps // 2:ntaps // 2 + n]


@dataclasses.dataclass(frozen=True)
class Identification:
    """An identification as a lab keeps it between runs (module docstring): the
    ``spectra``, the names of the ``inputs`` and the ``outputs``, the sample rate
    ``rate_hz`` [Hz] and ``provenance`` (JSON-ready: what identified it)."""

    spectra: Spectra
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    rate_hz: float
    provenance: dict

    KEYS = ("f", "sxx", "syx", "syy", "segments", "inputs", "outputs", "rate_hz", "provenance")
    """The arrays a file must hold (``h`` and ``coherence`` are written for other tools)."""

    def to_bytes(self) -> bytes:
        """The ``.npz`` file's content."""
        model = FRF.from_spectra(self.spectra)
        buffer = io.BytesIO()
        s = self.spectra
        np.savez(buffer, f=s.f, sxx=s.sxx, syx=s.syx, syy=s.syy, segments=s.segments, h=model.h,
                 coherence=model.coherence, inputs=np.array(self.inputs, str), outputs=np.array(self.outputs, str),
                 rate_hz=self.rate_hz, provenance=json.dumps(self.provenance))
        return buffer.getvalue()

    @classmethod
    def read(cls, path) -> "Identification":
        """The identification in the ``.npz`` file ``path``; ValueError (one line naming the
        file) if it is not one."""
        if not zipfile.is_zipfile(path):
            raise ValueError(f"FRF file {path}: not a NumPy .npz file; allowed: a file written by --frf-out")
        with np.load(path, allow_pickle=False) as z:
            missing = [k for k in cls.KEYS if k not in z.files]
            if missing:
                raise ValueError(f"FRF file {path}: no {', '.join(missing)}; allowed: a file written by --frf-out")
            spectra = Spectra(z["f"], z["sxx"], z["syx"], z["syy"], int(z["segments"]))
            return cls(spectra, tuple(z["inputs"].tolist()), tuple(z["outputs"].tolist()), float(z["rate_hz"]),
                       json.loads(str(z["provenance"])))

    def require_fits(self, path, inputs, outputs, rate_hz: float, f) -> None:
        """Raises ValueError (one line naming the file ``path`` and what differs) unless the
        identification has these ``inputs``, ``outputs``, ``rate_hz`` and grid ``f`` [Hz]."""
        f = np.asarray(f, float)
        for what, mine, theirs in (("inputs", self.inputs, tuple(inputs)), ("outputs", self.outputs, tuple(outputs))):
            if mine != theirs:
                raise ValueError(f"FRF file {path}: {what} {' '.join(mine)}; this run's: {' '.join(theirs)}")
        if self.rate_hz != rate_hz:
            raise ValueError(f"FRF file {path}: rate {self.rate_hz:g} Hz; this run's: {rate_hz:g} Hz")
        if self.spectra.f.shape != f.shape or not np.array_equal(self.spectra.f, f):
            grid = self.spectra.f
            raise ValueError(f"FRF file {path}: {grid.size} lines {grid[0]:g}-{grid[-1]:g} Hz by "
                             f"{grid[1] - grid[0]:g} Hz; this run's: {f.size} lines by {f[1] - f[0]:g} Hz")
