"""The road-tracking task of the rigs (cf. a dm_control ``Task``): each episode's road,
speed and plant, the observation, the reward terms and the termination, in NumPy over a
leading simulation axis.

``TrackingTask`` reads and writes the rig only through ``RigPhysics``'s accessors, so the
single and the vectorized Gymnasium environment (one task over one or n simulations) and
the dm_env environment of ``envs/suite.py`` compute the same bits. The manual of what it
observes and rewards is ``FourPostEnv``'s docstring (``envs/rig_env.py``).

A step reads the rig once: ``RigPhysics.readings`` (qpos, qvel, plugin state and sensors
side by side) with the reference window beside it, and one gather of its columns
(``_Gather``) gives the observation, the tracking errors and what the termination tests
check, over all simulations at once, each entry with the arithmetic of the accessors
(tests/test_env_step_paths.py computes the observation from them). The step reads into
buffers made once and takes their parts as views; its termination tests are one test per
kind over all simulations, and only when one fails the table of every test names each
row's reason (the same test file checks the two against each other).
"""

from __future__ import annotations

from collections import OrderedDict

import numpy as np

from roadsim.controllers.native import REFERENCE_SIZE
from roadsim.envs.config import RigEnvConfig
from roadsim.envs.episode import Episode
from roadsim.envs.physics import ACCELERATIONS, RigLayout, RigPhysics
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
_FAULT_BITS = np.array([[_DIVERGED], [_INTEGRATION]])  # the fault bits of diverged and integration_failure
_ENDING_FAULTS = _DIVERGED | _INTEGRATION  # either bit ends the episode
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
        self._window_view = None  # _windows, made from _blocks on demand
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
        # [m]): -0.1 p_S and -half stroke, 1.5 p_S and the half stroke; they ride in the step's
        # source rows (_Gather), for _termination_reasons
        self._bounds = np.empty((nsim, 6 * n))
        self._bounds[:, 2 * n:3 * n], self._bounds[:, 5 * n:] = -self._half_stroke, self._half_stroke
        self._denominators = np.ones((nsim, self.observation_size))  # each observation entry's scale
        self._gather = None  # the step's reading columns, made at the first step (_Gather)
        self._rows = np.arange(nsim)
        for r in range(nsim):
            self._set_plant(r, config.nominal)

    # -- what the agent sees and does --------------------------------------------------

    @property
    def action_scale(self) -> float:
        """Amperes per unit action: residual_fraction i_max, or i_max without inner loop."""
        return self._action_scale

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
            self._set_plant(r, cfg.plant_params(factors[-1]))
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
        self._reward_inputs[rows] = 0.0
        for r in rows:
            self.reasons[r] = None
        self._terminated[rows] = False
        self._truncated[rows] = False
        self._write_references(physics, rows, self._blocks[rows, 0])

    def _set_plant(self, r: int, params) -> None:
        """Row r's plant: its p_S scales the load pressure (Eq 4.18) in the observation and
        bounds the pressure check."""
        self.params[r] = params
        p_s, n = params.supply_pressure, self.config.n_posts
        self._bounds[r, :2 * n], self._bounds[r, 3 * n:5 * n] = -0.1 * p_s, 1.5 * p_s
        per_post = POST_FEATURES + self.config.preview
        self._denominators[r] = _Gather.denominators(self.config, per_post, self.has_accelerations, p_s)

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

    def _windows(self) -> np.ndarray:
        """A (nsim, steps, (1 + preview) n_posts REFERENCE_SIZE) view of ``_blocks``: at [r,
        k] row r's blocks k .. k + preview side by side (the table is padded by the
        preview, so a start clipped to its last k holds each row's last entry, as
        ``_window`` does)."""
        if self._window_view is None:
            b, span = self._blocks, self.config.preview + 1
            self._window_view = np.lib.stride_tricks.as_strided(
                b, (b.shape[0], b.shape[1] - span + 1, span * b.shape[2]), b.strides, writeable=False)
        return self._window_view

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
        return {**self.__dict__, "_window_view": None, "_gather": None}  # views, made again on demand

    def _store_reference(self, r: int, table: np.ndarray) -> None:
        """Row r's episode references (steps, 4, n_posts) as blocks into the rows' common
        (nsim, longest + preview, n_posts REFERENCE_SIZE) table, t_k = k T beside them,
        each row padded with its last entry, so ``_window`` and ``_windows`` index all at
        once."""
        held, needed = self._blocks.shape[1], len(table) + self.config.preview
        if needed > held:
            grown = np.empty((self.nsim, needed, self._blocks.shape[2]))
            grown[:, :held] = self._blocks
            grown[:, held:] = self._blocks[:, -1:]
            self._blocks, self._window_view = grown, None
        block = self._blocks[r, :len(table)].reshape(len(table), self.config.n_posts, REFERENCE_SIZE)
        block[:, :, 0] = (np.arange(len(table)) * self._periods[r])[:, None]  # t_ref = k T [s]
        block[:, :, 1:] = table.transpose(0, 2, 1)
        self._blocks[r, len(table):] = self._blocks[r, len(table) - 1]

    def _write_references(self, physics, rows, blocks) -> None:
        """The plugin's reference blocks of ``rows`` (None: all): ``blocks``, the rows'
        entries at their agent step k."""
        if self.config.controller != "none":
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

    def after_step(self, physics: RigPhysics) -> tuple[np.ndarray, np.ndarray]:
        """After the physics ran one agent period: the tracking errors, the termination
        reasons, and the next references of the simulations that go on. Returns the
        observation's readings, its numerators and subtrahends of all rows (valid until
        the next read), which ``observation`` takes instead of reading them again."""
        self.k += 1
        self._read(physics)
        g = self._gather
        np.subtract(g.got_x, g.got_x_d, out=self.last_error)
        self.sq_error += self.last_error**2
        np.divide(self.last_error, self._tracking_scale, out=self._reward_inputs[:, 0])
        self.reasons, self._terminated = self._termination_reasons(g.state, g.got_faults.astype(int), g.got_low_sides,
                                                                   g.got_high_sides)
        at_end = self.k >= self._episode_steps
        ended = self._terminated | at_end
        if np.count_nonzero(ended):
            self._truncated = at_end & ~self._terminated
            live = ~ended
            self._write_references(physics, np.flatnonzero(live), g.next_blocks[live])
        else:
            self._truncated = at_end  # all False
            self._write_references(physics, None, g.next_blocks)
        return g.got_numerators, g.got_subtrahends

    def observation(self, physics: RigPhysics, rows=None, readings=None) -> np.ndarray:
        """Observations of ``rows`` (None: all), (rows, observation_size) float32 (computed
        in float64; the table of ``FourPostEnv``): each entry (numerator - subtrahend) /
        scale, its two readings gathered at once (``_Gather``). ``readings``: what
        ``after_step`` returned (all rows), if the state has not changed since."""
        if readings is None:
            self._read(physics)
            readings = self._gather.got_numerators, self._gather.got_subtrahends
        numerators, subtrahends = readings
        scale = self._denominators
        if rows is not None:  # entry by entry: the same bits as a read of these rows alone
            rows = np.asarray(rows, dtype=int)
            numerators, subtrahends, scale = numerators[rows], subtrahends[rows], scale[rows]
        obs = (numerators - subtrahends) / scale
        if self.config.observation_noise > 0:
            rows = self._rows if rows is None else rows
            obs = obs + np.stack([self.rngs[r].normal(0.0, self.config.observation_noise, obs.shape[1]) for r in rows])
        return obs.astype(np.float32)

    def _read(self, physics: RigPhysics) -> tuple[np.ndarray, np.ndarray]:
        """(every row's source, into the gather's buffer: ``physics.readings`` with the
        reference window k .. k + preview, the constants 0 and g, a specimen's load force and
        the rows' bounds after them; its ``_Gather.index`` columns, into the other buffer)."""
        g = self._gathering(physics)
        windows = self._windows()
        k = np.minimum(self.k, windows.shape[1] - 1)
        extra = (windows[self._rows, k], g.constants) + ((physics.load_forces(),) if g.specimen else ()) + (
            self._bounds,)
        source = physics.readings(*extra, out=g.source)
        return source, np.take(source, g.index, axis=1, out=g.got)

    def _gathering(self, physics: RigPhysics) -> "_Gather":
        """The step's columns for ``physics``'s layout, made once."""
        if self._gather is None or self._gather.layout is not physics.layout:
            self._gather = _Gather(physics.layout, self.config, self.has_accelerations, self.nsim)
        return self._gather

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

    def _termination_reasons(self, state, faults, low, high) -> tuple[list, np.ndarray]:
        """Each row's first reason in this order, or None: non-finite state, diverged
        (MuJoCo reset the state: it looks finite), integration failure, pressure outside
        (-0.1 p_S, 1.5 p_S), piston past the stroke margin; and the rows that ended, (nsim,).
        From each row's state (qpos, qvel, plugin_state side by side), fault bitmasks
        (nsim, n_posts) and the ordered pairs ``low`` = [lower bounds | checked] and ``high``
        = [checked | upper bounds], (nsim, 6 n_posts), ``checked`` its chamber pressures
        p_b, p_t and plate positions x_p per post: a bound is crossed where low > high (|x_p|
        > half stroke as x_p outside +-half stroke). Most steps end no row, which one test
        per kind over all rows shows (every state entry finite, no ending fault bit, no
        bound crossed); otherwise ``_reasons_by_table`` names them."""
        if (np.count_nonzero(np.isfinite(state)) == state.size and not np.count_nonzero(faults & _ENDING_FAULTS)
                and not np.count_nonzero(np.greater(low, high))):
            return [None] * self.nsim, np.zeros(self.nsim, dtype=bool)
        return self._reasons_by_table(state, faults, low, high)

    def _reasons_by_table(self, state, faults, low, high) -> tuple[list, np.ndarray]:
        """``_termination_reasons`` from every test as a column of one table: one reduction
        finds the rows that ended, a row's reason is the first of its failed columns'."""
        n, columns = self._n, state.shape[1]
        failed = np.empty((self.nsim, columns + 8 * n), dtype=bool)
        np.logical_not(np.isfinite(state), out=failed[:, :columns])
        np.not_equal(faults[:, None, :] & _FAULT_BITS, 0, out=failed[:, columns:columns + 2 * n].reshape(-1, 2, n))
        np.greater(low, high, out=failed[:, columns + 2 * n:])
        ended = np.logical_or.reduce(failed, axis=1)
        # each column's reason: state, diverged, integration, then below and above bounds for
        # p_b, p_t (pressure) and x_p (stroke)
        reason = np.repeat([0, 1, 2, 3, 3, 4, 3, 3, 4], [columns] + [n] * 8)
        out = [None] * self.nsim
        for r in np.flatnonzero(ended):
            out[r] = _CHECKED_REASONS[int(reason[failed[r]].min())]
        return out, ended

    def terminated(self) -> np.ndarray:
        return self._terminated.copy()

    def truncated(self) -> np.ndarray:
        """At the end of the road (or ``episode_length``) and not terminated, (nsim,)."""
        return self._truncated.copy()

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
        return {"time": m["time"][r].item(),
                "euclidean_position_error_mm": dict(zip(self.post_names, m["euclidean_position_error_mm"][r].tolist())),
                "valve_current_a": m["valve_current_a"][r].tolist(),
                "road": episode.road_name, "speed_mph": episode.speed / MPH}


class _Gather:
    """Where a step finds what it reads: columns of a source row, ``RigPhysics.readings``
    ([qpos | qvel | plugin_state | sensordata]) followed by the reference window (blocks k
    .. k + preview, ``TrackingTask._windows``), the constants 0 and g, a specimen's load
    forces (``specimen``; a tire's is a sensor) and the row's bounds (``TrackingTask._bounds``).
    ``index`` takes, in one gather, the observation's numerators and subtrahends (entry =
    (numerator - subtrahend) / scale: p_L = p_b - p_t, x_p - x_d, x_d(t + j T) - x_p, a - g,
    and x - 0 = x bit for bit where nothing is subtracted), then the lower bounds, p_b, p_t
    and x_p of each post and the upper bounds (inside the bounds the first two thirds lie
    entry by entry at or below the last two), the fault words and x_d; ``blocks`` are the
    source columns of the reference blocks at k. A step reads all rows into the buffers ``source`` and ``got`` (``TrackingTask._read``)
    and takes their parts (``state``, ``next_blocks``, ``got_x``, ...) as views made once."""

    def __init__(self, layout: RigLayout, config: RigEnvConfig, has_accelerations: bool, nsim: int):
        n, preview = config.n_posts, config.preview
        per_post = POST_FEATURES + preview
        c = layout.columns
        start = sum(layout.sizes)  # the window's first column
        zero = start + (preview + 1) * n * REFERENCE_SIZE
        self.layout, self.finite, self.specimen = layout, layout.finite_columns, "load" not in c
        self.blocks = slice(start, start + n * REFERENCE_SIZE)
        self.constants = np.tile([0.0, layout.gravity], (nsim, 1))
        load = np.arange(zero + 2, zero + 2 + n) if self.specimen else c["load"]
        bounds = zero + 2 + (n if self.specimen else 0)  # the lower, then the upper bounds

        def window(j, p, entry=1):  # x_d (entry 1) or its derivatives of post p at step k + j
            return start + (j * n + p) * REFERENCE_SIZE + entry

        size = n * per_post + (len(ACCELERATIONS) if has_accelerations else 0)
        num, sub = np.empty(size, dtype=int), np.full(size, zero)
        for p in range(n):  # the Observation Space table's order
            b = p * per_post
            num[b:b + POST_FEATURES] = (c["x"][p], c["v"][p], c["p_b"][p], c["x"][p], load[p], window(0, p, 2),
                                        c["current"][p])
            sub[b + 2], sub[b + 3] = c["p_t"][p], window(0, p)
            num[b + POST_FEATURES:b + per_post] = [window(j, p) for j in range(1, preview + 1)]
            sub[b + POST_FEATURES:b + per_post] = c["x"][p]
        if has_accelerations:
            num[n * per_post:], sub[n * per_post:] = c["accelerations"], zero + 1
        x_d = [window(0, p) for p in range(n)]
        self.index = np.concatenate((num, sub, np.arange(bounds, bounds + 3 * n), c["p_b"], c["p_t"], c["x"],
                                     np.arange(bounds + 3 * n, bounds + 6 * n), c["faults"], x_d))
        ends = np.cumsum([0, size, size, 9 * n, n, n])
        self.numerators, self.subtrahends, ordered, self.faults, self.x_d = (
            slice(a, b) for a, b in zip(ends[:-1], ends[1:]))
        self.x = slice(ordered.start + 5 * n, ordered.start + 6 * n)  # in the middle third of ordered
        self.source = np.empty((nsim, bounds + 6 * n))
        self.got = np.empty((nsim, self.index.size))
        self.state, self.next_blocks = self.source[:, :self.finite], self.source[:, self.blocks]
        self.got_numerators, self.got_subtrahends, self.got_x, self.got_x_d, self.got_faults = (
            self.got[:, part] for part in (self.numerators, self.subtrahends, self.x, self.x_d, self.faults))
        # ``_termination_reasons``'s pairs: [lower | p_b, p_t, x_p] and [p_b, p_t, x_p | upper]
        self.got_low_sides = self.got[:, ordered.start:ordered.stop - 3 * n]
        self.got_high_sides = self.got[:, ordered.start + 3 * n:ordered.stop]

    @staticmethod
    def denominators(config: RigEnvConfig, per_post: int, has_accelerations: bool, p_s: float) -> np.ndarray:
        """Each observation entry's scale (the table's units) for a plant of supply
        pressure ``p_s`` [Pa]."""
        post = [POSITION_SCALE, VELOCITY_SCALE, p_s, ERROR_SCALE, FORCE_SCALE, VELOCITY_SCALE,
                config.nominal.valve.current_max] + [ERROR_SCALE] * (per_post - POST_FEATURES)
        return np.array(post * config.n_posts + ([ACCEL_SCALE] * len(ACCELERATIONS) if has_accelerations else []))
