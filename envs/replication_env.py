"""The ``replicate`` task: response replication (``controllers.replication``) as a
Gymnasium env whose agent sets the gain of each iteration's drive correction per
frequency band, a learned gain schedule on top of the identified inverse H^-1.

An **episode is one replication** of a short on-road target (the bus's spindle
accelerations, ``runs.replication``) on the four-poster under PID+Delta p:

* the env identifies H once (its first ``reset``) from the random drive of
  ``roadsim replicate`` (``RigPlant.identification_drive``, ``identification_s`` long,
  seed ``identification_seed``) and keeps it: the plant is fixed;
* ``reset`` draws a target (``ReplicationTarget``: an ISO 8608 class of
  ``road_classes``, a synthesis seed in ``road_seeds``, a speed in ``speed_mph``, the
  nominal bus) or takes ``options={"target": ReplicationTarget(...)}`` (the held-out set
  ``HELDOUT``), plays x_0 = H^-1 y_target (iteration 0) and observes its error;
* each ``step`` is one correction and one rig run of the target's length:
  x_{k+1} = x_k + beta(f) H^-1 (y_target - y_k) (``replication.corrected``) with beta(f)
  from the action, a in [-1, 1] per band of ``BAND_EDGES_HZ``: beta_b = ``MAX_GAIN``
  (a_b + 1) / 2 in [0, 1.5] at the band's geometric centre, piecewise linear in f between
  the centres and constant beyond (``InverseDesign.gain_frequencies_hz``). A constant
  beta_b = 0.8 is ``roadsim replicate``'s fixed gain (tested to agree).

Observation (float32, ``channels x bands + 1``): per channel and band the rms of the
last run's error (achieved - target, without the drive's fades, ``metrics.replication``'s
gate) in the band's FFT lines over the channel's in-band target rms, clipped to
[0, ``OBSERVATION_CLIP``], then k / ``iterations``.

Reward: log(e_{k-1} / e_k), e the worst channel's rms error [% of the target's rms]
(``metrics.replication``), so that an episode's return is log(e_0 / e_last). Terminated
when every channel meets ``Criteria`` (5 %, damage ratio 0.8-1.25; ``info["met"]``) or
when a drive cannot be played (beyond the rig's limits, a divergence, an end stop:
reward log(e_{k-1} / 100 %), ``info["stop"]``); truncated after ``iterations`` corrections.
"""

from __future__ import annotations

import dataclasses

import gymnasium
import numpy as np
from gymnasium import spaces

from roadsim.assets import catalog
from roadsim.assets.vehicles import from_file
from roadsim.controllers import frf, kinds, replication
from roadsim.envs.tasks import HELDOUT_SEEDS_FROM, TRAINING_ROAD_SEEDS
from roadsim.metrics.replication import Target
from roadsim.roads import spec
from roadsim.roads.drive import TAPER_S
from roadsim.runs import replication as responses

BAND_EDGES_HZ = (0.5, 1.5, 4.0, 10.0, 30.0)
"""The action's and the observation's frequency bands [Hz], edge to edge: the
replication band 0.5-30 Hz in four (body bounce and pitch; wheel hop; above)."""

OBSERVATION_CLIP = 10.0
"""Band errors are clipped to 10 times the channel's target rms (1000 %)."""

FAILED_ERROR_PCT = 100.0
"""The worst error [%] a run that could not be played counts as in the reward."""



@dataclasses.dataclass(frozen=True)
class ReplicationTarget:
    """An on-road target: the bus (its sprung mass times ``sprung_mass_factor``: a model
    error the iteration must overcome, as ``roadsim replicate --target-vehicle``) on a
    synthesized ISO 8608 road of ``road_class`` and ``road_seed`` at ``speed_mph``."""

    road_class: str
    road_seed: int
    speed_mph: float
    sprung_mass_factor: float = 1.0

    def vehicle(self):
        """The target's vehicle model."""
        bus = catalog.vehicle("bus")
        if self.sprung_mass_factor == 1.0:
            return from_file(bus)
        return from_file(dataclasses.replace(bus, name=f"bus_sprung_x{self.sprung_mass_factor:g}",
                                             mass=self.sprung_mass_factor * bus.mass))


HELDOUT = (ReplicationTarget("A", HELDOUT_SEEDS_FROM, 45.0), ReplicationTarget("B", HELDOUT_SEEDS_FROM + 1, 35.0),
           ReplicationTarget("C", HELDOUT_SEEDS_FROM + 2, 25.0),
           ReplicationTarget("B", HELDOUT_SEEDS_FROM + 3, 35.0, sprung_mass_factor=1.2))
"""The held-out targets: classes A, B, C on the nominal bus, and a class B road made by
the bus with 20 % more sprung mass (model error)."""


class ReplicateEnv(gymnasium.Env):
    """The ``replicate`` task (module docstring).

    Args:
      controller: the posts' inner loops (``controllers.kinds``).
      target_seconds: the target's length [s] (each step is a rig run of it).
      iterations: corrections per episode.
      road_classes, road_seeds, speed_mph: what ``reset`` draws a target from (classes,
        [low, high) of synthesis seeds, [low, high] mph).
      identification_s, frf_resolution_hz, band_hz, excitation_level, identification_seed:
        the identification, as ``roadsim replicate``'s options of those names.
    """

    metadata = {"render_modes": []}

    def __init__(self, controller: str = kinds.BASELINE, target_seconds: float = 5.0, iterations: int = 5,
                 road_classes: str = "ABC", road_seeds: tuple[int, int] = TRAINING_ROAD_SEEDS,
                 speed_mph: tuple[float, float] = (20.0, 45.0), identification_s: float = 30.0,
                 frf_resolution_hz: float = 0.5, band_hz: tuple[float, float] = (BAND_EDGES_HZ[0], BAND_EDGES_HZ[-1]),
                 excitation_level: float = 0.25, identification_seed: int = 0):
        self.controller, self.target_seconds, self.iterations = controller, target_seconds, iterations
        self.road_classes, self.road_seeds, self.speed_mph = road_classes, tuple(road_seeds), tuple(speed_mph)
        self.identification_s, self.frf_resolution_hz = identification_s, frf_resolution_hz
        self.excitation_level, self.identification_seed = excitation_level, identification_seed
        self.design = replication.InverseDesign(tuple(band_hz))
        self.criteria = replication.Criteria()
        self.rig = catalog.post_rig("bus", None)
        self.names, _ = responses.channel_names("spindle_accel", self.rig.wheels)
        self.plant = responses.RigPlant(controller, self.names, rig=self.rig)
        edges = np.asarray(BAND_EDGES_HZ)
        self.band_centres_hz = tuple(np.sqrt(edges[:-1] * edges[1:]).tolist())
        bands = len(self.band_centres_hz)
        self.action_space = spaces.Box(-1.0, 1.0, (bands,), np.float32)
        self.observation_space = spaces.Box(0.0, OBSERVATION_CLIP, (len(self.names) * bands + 1,), np.float32)
        self.spectra: frf.Spectra | None = None

    def identify(self) -> frf.Spectra:
        """H's cross-spectra, identified on the first call and kept."""
        if self.spectra is None:
            drive = self.plant.identification_drive(self.identification_s, self.excitation_level, self.design.band_hz,
                                                    self.identification_seed)
            self.spectra, _ = replication.identify(self.plant, drive, responses.RATE_HZ,
                                                   frf.segment_samples(responses.RATE_HZ, self.frf_resolution_hz))
            self.model = frf.FRF.from_spectra(self.spectra)
            self.initial, _ = self.design.filters(self.model)
        return self.spectra

    def gains(self, action) -> tuple[float, ...]:
        """beta per band of ``action`` (module docstring)."""
        a = np.clip(np.asarray(action, float), -1.0, 1.0)
        return tuple((replication.MAX_GAIN * (a + 1.0) / 2.0).tolist())

    def target_response(self, target: ReplicationTarget) -> np.ndarray:
        """The target's channels (samples, channels) at ``RATE_HZ``, as ``roadsim replicate``
        makes them for ``--target onroad:iso8608:<class>:<seed>``."""
        vehicle = target.vehicle()
        length = spec.synthesized_road_length_m(vehicle, target.speed_mph, self.target_seconds)
        road = spec.resolve(spec.parse(f"iso8608:{target.road_class}"), seed=target.road_seed, length_m=length,
                            track_m=spec.front_track_m(vehicle))
        history, _ = responses.road_target(road.source, target.speed_mph, self.names, self.target_seconds, vehicle)
        return history.data

    def _play(self, drive) -> tuple[dict | None, str | None]:
        """(metrics of the run of ``drive``, None) or (None, why it could not be played)."""
        try:
            played = self.plant.condition(drive)
            achieved = self.plant(played)
        except (ValueError, replication.PlantError) as e:
            return None, str(e)
        stops = [w for w, f in self.plant.faults.items() if f["end_stop_s"]]
        self.drive, self.response = played, achieved
        metrics = self.compared.metrics(achieved)
        return metrics, f"end-stop contact at {' '.join(stops)}" if stops else None

    def _observation(self) -> np.ndarray:
        error = np.fft.rfft(self.compared.weight * (self.response - self.target), axis=0)
        f = np.fft.rfftfreq(self.target.shape[0], 1.0 / responses.RATE_HZ)
        kept = np.count_nonzero(self.compared.kept)
        bands = [np.sqrt(2.0 * np.sum(np.abs(error[(f >= lo) & (f < hi)]) ** 2, axis=0) / (self.target.shape[0] * kept))
                 / self.compared.rms for lo, hi in zip(BAND_EDGES_HZ[:-1], BAND_EDGES_HZ[1:])]
        obs = np.clip(np.stack(bands, axis=1).ravel(), 0.0, OBSERVATION_CLIP)
        return np.append(obs, self.k / self.iterations).astype(np.float32)

    def _info(self, metrics: dict | None, stop: str | None) -> dict:
        out = {"iteration": self.k, "worst_rms_error_pct": self.worst, "met": False, "stop": stop}
        if metrics is not None:
            out.update(metrics, met=self.criteria.met(metrics))
        return out

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.identify()
        given = (options or {}).get("target")
        metrics, stop = None, None
        while metrics is None:  # a drawn target whose first drive cannot be played is drawn again
            target = given or ReplicationTarget(
                self.road_classes[int(self.np_random.integers(len(self.road_classes)))],
                int(self.np_random.integers(*self.road_seeds)), float(self.np_random.uniform(*self.speed_mph)))
            self.target_spec, self.target = target, self.target_response(target)
            self.compared = Target(self.target, self.names, responses.RATE_HZ, self.design.band_hz, TAPER_S)
            self.k = 0
            metrics, stop = self._play(frf.apply(self.initial, self.target))
            if metrics is None and given is not None:
                raise ValueError(f"target {target}: its first drive H^-1 y_target cannot be played: {stop}")
        self.worst = max(metrics["rms_error_pct"].values())
        return self._observation(), self._info(metrics, stop)

    def step(self, action):
        design = dataclasses.replace(self.design, gain=self.gains(action), gain_frequencies_hz=self.band_centres_hz)
        _, update = design.filters(self.model)
        self.k += 1
        previous = self.worst
        metrics, stop = self._play(replication.corrected(self.drive, update, self.target, self.response,
                                                         self.compared.weight[:, 0]))
        if metrics is None:
            self.worst = FAILED_ERROR_PCT
            return self._observation(), float(np.log(previous / FAILED_ERROR_PCT)), True, False, self._info(None, stop)
        self.worst = max(metrics["rms_error_pct"].values())
        info = self._info(metrics, stop)
        terminated = info["met"] or stop is not None
        return (self._observation(), float(np.log(previous / self.worst)), terminated,
                not terminated and self.k >= self.iterations, info)
