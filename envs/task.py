"""The road-tracking task of the rigs (cf. a dm_control ``Task``): each episode's road,
speed and plant, the observation, the reward terms and the termination, over a leading
simulation axis.

``TrackingTask`` reads and writes the rig through ``RigPhysics`` (its accessors, and its
arrays for the native step), so the single and the vectorized Gymnasium environment (one
task over one or n simulations) and the dm_env environment of ``envs/suite.py`` compute
the same bits. The manual of what it
observes and rewards is ``FourPostEnv``'s docstring (``envs/rig_env.py``).

A step's bookkeeping after the physics (step count, tracking errors, termination, the next
references, the observation) runs natively over all simulations in one call
(``envs/task_step.py``), with the arithmetic of the NumPy expressions it stands for, on the
columns this task names (``_step_columns``, the Observation Space table):
tests/test_env_step_paths.py computes the observation from the named accessors and the
termination reasons from their documented order.
"""

from __future__ import annotations

from collections import OrderedDict

import numpy as np

from roadsim.controllers.native import REFERENCE_SIZE
from roadsim.envs.config import RigEnvConfig
from roadsim.envs.episode import Episode
from roadsim.envs.physics import RigLayout, RigPhysics
from roadsim.roads.road_profile import MPH
from roadsim.envs.task_step import REASONS, StepKernel

POSITION_SCALE = 0.01  # m: x_p in the observation
ERROR_SCALE = 1e-3  # m: tracking error and preview
VELOCITY_SCALE = 0.1  # m/s
FORCE_SCALE = 5e4  # N: load (tire) force
ACCEL_SCALE = 9.81  # m/s^2
POST_FEATURES = 7  # observation entries per post before its preview
TERMINATIONS = REASONS[1:]
"""Why an episode terminates, in checking order: a non-finite state entry, the plugin's
diverged fault bit (MuJoCo reset the state: it looks finite), its integration failure
bit, a chamber pressure outside (-0.1 p_S, 1.5 p_S), a plate past the stroke margin."""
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


def total_reward(terms: dict) -> np.ndarray | float:
    """The reward: the sum of its ``REWARD_TERMS`` (arrays by row, or one row's floats)."""
    return terms["reward_tracking"] + terms["reward_effort"]


class TrackingTask:
    """The posts track the road's wheel inputs under their inner loops, an agent adding a
    residual current per post; over ``nsim`` simulations of one ``config``.

    Per episode and simulation (``draw_episodes``, then ``start_episodes`` on the reset
    physics): the plant factors and the episode (road, speed, references) from the
    simulation's generator, in that order. Per agent step: ``before_step`` writes the
    actions as currents, the caller steps the physics, ``after_step`` advances the
    references, the running tracking error and the termination ``reasons`` (and returns
    the step's readings for ``observation``); ``observation``, ``reward_terms``,
    ``reward``, ``terminated`` and ``truncated`` then describe the new state.
    """

    def __init__(self, config: RigEnvConfig, nsim: int):
        self.config, self.nsim = config, nsim
        n = self._n = config.n_posts
        self.params = [config.nominal] * nsim  # each simulation's plant
        self._episode_steps = np.zeros(nsim, dtype=int)  # agent steps until truncation
        # per row and agent step k, each post's userdata block: t_k = k T, then x_d and its
        # three derivatives at t_k; the rows padded with their last entry (``reference``)
        self._blocks = np.zeros((nsim, config.preview + 1, n * REFERENCE_SIZE))
        self.rngs: list = [None] * nsim
        self.episodes: list = [None] * nsim
        self.road_names = np.full(nsim, "", dtype=object)  # each episode's road and speed [mph]
        self.speeds_mph = np.zeros(nsim)
        self.k = np.zeros(nsim, dtype=int)  # agent steps into the episode
        self.sq_error = np.zeros((nsim, n))  # sum of squared tracking errors [m^2]
        self.last_error = np.zeros((nsim, n))  # x_p - x_d after the last step [m], updated in place
        # the reward's normalized errors (x_p - x_d) / tracking_scale and the last actions
        self._reward_inputs = np.zeros((nsim, 2, n))
        self._reward_weights = np.array([-1.0, -config.effort_weight])
        self.reasons: list = [None] * nsim  # after the last step: a TERMINATIONS entry, or None
        self._terminated = np.zeros(nsim, dtype=bool)  # reasons[r] is not None
        self._truncated = np.zeros(nsim, dtype=bool)  # k at the episode's end, not terminated
        self._periods = np.zeros(nsim)  # agent step [s]
        # the tracking reward's normalization [m] per post
        self._tracking_scale = 1e-3 * np.asarray(config.tracking_scale_mm, dtype=float)
        i_max = config.nominal.valve.current_max
        self._action_scale = i_max if config.controller == "none" else config.residual_fraction * i_max
        self._half_stroke = 0.5 * config.nominal.stroke * (1 - config.stroke_margin)  # stroke check [m]
        # each row's lower, then upper bounds on (p_b, p_t of each post [Pa], x_p of each post
        # [m]): -0.1 p_S and -half stroke, 1.5 p_S and the half stroke (the termination checks)
        self._bounds = np.empty((nsim, 6 * n))
        self._bounds[:, 2 * n:3 * n], self._bounds[:, 5 * n:] = -self._half_stroke, self._half_stroke
        self._denominators = np.ones((nsim, self.observation_size))  # each observation entry's scale
        self._kernel = None  # the native step, made at the first read (_stepping)
        # observation_delay d: each row's readings of its last d + 1 steps, oldest first, and
        # whether it was just reset (its first observation fills the history)
        self._history = np.zeros((nsim, config.observation_delay + 1, self.observation_size))
        self._fresh = np.ones(nsim, dtype=bool)
        self._rows = np.arange(nsim)
        for r in range(nsim):
            self._set_plant(r, config.nominal)

    # -- what the agent sees and does --------------------------------------------------

    @property
    def action_scale(self) -> float:
        """Amperes per unit action: residual_fraction i_max, or i_max without inner loop."""
        return self._action_scale

    @property
    def has_inner_loop(self) -> bool:
        """Whether the posts run an inner loop (which reads the references in userdata)."""
        return self.config.controller != "none"

    @property
    def has_accelerations(self) -> bool:
        return bool(self.config.accelerations)

    @property
    def post_names(self) -> tuple[str, ...]:
        return self.config.post_names

    @property
    def observation_size(self) -> int:
        return self.config.n_posts * (POST_FEATURES + self.config.preview) + len(self.config.accelerations)

    def observation_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """(low, high) of the observation, float32: the valve current in [-1, 1] i_max (the
        plugin saturates it at the plant's i_max, which the plant draws keep), every other
        entry unbounded: plate position and pressures stay inside the stroke and the
        pressure limits only until the step that terminates, whose observation may leave
        them. With ``observation_noise`` every entry is unbounded. With
        ``observation_clip`` c every entry is clipped to [-c, c] (``observation``), its
        bounds those (the valve current's [-1, 1] without noise)."""
        clip = self.config.observation_clip
        high = np.full(self.observation_size, np.inf if clip is None else clip, dtype=np.float32)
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
            parts["vehicle_accelerations"] = slice(start, start + len(self.config.accelerations))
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
            self._set_plant(r, cfg.plant_params(factors[-1]))
            self.episodes[r] = Episode.draw(rng, road, speeds, period=1 / cfg.agent_rate_hz,
                                            lags=cfg.lags(), limits=cfg.limits, track_m=cfg.track_m,
                                            wheels=cfg.wheels, preview=cfg.preview,
                                            episode_length=cfg.episode_length, road_seed=options.get("road_seed"),
                                            road_seeds=tuple(cfg.road_seeds))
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
        self._reward_inputs[rows] = 0.0
        for r in rows:
            self.reasons[r] = None
        self._terminated[rows] = False
        self._truncated[rows] = False
        self._fresh[rows] = True
        self._write_references(physics, rows, self._blocks[rows, 0])

    def _set_plant(self, r: int, params) -> None:
        """Row r's plant: its p_S scales the load pressure (Eq 4.18) in the observation and
        bounds the pressure check."""
        self.params[r] = params
        p_s, n = params.supply_pressure, self.config.n_posts
        self._bounds[r, :2 * n], self._bounds[r, 3 * n:5 * n] = -0.1 * p_s, 1.5 * p_s
        per_post = POST_FEATURES + self.config.preview
        self._denominators[r] = _denominators(self.config, per_post, p_s)

    def reference(self, rows, offset=0, count=1) -> np.ndarray:
        """x_d [m] and its three time derivatives of each row at agent steps k + offset ..
        + count - 1, (rows, count, 4, n_posts) (count 1: (rows, 4, n_posts)); a row stepped
        past its end (a vector env's discarded step) holds the last entry."""
        rows = np.asarray(rows, dtype=int)
        blocks = self._window(rows, offset, count).reshape(rows.size, count, self.config.n_posts, REFERENCE_SIZE)
        out = blocks[..., 1:].transpose(0, 1, 3, 2)
        return out[:, 0] if count == 1 else out

    def _window(self, rows, offset: int, count: int) -> np.ndarray:
        """The reference blocks of ``rows`` at agent steps k + offset .. + count - 1, (rows,
        count, n_posts REFERENCE_SIZE), the last entry held past a row's end."""
        k = self.k[rows, None] + (offset + np.arange(count))
        return self._blocks[rows[:, None], np.minimum(k, self._blocks.shape[1] - 1)]

    def reference_blocks(self) -> np.ndarray:
        """The plugin's reference blocks of every row by agent step, a read-only view
        (nsim, longest episode + preview, n_posts REFERENCE_SIZE): at [r, k] what row r's
        userdata holds over its step k (``set_reference_blocks``; past its end the last
        entry). A reset that needs a longer table makes a new one: take the view after the
        resets."""
        view = self._blocks.view()
        view.flags.writeable = False
        return view

    def __getstate__(self) -> dict:
        return {**self.__dict__, "_kernel": None}  # holds addresses: made again on demand

    def _store_reference(self, r: int, table: np.ndarray) -> None:
        """Row r's episode references (steps, 4, n_posts) as blocks into the rows' common
        (nsim, longest + preview, n_posts REFERENCE_SIZE) table, t_k = k T beside them,
        each row padded with its last entry, so ``_window`` and the native step index all at
        once (a window clipped to the last start holds each row's last entry)."""
        held, needed = self._blocks.shape[1], len(table) + self.config.preview
        if needed > held:
            grown = np.empty((self.nsim, needed, self._blocks.shape[2]))
            grown[:, :held] = self._blocks
            grown[:, held:] = self._blocks[:, -1:]
            self._blocks = grown
        block = self._blocks[r, :len(table)].reshape(len(table), self.config.n_posts, REFERENCE_SIZE)
        block[:, :, 0] = (np.arange(len(table)) * self._periods[r])[:, None]  # t_ref = k T [s]
        block[:, :, 1:] = table.transpose(0, 2, 1)
        self._blocks[r, len(table):] = self._blocks[r, len(table) - 1]

    def _write_references(self, physics, rows, blocks) -> None:
        """The plugin's reference blocks of ``rows`` (None: all): ``blocks``, the rows'
        entries at their agent step k."""
        if self.has_inner_loop:
            physics.set_reference_blocks(blocks, rows)

    # -- one agent step -----------------------------------------------------------------

    def before_step(self, actions, physics: RigPhysics) -> None:
        """Validates (nsim, n_posts) actions in [-1, 1] and writes them as currents."""
        n = self._n
        a = np.array(actions, dtype=float)  # a copy: the caller's array is never aliased
        if a.size != self.nsim * n:
            raise ValueError(f"action of shape {a.shape}; allowed: {n} values per simulation")
        a = a.reshape(self.nsim, n)
        if np.count_nonzero(np.abs(a) <= 1.0) != a.size:  # one test for both: NaN compares False
            if not np.all(np.isfinite(a)):
                raise ValueError(f"action {a.tolist()} has non-finite entries; allowed: finite values in [-1, 1]")
            raise ValueError(f"action {a.tolist()} lies outside the action space [-1, 1]")
        self._reward_inputs[:, 1] = a
        physics.set_residuals(a * self._action_scale)

    def after_step(self, physics: RigPhysics) -> np.ndarray:
        """After the physics ran one agent period: every row's step k, tracking error
        (x_p - x_d at the new k) and its squared sum, the termination ``reasons``, the
        truncation, and the next references of the rows that go on (``task_step``). Returns
        the observations of all rows before the float32 cast (valid until the next read),
        which ``observation`` takes instead of reading again."""
        kernel = self._stepping(physics)
        if kernel.after_step(physics):
            self.reasons = [REASONS[code] for code in kernel.reasons.tolist()]
        else:
            self.reasons = [None] * self.nsim
        if self.config.observation_delay:  # the readings of the last delay + 1 steps, oldest first
            self._history[:, :-1] = self._history[:, 1:]
            self._history[:, -1] = kernel.observations
        return kernel.observations

    def observation(self, physics: RigPhysics, rows=None, readings=None) -> np.ndarray:
        """Observations of ``rows`` (None: all), (rows, observation_size) float32 (computed
        in float64; the table of ``FourPostEnv``): each entry (numerator - subtrahend) /
        scale (``_step_columns``); with ``observation_delay`` d the readings of d agent
        steps before (the episode's first reading until it has run d steps), then the
        ``observation_noise``, then the ``observation_clip``. ``readings``: what
        ``after_step`` returned, if the state has not changed since."""
        if readings is None:
            kernel = self._stepping(physics)
            kernel.observe(physics)
            readings = kernel.observations
        obs = readings if rows is None else readings[rows]
        rows = self._rows if rows is None else np.asarray(rows, dtype=int)
        if self.config.observation_delay:
            fresh = rows[self._fresh[rows]]  # just reset: the history holds this first reading
            self._history[fresh] = readings[fresh, None]
            self._fresh[fresh] = False
            obs = self._history[rows, 0]
        if self.config.observation_noise > 0:
            obs = obs + np.stack([self.rngs[r].normal(0.0, self.config.observation_noise, obs.shape[1]) for r in rows])
        obs = obs.astype(np.float32)  # a copy: the readings stay the kernel's
        if self.config.observation_clip is not None:  # after the cast, the same: it keeps the order, +-clip exact
            np.clip(obs, -self.config.observation_clip, self.config.observation_clip, out=obs)
        return obs

    def _stepping(self, physics: RigPhysics) -> StepKernel:
        """The native step for ``physics``'s layout, made once."""
        if self._kernel is None or self._kernel.layout is not physics.layout:
            self._kernel = StepKernel(physics.layout, self, *self._step_columns(physics.layout))
        return self._kernel

    def _step_columns(self, layout: RigLayout) -> tuple[list, list, list]:
        """Per observation entry, in the Observation Space table's order, its numerator and
        subtrahend as (``task_step.SOURCES`` entry, column): p_L = p_b - p_t, x_p - x_d,
        x_d(t + j T) - x_p, a - g, and x - 0 = x bit for bit where nothing is subtracted;
        "window" columns count in blocks k .. k + preview side by side; then each post's
        x_d window column (the tracking error's)."""
        n, preview = self._n, self.config.preview
        per_post = POST_FEATURES + preview

        def window(j, p, entry=1):  # x_d (entry 1) or its derivatives of post p at step k + j
            return "window", (j * n + p) * REFERENCE_SIZE + entry

        num, sub = [None] * self.observation_size, [("constant", 0)] * self.observation_size
        for p in range(n):
            b = p * per_post
            x, v = ("qpos", int(layout.qpos[p])), ("qvel", int(layout.dof[p]))
            load = ("specimen_load", p) if layout.load is None else ("sensordata", int(layout.load[p]))
            num[b:b + POST_FEATURES] = [x, v, ("plugin_state", int(layout.chambers[p, 0])), x, load,
                                        window(0, p, 2), ("sensordata", int(layout.current[p]))]
            sub[b + 2], sub[b + 3] = ("plugin_state", int(layout.chambers[p, 1])), window(0, p)
            num[b + POST_FEATURES:b + per_post] = [window(j, p) for j in range(1, preview + 1)]
            sub[b + POST_FEATURES:b + per_post] = [x] * preview
        if self.has_accelerations:
            num[n * per_post:] = [("sensordata", int(c)) for c in layout.accelerometers]
            sub[n * per_post:] = [("constant", 1)] * len(layout.accelerometers)
        return num, sub, [window(0, p)[1] for p in range(n)]

    def reward_terms(self) -> dict[str, np.ndarray]:
        """``REWARD_TERMS`` of every simulation after the last step, (nsim,) each:
        minus the mean normalized squared tracking error, minus the weighted mean squared action."""
        # both means at once, as np.mean takes them: the sum over the posts, then / n; then
        # times -1 and -effort_weight (-(w m) = m (-w) exactly: rounding is symmetric)
        terms = np.add.reduce(self._reward_inputs**2, axis=2) / self._n * self._reward_weights
        return {"reward_tracking": terms[:, 0], "reward_effort": terms[:, 1]}

    def reward(self) -> np.ndarray:
        """The reward of every simulation after the last step, (nsim,)."""
        return total_reward(self.reward_terms())

    def terminated(self) -> np.ndarray:
        return self._terminated.copy()

    def truncated(self) -> np.ndarray:
        """At the end of the road (or ``episode_length``) and not terminated, (nsim,)."""
        return self._truncated.copy()

    # -- metrics ------------------------------------------------------------------------

    def running_metrics(self, physics: RigPhysics) -> dict:
        """Running metrics of every simulation: time [s], the Euclidean position error so
        far per post [mm] (Eq 5.15), the last valve currents [A]; (nsim, ...) views of one
        new array (``StepKernel.metrics``)."""
        table, n = self._stepping(physics).metrics(physics), self._n
        return {"time": table[:, 0], "euclidean_position_error_mm": table[:, 1:1 + n],
                "valve_current_a": table[:, 1 + n:]}

    def metrics(self, physics: RigPhysics, r: int) -> dict:
        """``running_metrics`` of simulation r as a dict by post name, with its road and speed."""
        m = self.running_metrics(physics)
        episode = self.episodes[r]
        return {"time": m["time"][r].item(),
                "euclidean_position_error_mm": dict(zip(self.post_names, m["euclidean_position_error_mm"][r].tolist())),
                "valve_current_a": m["valve_current_a"][r].tolist(),
                "road": episode.road_name, "speed_mph": episode.speed / MPH}


def _denominators(config: RigEnvConfig, per_post: int, p_s: float) -> np.ndarray:
    """Each observation entry's scale (the table's units) for a plant of supply pressure
    ``p_s`` [Pa]."""
    post = [POSITION_SCALE, VELOCITY_SCALE, p_s, ERROR_SCALE, FORCE_SCALE, VELOCITY_SCALE,
            config.nominal.valve.current_max] + [ERROR_SCALE] * (per_post - POST_FEATURES)
    return np.array(post * config.n_posts + [ACCEL_SCALE] * len(config.accelerations))
