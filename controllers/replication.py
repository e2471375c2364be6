"""Iterative response replication: the outer loop of a road simulator, an iterative
learning controller that corrects the whole drive between runs until the rig reproduces a
target response (MTS RPC, Time Waveform Replication; the practice the thesis reviews in
Ch. 1-2). The inner position loops (``nlc``, ``nlc_valve``, ``pid_dp``) run inside each
run; this loop sees the rig with its inner loops, the vehicle and its sensors as one
plant from the posts' drive x (samples, posts) to the responses y (samples, channels).

1. **Identification** (``excitation``, ``identify``): the plant plays a band-limited
   random drive, independent per post, and H(f) (responses x posts) is estimated with the
   H1 estimator and its multiple coherence (``controllers.frf``). The random drive's
   amplitude spectrum falls as 1/f (displacement PSD ~ f^-2, the slope of ISO 8608 roads
   at a constant speed), so it moves the vehicle as a road does: more stroke at low
   frequency, more acceleration at high.
2. **Inverse** (``InverseDesign``): the regularized inverse of H per frequency
   (``frf.regularized_inverse``; H may have more or fewer responses than posts: the
   least-squares or minimum-norm inverse) times the band weight (1 in the band, half-cosine ramps
   to 0 over the third-octave outside each edge: the drive holds nothing outside the band
   it was identified in) as a two-sided FIR filter.
3. **Iteration** (``replicate``): x_0 = H^-1 y_target, then

       x_{k+1} = x_k + beta(f) H^-1 (y_target - y_k),

   beta the gain (default 0.8) or a frequency-dependent gain (piecewise linear in f),
   0 at the frequencies where any response's multiple coherence is below
   ``coherence_min`` (``InverseDesign``: there the responses are not the drive's linear
   effect, and every post's correction mixes every response's error, so the whole line
   is left as it is; x_0 keeps them: the target needs a drive there).
   With an exact H on a linear plant the error in the band falls by (1 - beta) each
   iteration; with a plant P = c H by (1 - beta c). Every drive is conditioned before it
   is played (on the rig: faded in and out and checked against the rig's limits,
   ``roads.drive``); a drive beyond a limit or a run the rig could not follow stops the
   iteration and says why. It stops when every channel meets ``Criteria`` or after
   ``iterations`` corrections (so at most iterations + 1 runs). With ``reidentify`` each
   run's drive and response are added to the identification's cross-spectra and the
   inverse is formed again: H moves towards the plant's behaviour at the target's level
   (the random drive linearizes a nonlinear vehicle at its own level).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np

from roadsim.controllers import frf

DEFAULT_GAIN = 0.8
"""beta: the correction's share of the identified inverse (MTS practice: 0.5-0.9)."""

MAX_GAIN = 1.5
"""The largest beta ``InverseDesign`` takes: beyond 1 the correction overshoots an exact
model (it converges for beta < 2) and makes up for a plant of smaller gain than its H
(P = c H, c < 1: the error falls by 1 - beta c)."""


@dataclasses.dataclass(frozen=True)
class Criteria:
    """When a replication is done: on every channel the rms error at most
    ``rms_error_pct`` [% of the target's rms] and the damage ratio within ``damage_ratio``."""

    rms_error_pct: float = 5.0
    damage_ratio: tuple[float, float] = (0.8, 1.25)

    def met(self, metrics: dict) -> bool:
        low, high = self.damage_ratio
        return (all(e <= self.rms_error_pct for e in metrics["rms_error_pct"].values())
                and all(low <= d <= high for d in metrics["damage_ratio"].values()))


def band_weight(f, band_hz: tuple[float, float]) -> np.ndarray:
    """1 in ``band_hz``, half-cosine ramps to 0 over the third-octave outside each edge."""
    f = np.asarray(f, float)
    low, high = band_hz
    third = 2.0 ** (1.0 / 3.0)
    w = np.zeros_like(f)
    w[(f >= low) & (f <= high)] = 1.0
    rise = (f > low / third) & (f < low)
    w[rise] = 0.5 - 0.5 * np.cos(np.pi * np.log(f[rise] * third / low) / np.log(third))
    fall = (f > high) & (f < high * third)
    w[fall] = 0.5 + 0.5 * np.cos(np.pi * np.log(f[fall] / high) / np.log(third))
    return w


def excitation(samples: int, rate_hz: float, band_hz: tuple[float, float], posts: int, seed: int) -> np.ndarray:
    """A random drive (samples, posts), independent Gaussian per post, amplitude spectrum
    ~ 1/f times ``band_weight``; each post scaled to a peak |x| of 1."""
    rng = np.random.default_rng(seed)
    f = np.fft.rfftfreq(samples, 1.0 / rate_hz)
    shape = np.zeros_like(f)
    shape[1:] = band_weight(f[1:], band_hz) / f[1:]
    spectrum = (rng.standard_normal((f.size, posts)) + 1j * rng.standard_normal((f.size, posts))) * shape[:, None]
    x = np.fft.irfft(spectrum, samples, axis=0)
    return x / np.max(np.abs(x), axis=0)


def identify(plant: Callable[[np.ndarray], np.ndarray], drive, rate_hz: float, nperseg: int):
    """(the cross-spectra of ``drive`` (samples, posts) and the plant's response to it, the
    response): the plant plays the drive once."""
    response = plant(drive)
    return frf.spectra(drive, response, rate_hz, nperseg), response


@dataclasses.dataclass(frozen=True)
class InverseDesign:
    """How the identified H becomes the iteration's filters.

    Attributes:
      band_hz: the replication band (low, high) [Hz].
      method, threshold: the regularization (``frf.regularized_inverse``).
      gain: beta, one value or one per ``gain_frequencies_hz`` (piecewise linear, constant
        beyond the ends), each in [0, ``MAX_GAIN``] (0: no correction there).
      gain_frequencies_hz: where the values of ``gain`` hold [Hz]; empty for one gain.
      coherence_min: the corrections leave the frequencies where any response's multiple
        coherence is below it as they are (0: none); in [0, 1].
    """

    band_hz: tuple[float, float] = (0.5, 30.0)
    method: str = "tikhonov"
    threshold: float = 0.05
    gain: tuple[float, ...] = (DEFAULT_GAIN,)
    gain_frequencies_hz: tuple[float, ...] = ()
    coherence_min: float = 0.0

    def __post_init__(self):
        low, high = self.band_hz
        if not (np.isfinite(low) and np.isfinite(high) and 0 < low < high):
            raise ValueError(f"band_hz = {self.band_hz!r}; allowed: 0 < low < high")
        if any(not (np.isfinite(g) and 0 <= g <= MAX_GAIN) for g in self.gain) or not self.gain:
            raise ValueError(f"gain = {self.gain!r}; allowed: values in [0, {MAX_GAIN:g}]")
        if len(self.gain) > 1 or self.gain_frequencies_hz:
            f = np.asarray(self.gain_frequencies_hz, float)
            if f.size != len(self.gain) or np.any(np.diff(f) <= 0) or np.any(f < 0):
                raise ValueError(f"gain_frequencies_hz = {self.gain_frequencies_hz!r}; allowed: increasing "
                                 f"frequencies, one per gain ({len(self.gain)})")
        if not 0 <= self.coherence_min <= 1:
            raise ValueError(f"coherence_min = {self.coherence_min!r}; allowed: 0 ... 1")
        frf.regularized_inverse(np.eye(1)[None], self.method, self.threshold)  # validates both

    def beta(self, f) -> np.ndarray:
        """beta(f) on ``f`` [Hz]."""
        if len(self.gain) == 1:
            return np.full(np.shape(f), self.gain[0])
        return np.interp(f, self.gain_frequencies_hz, self.gain)

    def coherent(self, model: frf.FRF) -> np.ndarray:
        """Per frequency of ``model`` whether every response's coherence is at least
        ``coherence_min`` (the lines the corrections act on)."""
        return np.all(model.coherence >= self.coherence_min, axis=1)

    def filters(self, model: frf.FRF) -> tuple[np.ndarray, np.ndarray]:
        """(the FIR of the band-weighted inverse, the FIR of beta(f) times it where
        ``coherent``, 0 elsewhere)."""
        inverse = frf.regularized_inverse(model.h, self.method, self.threshold)
        inverse = inverse * band_weight(model.f, self.band_hz)[:, None, None]
        return frf.fir(inverse), frf.fir(inverse * (self.beta(model.f) * self.coherent(model))[:, None, None])

    def summary(self, model: frf.FRF) -> dict:
        """In the band: the lines, those the corrections leave out (``coherent``), and the
        singular values per line at least ``threshold`` times the largest
        (``frf.singular_values_kept``: min, median, max, of min(responses, posts))."""
        band = (model.f >= self.band_hz[0]) & (model.f <= self.band_hz[1])
        kept = frf.singular_values_kept(model.h[band], self.threshold)
        return {"lines": int(np.count_nonzero(band)),
                "excluded_lines": int(np.count_nonzero(~self.coherent(model)[band])),
                "singular_values": min(model.h.shape[1:]),
                "singular_values_kept": {"min": int(kept.min()), "median": float(np.median(kept)),
                                         "max": int(kept.max())}}


@dataclasses.dataclass
class Replication:
    """What ``replicate`` did.

    Attributes:
      history: per run, ``{"iteration": k, **metrics}`` (the evaluation's mapping).
      converged_iteration: the first iteration that met the criteria, or None.
      stop: why it stopped: "converged", "iteration_limit", or the drive's or the run's
        one-line error.
      drive: the last drive played (samples, posts); None if none was.
      response: the plant's response to it (samples, channels).
      first_response: the response to x_0.
      model: the last H used (after re-identification, the updated one).
    """

    history: list
    converged_iteration: int | None
    stop: str
    drive: np.ndarray | None
    response: np.ndarray | None
    first_response: np.ndarray | None
    model: frf.FRF


def corrected(drive, update, target, response, error_weight=1.0) -> np.ndarray:
    """x_k + beta H^-1 (y_target - y_k): ``drive`` (samples, posts) corrected by ``update``
    (the FIR of ``InverseDesign.filters``) from the error of ``response`` against
    ``target`` (samples, channels), each sample's error weighted by ``error_weight``."""
    return drive + frf.apply(update, np.reshape(error_weight, (-1, 1)) * (target - response))


class PlantError(RuntimeError):
    """A run the plant could not follow (an end stop, a divergence), with its reason."""


def replicate(plant: Callable[[np.ndarray], np.ndarray], target, spectra: frf.Spectra, rate_hz: float,
              design: InverseDesign, evaluate: Callable[[np.ndarray], dict], *,
              iterations: int = 10, criteria: Criteria = Criteria(),
              condition: Callable[[np.ndarray], np.ndarray] = lambda x: x, start=None, first_gain: float = 1.0,
              error_weight=1.0, reidentify: bool = False, stop_when_met: bool = True,
              halt: Callable[[dict], str | None] = lambda metrics: None, progress: bool = False) -> Replication:
    """Iterates the drive (module docstring) of ``plant`` (drive (samples, posts) ->
    responses (samples, channels)) towards ``target`` (samples, channels) from the
    identification's ``spectra``; ``evaluate(response)`` gives each run's metrics against
    the target (``metrics.replication.Target(target, ...).metrics``, the target prepared
    once), ``condition(drive)`` the drive as played
    (ValueError if it may not be played), ``start`` a first drive instead of
    ``first_gain`` H^-1 y_target (1: the plain inverse; less starts a drive that would
    exceed the rig's limits lower, as labs do),
    ``error_weight`` (samples,) what of each sample's error the corrections use (e.g. 0
    where the conditioned drive fades in and out and cannot follow the target, so that
    the inverse's two-sided taps do not spread that error into the rest); with
    ``stop_when_met`` False it runs every iteration (``converged_iteration`` stays the
    first that met the criteria); ``halt(metrics)`` a reason to stop after a run that was
    played but must not be built on (e.g. it touched an end stop), or None."""
    from tqdm import tqdm

    if not (isinstance(iterations, int) and iterations >= 0):
        raise ValueError(f"iterations = {iterations!r}; allowed: an integer >= 0")
    target = np.asarray(target, float)
    model = frf.FRF.from_spectra(spectra)
    initial, update = design.filters(model)
    history, drive, response, first, converged, stop = [], None, None, None, None, "iteration_limit"
    with tqdm(total=iterations + 1, disable=not progress, desc="replication", unit="run") as bar:
        for k in range(iterations + 1):
            if k == 0:
                proposed = first_gain * frf.apply(initial, target) if start is None else np.asarray(start, float)
            else:
                proposed = corrected(drive, update, target, response, error_weight)
            try:
                played = condition(proposed)
                achieved = plant(played)
            except (ValueError, PlantError) as e:
                stop = f"iteration {k}: {e}"
                break
            drive, response = played, achieved
            first = achieved if k == 0 else first
            metrics = evaluate(response)
            history.append({"iteration": k, **metrics})
            bar.set_postfix(rms_error_pct=f"{max(metrics['rms_error_pct'].values()):.2f}")
            bar.update()
            reason = halt(metrics)
            if reason:
                stop = f"iteration {k}: {reason}"
                break
            if converged is None and criteria.met(metrics):
                converged, stop = k, "converged"
                if stop_when_met:
                    break
            if reidentify:
                spectra = spectra + frf.spectra(drive, response, rate_hz, model.nperseg)
                model = frf.FRF.from_spectra(spectra)
                initial, update = design.filters(model)
    return Replication(history, converged, stop, drive, response, first, model)
