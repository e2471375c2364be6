"""Gymnasium environments of the rigs: ``roadsim/FourPost-v0`` (``FourPostEnv``, the
four-poster with the transit bus, Ch. 5) and ``roadsim/SingleActuator-v0``
(``SingleActuatorEnv``, the Ch. 3-4 test rig), registered when ``roadsim`` is imported.
Each class's docstring is its manual. The physics accessors are in ``envs/physics.py``,
the task in ``envs/task.py``, the configuration in ``envs/config.py``.
"""

from __future__ import annotations

import os

import gymnasium as gym
import mujoco
from gymnasium.error import ClosedEnvironmentError, ResetNeeded
import numpy as np

from roadsim.envs.backends import SingleBackend
from roadsim.envs.cameras import camera, check_camera
from roadsim.envs.config import RigEnvConfig
from roadsim.envs.physics import RigPhysics
from roadsim.envs.rig_core import RigCore
from roadsim.envs.episode import parse_options
from roadsim.envs.task import TrackingTask, checked_actions, total_reward


def _has_display() -> bool:
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


class RigEnv(gym.Env):
    """A rig tracking a road under inner position loops with a residual agent: the
    implementation of ``FourPostEnv`` and ``SingleActuatorEnv`` (see their manuals).

    Copies: ``pickle`` and ``copy.deepcopy`` give an independent env in the same state (the
    simulations rebuilt from the config, the state and the task carried over; no renderer
    or viewer, made again on the copy's first ``render``): it steps bit for bit as the
    original, and freeing either leaves the other intact. Rendering: one
    ``mujoco.Renderer`` per env, made at the first ``render`` and closed by ``close``;
    without a working OpenGL ``render`` raises a one-line ``RuntimeError`` naming
    ``MUJOCO_GL=egl``, on every call."""

    RENDER_MODES = ("rgb_array", "human")

    @property
    def metadata(self) -> dict:
        """``render_modes``: ``rgb_array``, and ``human`` where a display exists (the env
        checker tries each listed mode). A property, so that ``gymnasium.make`` passes
        ``render_mode="human"`` to the constructor, which refuses it without display and
        says why, instead of wrapping the env in pygame's ``HumanRendering``."""
        return {"render_modes": ["rgb_array"] + (["human"] if _has_display() else []), "render_fps": 50}

    def __init__(self, rig: str = "four_post", *, render_mode: str | None = None, width: int = 640,
                 height: int = 360, camera: str = "chase", **kwargs):
        if render_mode not in (None, *self.RENDER_MODES):
            raise ValueError(f"render_mode = {render_mode!r}; allowed: None, "
                             + ", ".join(repr(m) for m in self.RENDER_MODES))
        if render_mode == "human" and not _has_display():
            raise ValueError("render_mode = 'human' needs a display (DISPLAY and WAYLAND_DISPLAY are unset); "
                             "allowed here: None, 'rgb_array' (offscreen, MUJOCO_GL=egl)")
        for name, value in (("width", width), ("height", height)):
            if not (isinstance(value, int) and 16 <= value <= 8192):
                raise ValueError(f"{name} = {value!r}; allowed: an integer in [16, 8192] pixels")
        self.camera = check_camera(camera)
        self.config = RigEnvConfig(rig=rig, **kwargs)
        self.core = RigCore(self.config, SingleBackend, 1)
        self.action_space = gym.spaces.Box(-1.0, 1.0, (self.config.n_posts,), dtype=np.float32)
        self.observation_space = gym.spaces.Box(*self.task.observation_bounds(), dtype=np.float32)
        self.render_mode, self.width, self.height = render_mode, width, height
        self._ended = True  # no episode to step before the first reset
        self._closed = False
        self._renderer = None
        self._render_error = None
        self._viewer = None

    def __getstate__(self) -> dict:
        state = dict(self.__dict__)
        state.update(_renderer=None, _render_error=None, _viewer=None)
        return state

    @property
    def model(self) -> mujoco.MjModel:
        return self.core.backend.model

    @property
    def data(self) -> mujoco.MjData:
        """The simulation's MjData, to read (and render). Copy the env, not this: a copy
        of an MjData with the servo-actuator plugin would share its plugin object."""
        return self.core.backend.data

    @property
    def physics(self) -> RigPhysics:
        """Named accessors of the simulation (one row)."""
        return self.core.physics

    @property
    def task(self) -> TrackingTask:
        """The episode, observation, reward and termination (one row)."""
        return self.core.task

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """A new episode (``options``: ``road``, ``speed_mph``, ``road_seed`` for this
        episode; another key raises ValueError)."""
        self._require_open("reset")
        options = parse_options(options)
        super().reset(seed=seed)
        self.core.reset_rows([0], [self.np_random], options)
        self._ended = False
        return self.core.observe([0])[0], self.task.metrics(self.physics, 0)

    def step(self, action):
        self._require_open("step")
        if self._ended:
            raise ResetNeeded("step() without an episode: the last one terminated or was truncated, or reset() "
                              "was not called; call reset() first")
        obs, terms, terminated, truncated = self.core.step(checked_actions(action, self.action_space.shape)[None])
        terminated, truncated = bool(terminated[0]), bool(truncated[0])
        self._ended = terminated or truncated
        info = self.task.metrics(self.physics, 0)
        for key, values in terms.items():
            info[key] = values.tolist()[0]
        if terminated:
            info["termination_reason"] = self.task.reasons[0]
        if self.render_mode == "human":
            self.render()
        return obs[0], total_reward(info), terminated, truncated, info  # the terms' float64 sum, as Python floats

    def _rgb_renderer(self) -> mujoco.Renderer:
        """The env's renderer, made once; a failure to make it is kept and raised again."""
        if self._renderer is None:
            if self._render_error is None:
                try:
                    self._renderer = mujoco.Renderer(self.model, self.height, self.width)
                except Exception as e:  # GLFW without display, EGL or OSMesa missing
                    context = getattr(getattr(mujoco, "GLContext", None), "__module__", "no GL context")
                    reason = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
                    self._render_error = (f"rgb_array rendering failed (OpenGL through {context}): {reason}; "
                                          "without a display set MUJOCO_GL=egl before mujoco is imported "
                                          "(or import roadsim first)")
            if self._render_error is not None:
                raise RuntimeError(self._render_error)
        return self._renderer

    def render(self):
        if self.render_mode == "rgb_array":
            renderer = self._rgb_renderer()
            renderer.update_scene(self.data, camera=camera(self.model, self.camera))
            return renderer.render()
        if self.render_mode == "human":
            if self._viewer is None:
                from mujoco import viewer

                self._viewer = viewer.launch_passive(self.model, self.data)
            self._viewer.sync()
        return None

    def _require_open(self, call: str) -> None:
        if self._closed:
            raise ClosedEnvironmentError(f"{call}() after close(); make a new env")

    def close(self):
        self._closed = True
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
        if self._viewer is not None:
            self._viewer.close()
            self._viewer = None


class FourPostEnv(RigEnv):
    """``roadsim/FourPost-v0``: the transit bus on the four-post road simulator (Ch. 5).

    ## Description

    The seven-DOF transit bus of Eq 5.1-5.6 (Table E-2: air springs, blow-off dampers and
    tires per corner; or ``vehicle``: any vehicle, a post under each wheel, six for a
    three-axle truck) stands on its load plates (four for the bus), each driven by a servo-actuator of Table
    E-1 (66 Hz servovalve, i_max = 9 mA, p_S = 20.7 MPa, 216 mm stroke, 63.5 kg piston and
    plate), simulated by the ``roadsim.servoactuator`` plugin inside ``mj_step`` at the 5 kHz
    physics rate (0.2 ms). Each plate tracks its wheel's road input x_d (each axle's wheels
    its distance behind the front ones) under an inner position loop run natively in the plugin
    at ``controller_rate_hz``: the thesis's NLC (Eq 4.37, poles -1000 front / -900 rear
    rad/s), the valve-aware NLC (spool-error poles 600 rad/s) or PID+Delta p (Eq D.19,
    18 mA/cm and 0.004 mA/MPa front, 3.5 mA/cm and 0.005 mA/MPa rear; every axle behind
    the front one takes the rear gains), the gains of
    ``roadsim.setups.ROAD_SIMULATOR``. The agent acts every ``1 / agent_rate_hz`` (2 ms, 10
    physics steps) with a residual valve current per post. The same task serves dm_env
    users: ``roadsim.envs.suite.load("four_post", "track_road")``; ``gymnasium.make_vec``
    gives the batched ``RigVectorEnv``.

    ## Action Space

    ``Box(-1, 1, (n,), float32)``, n the posts (4 for the bus and the car, 6 for
    ``truck3``): a residual valve current per post, added to its inner loop's and held over
    the agent step, in the order of the vehicle's wheels (``env.unwrapped.config.post_names``:
    the bus's FL FR RR RL as in the table; a three-axle vehicle's FL FR ML MR RL RR). An
    action of another shape, of a dtype that is not a real number (bool, complex, object),
    with a NaN or out of range raises ``ValueError``.

    | Num | Action | Min | Max | Unit |
    |-----|--------|-----|-----|------|
    | 0 | residual current, front-left post (FL) | -1 | 1 | ``residual_fraction`` i_max (0.9 mA) |
    | 1 | residual current, front-right post (FR) | -1 | 1 | ``residual_fraction`` i_max |
    | 2 | residual current, rear-right post (RR) | -1 | 1 | ``residual_fraction`` i_max |
    | 3 | residual current, rear-left post (RL) | -1 | 1 | ``residual_fraction`` i_max |

    With ``controller="none"`` the action is the whole valve current in units of i_max.

    ## Observation Space

    ``Box(low, high, (n (7 + preview) + a,), float32)``, n posts and a = 1 + axles
    accelerations: 51 entries by default for the bus (4 (7 + 5) + 3), 76 for ``truck3``
    (6 (7 + 5) + 4) (computed in float64, returned as float32). Post p (in the action's
    order; the bus's 0 FL, 1 FR, 2 RR, 3 RL) fills indices ``P = p (7 + preview)`` to
    ``P + 6 + preview``; the vehicle's accelerations close the vector (with
    ``vehicle_accelerations``; the body's, then each axle's front to rear):

    | Index | Observation | Unit (scale) | Bounds |
    |-------|-------------|--------------|--------|
    | P + 0 | plate position x_p, 0 at mid-stroke | 1 cm | -inf, inf (within +-10.8 until a ``stroke`` end) |
    | P + 1 | plate velocity | 0.1 m/s | -inf, inf |
    | P + 2 | load pressure p_L = p_b - p_t (Eq 4.18) | the plant's p_S | -inf, inf (within +-1.6 until a ``pressure`` end) |
    | P + 3 | tracking error x_p - x_d | 1 mm | -inf, inf |
    | P + 4 | tire force on the plate | 50 kN | -inf, inf |
    | P + 5 | reference velocity dx_d/dt | 0.1 m/s | -inf, inf |
    | P + 6 | valve current applied over the last physics step | i_max (9 mA) | -1, 1 (the valve saturates) |
    | P + 6 + j, j = 1..preview | preview x_d(t + j T) - x_p, T the agent period | 1 mm | -inf, inf |
    | n (7 + preview) + 0 | sprung-mass vertical acceleration, gravity removed | g (9.81 m/s^2) | -inf, inf |
    | n (7 + preview) + 1 | front axle vertical acceleration | g | -inf, inf |
    | n (7 + preview) + 2 | (three axles) middle axle vertical acceleration, else the rear's | g | -inf, inf |
    | n (7 + preview) + 3 | (three axles) rear axle vertical acceleration | g | -inf, inf |

    Position and pressures stay inside their ranges only until the step that terminates
    the episode, whose observation may lie outside: their bounds are infinite.
    ``observation_noise`` adds N(0, observation_noise^2) to every entry (every bound then
    infinite); ``observation_delay`` shows the observation of that many agent steps before;
    ``observation_clip`` c clips every entry to [-c, c], the bounds then finite (the
    benchmark tasks of ``envs/tasks.py``, ``roadsim/Track-v1`` ..., use c = 100). The dm_env form
    is an OrderedDict ``post_fl``, ``post_fr``, ``post_rr``, ``post_rl`` (7 + preview each;
    a post per wheel, ``post_ml`` ... on a three-axle vehicle), ``vehicle_accelerations``
    (a), whose concatenation is this vector.

    ## Rewards

    ``reward = reward_tracking + reward_effort``, each term also in ``info``:

    - ``reward_tracking = -mean_i ((x_p,i - x_d,i) / tracking_scale_mm_i)^2``: the squared
      tracking error after the step, 1 per ``tracking_scale_mm``.
    - ``reward_effort = -effort_weight * mean_i action_i^2``: the residual's effort.

    ## Starting State

    The model's keyframe ``equilibrium``: the bus at static equilibrium on the plates with
    the pistons at mid-stroke, each actuator's chambers at the load pressure that carries its
    plate and tire load, each spool at the opening that feeds its piston's leakage, zero
    residual, the reference at the road's start (elevations relative to it). What varies per
    episode (from the seed): the road (an ISO 8608 class and synthesis seed), the speed in
    a range, and the plant with ``randomize``. ``reset(seed=..., options=...)`` takes, for
    that episode, ``road`` (as the argument), ``speed_mph`` (a number or a range) and
    ``road_seed`` (the synthesis seed of an ``iso8608`` road); another key raises
    ``ValueError``.

    ## Episode End

    ### Termination
    A piston leaves the stroke, less ``stroke_margin`` (``stroke``); the state turns
    non-finite (``non_finite``); a chamber pressure leaves [-0.1 p_S, 1.5 p_S]
    (``pressure``); the plugin's implicit step fails (``integration_failure``); MuJoCo
    reset a diverged state (``diverged``, the plugin's fault bit that survives the reset).
    ``info["termination_reason"]`` names it.

    ### Truncation
    At the end of the road (less the preview) or after ``episode_length`` seconds.

    A ``step`` after termination or truncation (or before the first ``reset``) raises
    ``gymnasium.error.ResetNeeded``; ``step`` or ``reset`` after ``close`` raises
    ``gymnasium.error.ClosedEnvironmentError`` (the vector env's too). Every argument's type
    is checked when the env is made (``envs.config.TYPES``): a string where a number belongs,
    ``speed_mph="35"`` say, raises ``ValueError`` naming the argument.

    ``info`` (reset and step): ``time`` [s], ``euclidean_position_error_mm`` per post (Eq
    5.15 so far), ``valve_current_a`` [A], ``road``, ``speed_mph``; after a step also
    ``reward_tracking``, ``reward_effort``.

    ## Arguments

    ``gymnasium.make("roadsim/FourPost-v0", controller="pid_dp", road="iso8608:B-D",
    speed_mph=(20, 60))``:

    | Parameter | Type | Default | Description |
    |-----------|------|---------|-------------|
    | ``vehicle`` | str | ``"bus"`` | a bundled vehicle (``roadsim vehicle list``: ``bus``, ``car``, ``truck3``) or a vehicle file (.toml, docs/vehicles.md), a post under each wheel; the drives are checked against the rig's limits under that vehicle (``vehicle_accelerations`` needs one accelerometer per axle: a three-axle file's independent axle has none) |
    | ``rig_file`` | str or None | None | a rig file (docs/rig.md) changing every post's actuator alike (``[actuator]``) and the plates' mass; per-post tables are refused here (the observation's scales and the stroke check are one per env) |
    | ``controller`` | str | ``"nlc"`` | inner loop: ``nlc`` (Eq 4.37), ``nlc_valve`` (valve-aware NLC), ``pid_dp`` (Eq D.19), or ``none`` (the action is the whole current) |
    | ``controller_gains`` | dict | the thesis's | ``nlc_poles`` (front, rear) [1/s], ``pid`` ((K_p [A/m], K_dp [A/Pa]) front, rear), ``spool_bandwidth`` [rad/s] (``nlc_valve``); ``roadsim.setups.LoopGains`` |
    | ``controller_rate_hz`` | float | physics rate | inner-loop sample rate [Hz] (the front PID+Delta p gain is unstable at 1 kHz) |
    | ``agent_rate_hz`` | float | 500 | agent steps per second; divides the physics rate |
    | ``road`` | str | ``"default"`` | the bundled 500 m IRI-170 road, a profile file (CSV or ERD), or ``"iso8608:C"`` / ``"iso8608:B-D"`` (a class drawn and synthesized per episode) |
    | ``speed_mph`` | float or (low, high) | 35 | vehicle speed, or a range drawn per episode |
    | ``episode_length`` | float or None | None | seconds until truncation (None: the whole road) |
    | ``preview`` | int | 5 | future reference samples per post in the observation |
    | ``vehicle_accelerations`` | bool | True | append the vehicle's accelerations (body, then each axle) |
    | ``residual_fraction`` | float | 0.1 | action 1 = this fraction of i_max |
    | ``tracking_scale_mm`` | float or one per post | 1.0 | tracking error that costs 1 reward unit [mm] |
    | ``effort_weight`` | float | 0.01 | weight of the residual effort |
    | ``observation_noise`` | float | 0.0 | std of the Gaussian noise on each observation entry |
    | ``observation_delay`` | int | 0 | agent steps by which the observation lags the state (the inner loops see the state itself; an episode's first observation until it has run that many) |
    | ``observation_clip`` | float or None | None | clip every observation entry to [-c, c] scale units (after the noise): the bounds then finite, ``(-c, c)`` (the valve current's ``(-1, 1)`` without noise) |
    | ``road_seeds`` | (int, int) | (0, 2^31) | the [low, high) range an ``iso8608`` road's synthesis seed is drawn from per episode (a reset's ``road_seed`` may lie outside it) |
    | ``randomize`` | dict | None | {parameter: relative half-width} drawn per episode: ``bulk_modulus``, ``flow_coefficient``, ``leakage_internal``, ``friction``, ``supply_pressure`` (``hydraulics/uncertainty.py``); the controllers keep the nominal values |
    | ``plant`` | dict | None | {parameter: fixed relative change}, e.g. ``{"bulk_modulus": -0.5}`` (model mismatch) |
    | ``stroke_margin`` | float | 0.0 | terminate this fraction short of the stroke end |
    | ``render_mode`` | str | None | ``"rgb_array"`` (offscreen; headless: ``MUJOCO_GL=egl``, which importing roadsim first selects) or ``"human"`` (viewer; refused without display) |
    | ``width``, ``height`` | int | 640, 360 | ``rgb_array`` image size |
    | ``camera`` | str | ``"chase"`` | the view (``envs/cameras.py``): ``chase`` (the bus on the rig), ``side`` (close-up of the rear-left post), ``free``; settable as ``env.camera`` |

    ## Version History

    - v0: first version; ``info`` also carries the reward terms; float32 spaces.
    """

    def __init__(self, **kwargs):
        super().__init__("four_post", **kwargs)


class SingleActuatorEnv(RigEnv):
    """``roadsim/SingleActuator-v0``: the Ch. 3-4 single-actuator test rig on a road.

    ## Description

    One servo-actuator of Tables B-1/B-2 (140 Hz servovalve, i_max = 50 mA, p_S = 13.89
    MPa, 114.3 mm stroke) moving a 12 kg piston (the Ch. 4 position runs), simulated at the
    10 kHz physics rate (0.1 ms), tracks the front-left track of the road under an inner
    position loop run natively in the plugin: the NLC (poles -300 rad/s), the valve-aware
    NLC or a 40 mA/cm position loop (``roadsim.setups.TEST_SYSTEM``). The agent adds a
    residual valve current every ``1 / agent_rate_hz`` (2 ms, 20 physics steps). The task,
    rewards, episode end and arguments are ``FourPostEnv``'s with one post and without
    vehicle; dm_env: ``roadsim.envs.suite.load("single_actuator", "track_road")``.

    ## Action Space

    ``Box(-1, 1, (1,), float32)``: the residual valve current in units of
    ``residual_fraction`` i_max (5 mA by default; ``controller="none"``: the whole current
    in units of i_max).

    ## Observation Space

    ``Box(low, high, (7 + preview,), float32)``, 12 entries by default (dm_env: one entry
    ``piston``); the bounds as ``FourPostEnv``'s:

    | Index | Observation | Unit (scale) | Bounds |
    |-------|-------------|--------------|--------|
    | 0 | piston position x_p, 0 at mid-stroke | 1 cm | -inf, inf (within +-5.7 until a ``stroke`` end) |
    | 1 | piston velocity | 0.1 m/s | -inf, inf |
    | 2 | load pressure p_L = p_b - p_t | the plant's p_S | -inf, inf |
    | 3 | tracking error x_p - x_d | 1 mm | -inf, inf |
    | 4 | specimen force K_L x_p + B_L v_p (0: the free piston) | 50 kN | -inf, inf |
    | 5 | reference velocity dx_d/dt | 0.1 m/s | -inf, inf |
    | 6 | valve current applied over the last physics step | i_max (50 mA) | -1, 1 |
    | 6 + j, j = 1..preview | preview x_d(t + j T) - x_p | 1 mm | -inf, inf |

    ## Rewards

    ``reward = reward_tracking + reward_effort`` as in ``FourPostEnv``, over the one post;
    both terms in ``info``.

    ## Starting State

    The model's defaults with the chambers at the load pressure that holds the piston at
    mid-stroke against gravity (``SingleActuatorRig.balanced``), zero residual.

    ## Episode End

    As ``FourPostEnv``: ``stroke``, ``non_finite``, ``pressure``, ``integration_failure``, ``diverged``
    (``info["termination_reason"]``); truncated at the road's end or ``episode_length``.

    ## Arguments

    ``FourPostEnv``'s; ``vehicle_accelerations`` is ignored, ``controller_gains`` default to
    the test system's, ``tracking_scale_mm`` is one number.

    ## Version History

    - v0: first version; ``info`` also carries the reward terms.
    """

    def __init__(self, **kwargs):
        kwargs.setdefault("vehicle_accelerations", False)
        super().__init__("single_actuator", **kwargs)
