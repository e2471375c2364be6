"""The road-tracking task of the rigs (cf. a dm_control ``Task``): each episode's road,
speed and plant, the observation, the reward terms and the termination, in NumPy over a
leading simulation axis.

``TrackingTask`` reads and writes the rig only through ``RigPhysics``'s accessors, so the
single and the vectorized Gymnasium environment (one task over one or n simulations) and
the dm_env environment of ``envs/suite.py`` compute the same bits. The manual of what it
observes and rewards is ``FourPostEnv``'s docstring (``envs/rig_env.py``).
"""

from __future__ import annotations

from collections import OrderedDict

import numpy as np

from roadsim.envs.config import RigEnvConfig
from roadsim.envs.episode import Episode
from roadsim.envs.physics import ACCELERATIONS, RigPhysics
from roadsim.envs.road_profile import MPH, WHEELS
from roadsim.hydraulics import schema

POSITION_SCALE = 0.01  # m: x_p in the observation
ERROR_SCALE = 1e-3  # m: tracking error and preview
VELOCITY_SCALE = 0.1  # m/s
FORCE_SCALE = 5e4  # N: load (tire) force
ACCEL_SCALE = 9.81  # m/s^2
POST_FEATURES = 7  # observation entries per post before its preview
TERMINATIONS = ("stroke", "non_finite", "pressure", "integration_failure", "diverged")
_DIVERGED = schema.FAULTS["diverged"][0]  # the plugin's fault bit, kept across MuJoCo's reset
_INTEGRATION = schema.FAULTS["integration_failure"][0]
_CHECKED_REASONS = ("non_finite", "diverged", "integration_failure", "pressure", "stroke")  # checking order
REWARD_TERMS = ("reward_tracking", "reward_effort")
"""The reward's terms, each also in ``info``; they sum to the reward."""


def checked_actions(actions, shape: tuple) -> np.ndarray:
    """``actions`` as an array of exactly ``shape`` and a real dtype (float or integer);
    ValueError for another shape, bool, complex or object. Range and finiteness are
    checked by ``TrackingTask.before_step``."""
    a = np.asarray(actions)
    if a.dtype.kind not in "iuf":
        raise ValueError(f"action of dtype {a.dtype}; allowed: real numbers (float or integer) in [-1, 1]")
    if a.shape != tuple(shape):
        raise ValueError(f"action of shape {a.shape}; allowed: {tuple(shape)}")
    return a


def total_reward(terms: dict[str, np.ndarray]) -> np.ndarray:
    """The reward: the sum of its ``REWARD_TERMS``."""
    return terms["reward_tracking"] + terms["reward_effort"]


class TrackingTask:
    """The posts track the road's wheel inputs under their inner loops, an agent adding a
    residual current per post; over ``nsim`` simulations of one ``config``.

    Per episode and simulation (``draw_episodes``, then ``start_episodes`` on the reset
    physics): the plant factors and the episode (road, speed, references) from the
    simulation's generator, in that order. Per agent step: ``before_step`` writes the
    actions as currents, the caller steps the physics, ``after_step`` advances the
    references, the running tracking error and the termination ``reasons``; ``observation``,
    ``reward_terms``, ``reward``, ``terminated`` and ``truncated`` then describe the new state.
    """

    def __init__(self, config: RigEnvConfig, nsim: int):
        self.config, self.nsim = config, nsim
        n = config.n_posts
        self.params = [config.nominal] * nsim  # each simulation's plant
        self._supply_pressures = np.full(nsim, config.nominal.supply_pressure)  # its p_S [Pa]
        self._episode_steps = np.zeros(nsim, dtype=int)  # agent steps until truncation
        self._periods = np.zeros(nsim)  # agent step [s]
        self._references = np.zeros((nsim, 1, 4, n))  # the episodes' references, padded (reference)
        self.rngs: list = [None] * nsim
        self.episodes: list = [None] * nsim
        self.road_names = np.full(nsim, "", dtype=object)  # each episode's road and speed [mph]
        self.speeds_mph = np.zeros(nsim)
        self.k = np.zeros(nsim, dtype=int)  # agent steps into the episode
        self.sq_error = np.zeros((nsim, n))  # sum of squared tracking errors [m^2]
        self.last_error = np.zeros((nsim, n))  # x_p - x_d after the last step [m]
        self.last_action = np.zeros((nsim, n))
        self.reasons: list = [None] * nsim  # after the last step: a TERMINATIONS entry, or None
        self._terminated = np.zeros(nsim, dtype=bool)  # reasons[r] is not None
        # the tracking reward's normalization [m] per post
        self._tracking_scale = 1e-3 * np.asarray(config.tracking_scale_mm, dtype=float)

    # -- what the agent sees and does --------------------------------------------------

    @property
    def action_scale(self) -> float:
        """Amperes per unit action: residual_fraction i_max, or i_max without inner loop."""
        i_max = self.config.nominal.valve.current_max
        return i_max if self.config.controller == "none" else self.config.residual_fraction * i_max

    @property
    def has_accelerations(self) -> bool:
        return self.config.vehicle_accelerations and self.config.rig == "four_post"

    @property
    def post_names(self) -> tuple[str, ...]:
        return WHEELS if self.config.rig == "four_post" else ("piston",)

    @property
    def observation_size(self) -> int:
        return self.config.n_posts * (POST_FEATURES + self.config.preview) + (
            len(ACCELERATIONS) if self.has_accelerations else 0)

    def observation_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """(low, high) of the observation, float32: the valve current in [-1, 1] i_max (the
        plugin saturates it at the plant's i_max, which the plant draws keep), every other
        entry unbounded: plate position and pressures stay inside the stroke and the
        pressure limits only until the step that terminates, whose observation may leave
        them. With ``observation_noise`` every entry is unbounded."""
        high = np.full(self.observation_size, np.inf, dtype=np.float32)
        if self.config.observation_noise == 0:
            per_post = POST_FEATURES + self.config.preview
            high[[p * per_post + 6 for p in range(self.config.n_posts)]] = 1.0
        return -high, high

    def observation_parts(self) -> OrderedDict:
        """Named parts of the observation vector, in order: {name: slice}: each post's
        entries (``post_fl``, ... or ``piston``), then ``vehicle_accelerations``."""
        per_post = POST_FEATURES + self.config.preview
        parts = OrderedDict()
        for i, name in enumerate(self.post_names):
            parts[name if name == "piston" else f"post_{name.lower()}"] = slice(i * per_post, (i + 1) * per_post)
        if self.has_accelerations:
            start = self.config.n_posts * per_post
            parts["vehicle_accelerations"] = slice(start, start + len(ACCELERATIONS))
        return parts

    # -- episodes -----------------------------------------------------------------------

    def draw_episodes(self, rows, rngs, options: dict | None = None) -> list[dict]:
        """Draws each row's plant factors and episode from its generator (``options``:
        ``episode.parse_options``'s, replacing the config's road and speed); returns the
        factors (``RigEnvConfig.plant_factors``) for the caller to build the plant."""
        cfg = self.config
        options = options or {}
        road, speeds = options.get("road", cfg.road), options.get("speed_mph", cfg.speeds)
        factors = []
        for r, rng in zip(rows, rngs):
            self.rngs[r] = rng
            factors.append(cfg.plant_factors(rng))
            self.params[r] = cfg.plant_params(factors[-1])
            self._supply_pressures[r] = self.params[r].supply_pressure
            self.episodes[r] = Episode.draw(rng, road, speeds, period=1 / cfg.agent_rate_hz,
                                            wheelbase=cfg.wheelbase, wheels=cfg.wheels, preview=cfg.preview,
                                            episode_length=cfg.episode_length, road_seed=options.get("road_seed"))
            self.road_names[r], self.speeds_mph[r] = self.episodes[r].road_name, self.episodes[r].speed / MPH
            self._episode_steps[r] = self.episodes[r].steps
            self._periods[r] = self.episodes[r].period
            self._store_reference(r, self.episodes[r].reference)
        return factors

    def start_episodes(self, physics: RigPhysics, rows) -> None:
        """Starts ``rows``, just reset to the model's rest keyframe (the plugin's reset put
        each spool where its rest current holds it), with the first references: without an
        inner loop ``ctrl`` holds the rest currents, else the residuals are zero. The caller
        runs the forward pass."""
        cfg = self.config
        rows = np.asarray(rows, dtype=int)
        if cfg.controller == "none":
            physics.set_residuals(physics.rest_currents()[rows], rows)
        else:
            physics.set_residuals(np.zeros((rows.size, cfg.n_posts)), rows)
        self.k[rows] = 0
        self.sq_error[rows] = 0.0
        self.last_error[rows] = 0.0
        self.last_action[rows] = 0.0
        for r in rows:
            self.reasons[r] = None
        self._terminated[rows] = False
        self._write_references(physics, rows)

    def reference(self, rows, offset=0, count=1) -> np.ndarray:
        """x_d [m] and its three time derivatives of each row at agent steps k + offset ..
        + count - 1, (rows, count, 4, n_posts) (count 1: (rows, 4, n_posts)); a row stepped
        past its end (a vector env's discarded step) holds the last entry."""
        rows = np.asarray(rows, dtype=int)
        k = self.k[rows, None] + offset + np.arange(count)
        out = self._references[rows[:, None], np.minimum(k, self._references.shape[1] - 1)]
        return out[:, 0] if count == 1 else out

    def _store_reference(self, r: int, table: np.ndarray) -> None:
        """Row r's episode references into the rows' common (nsim, longest, 4, n_posts)
        table, each row padded with its last entry, so ``reference`` indexes all at once."""
        held = self._references.shape[1]
        if len(table) > held:
            grown = np.empty((self.nsim, len(table)) + table.shape[1:])
            grown[:, :held] = self._references
            grown[:, held:] = self._references[:, -1:]
            self._references = grown
        self._references[r, :len(table)] = table
        self._references[r, len(table):] = table[-1]

    def _write_references(self, physics, rows, reference=None):
        """The plugin's reference blocks of ``rows`` at their agent step k (``reference``:
        those entries, if already looked up)."""
        if self.config.controller == "none" or len(rows) == 0:
            return
        t = self.k[rows] * self._periods[rows]
        physics.set_references(t, self.reference(rows) if reference is None else reference, rows)

    # -- one agent step -----------------------------------------------------------------

    def before_step(self, actions, physics: RigPhysics) -> None:
        """Validates (nsim, n_posts) actions in [-1, 1] and writes them as currents."""
        n = self.config.n_posts
        a = np.array(actions, dtype=float)  # a copy: the caller's array is never aliased
        if a.size != self.nsim * n:
            raise ValueError(f"action of shape {a.shape}; allowed: {n} values per simulation")
        a = a.reshape(self.nsim, n)
        if not (np.abs(a) <= 1.0).all():  # one test for both: NaN compares False
            if not np.all(np.isfinite(a)):
                raise ValueError(f"action {a.tolist()} has non-finite entries; allowed: finite values in [-1, 1]")
            raise ValueError(f"action {a.tolist()} lies outside the action space [-1, 1]")
        self.last_action = a
        physics.set_residuals(a * self.action_scale, np.arange(self.nsim))

    def after_step(self, physics: RigPhysics) -> None:
        """After the physics ran one agent period: the tracking errors, the termination
        reasons, and the next references of the simulations that go on."""
        self.k += 1
        rows = np.arange(self.nsim)
        reference = self.reference(rows)
        self.last_error = physics.plate_positions() - reference[:, 0]
        self.sq_error += self.last_error**2
        self.reasons, self._terminated = self._termination_reasons(physics)
        live = ~(self._terminated | self.truncated())
        self._write_references(physics, rows[live], reference[live])

    def observation(self, physics: RigPhysics, rows=None) -> np.ndarray:
        """Observations of ``rows`` (None: all), (rows, observation_size) float32 (computed
        in float64; the table of ``FourPostEnv``)."""
        cfg = self.config
        every = rows is None  # then the readings are taken whole, not indexed by rows
        rows = np.arange(self.nsim) if every else np.asarray(rows, dtype=int)
        pick = slice(None) if every else rows
        x = physics.plate_positions()[pick]
        window = self.reference(rows, 0, cfg.preview + 1)  # (rows, 1 + preview, 4, n)
        p_s = self._supply_pressures[pick][:, None]
        n, per_post = cfg.n_posts, POST_FEATURES + cfg.preview
        accelerations = len(ACCELERATIONS) if self.has_accelerations else 0
        obs = np.empty((rows.size, n * per_post + accelerations))  # filled in place, the table's order
        post = obs[:, :n * per_post].reshape(rows.size, n, per_post)
        np.divide(x, POSITION_SCALE, out=post[:, :, 0])
        np.divide(physics.plate_velocities()[pick], VELOCITY_SCALE, out=post[:, :, 1])
        np.divide(physics.load_pressures()[pick], p_s, out=post[:, :, 2])
        np.divide(x - window[:, 0, 0], ERROR_SCALE, out=post[:, :, 3])
        np.divide(physics.load_forces()[pick], FORCE_SCALE, out=post[:, :, 4])
        np.divide(window[:, 0, 1], VELOCITY_SCALE, out=post[:, :, 5])
        np.divide(physics.valve_currents()[pick], cfg.nominal.valve.current_max, out=post[:, :, 6])
        np.divide((window[:, 1:, 0] - x[:, None]).transpose(0, 2, 1), ERROR_SCALE, out=post[:, :, POST_FEATURES:])
        if accelerations:
            np.divide(physics.vehicle_accelerations()[pick], ACCEL_SCALE, out=obs[:, n * per_post:])
        if cfg.observation_noise > 0:
            obs = obs + np.stack([self.rngs[r].normal(0.0, cfg.observation_noise, obs.shape[1]) for r in rows])
        return obs.astype(np.float32)

    def reward_terms(self) -> dict[str, np.ndarray]:
        """``REWARD_TERMS`` of every simulation after the last step, (nsim,) each:
        minus the mean normalized squared tracking error, minus the weighted mean squared action."""
        n = self.config.n_posts  # the means as np.mean takes them: the sum, then / n
        tracking = np.add.reduce((self.last_error / self._tracking_scale) ** 2, axis=1) / n
        return {"reward_tracking": -tracking,
                "reward_effort": -(self.config.effort_weight * (np.add.reduce(self.last_action**2, axis=1) / n))}

    def reward(self) -> np.ndarray:
        """The reward of every simulation after the last step, (nsim,)."""
        return total_reward(self.reward_terms())

    def _termination_reasons(self, physics: RigPhysics) -> tuple[list, np.ndarray]:
        """Each row's first reason in this order, or None: non-finite state, diverged
        (MuJoCo reset the state: it looks finite), integration failure, pressure outside
        (-0.1 p_S, 1.5 p_S), piston past the stroke margin; and the rows that ended, (nsim,).
        Checked over all rows at once."""
        faults = physics.faults()
        p = physics.chamber_pressures()
        p_s = self._supply_pressures[:, None, None]
        half = 0.5 * self.config.nominal.stroke * (1 - self.config.stroke_margin)
        checks = [~physics.state_is_finite(), np.any(faults & _DIVERGED, axis=1),
                  np.any(faults & _INTEGRATION, axis=1),
                  np.any((p < -0.1 * p_s) | (p > 1.5 * p_s), axis=(1, 2)),
                  np.any(np.abs(physics.plate_positions()) > half, axis=1)]
        out = [None] * self.nsim
        ended = checks[0] | checks[1] | checks[2] | checks[3] | checks[4]
        if ended.any():
            checks = np.stack(checks)
            for r in np.flatnonzero(ended):
                out[r] = _CHECKED_REASONS[int(np.argmax(checks[:, r]))]
        return out, ended

    def terminated(self) -> np.ndarray:
        return self._terminated.copy()

    def truncated(self) -> np.ndarray:
        """At the end of the road (or ``episode_length``) and not terminated, (nsim,)."""
        return ~self._terminated & (self.k >= self._episode_steps)

    # -- metrics ------------------------------------------------------------------------

    def running_metrics(self, physics: RigPhysics) -> dict:
        """Running metrics of every simulation: time [s], the Euclidean position error so
        far per post [mm] (Eq 5.15), the last valve currents [A]; arrays with a leading axis."""
        return {"time": self.k * self._periods,
                "euclidean_position_error_mm": 1e3 * np.sqrt(self.sq_error / np.maximum(self.k, 1)[:, None]),
                "valve_current_a": physics.valve_currents()}

    def metrics(self, physics: RigPhysics, r: int) -> dict:
        """``running_metrics`` of simulation r as a dict by post name, with its road and speed."""
        m = self.running_metrics(physics)
        episode = self.episodes[r]
        return {"time": float(m["time"][r]),
                "euclidean_position_error_mm": dict(zip(self.post_names, m["euclidean_position_error_mm"][r].tolist())),
                "valve_current_a": m["valve_current_a"][r].tolist(),
                "road": episode.road_name, "speed_mph": episode.speed / MPH}
