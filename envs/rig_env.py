"""Gymnasium environments of the rigs: ``roadsim/FourPost-v0`` (the four-poster with the
transit bus, Ch. 5) and ``roadsim/SingleActuator-v0`` (the Ch. 3-4 test rig), registered
when ``roadsim`` is imported.

An inner position loop (the thesis's controllers, run natively inside the servo-actuator
plugin at the controller rate) tracks the road under each post; the agent acts at the
agent rate with a residual current per actuator. Physics and task are apart: the rig's
MJCF and plugin (``roadsim.assets``, ``roadsim.hydraulics``), the accessors
(``envs/physics.py``) and the task (``envs/rig_core.py``: episodes, observation, reward,
termination).

Constructor arguments
=====================

========================  =====================  =============================================
Argument                  Default                Meaning
========================  =====================  =============================================
``controller``            ``"nlc"``              inner loop: ``nlc`` (Eq 4.37), ``nlc_valve``
                                                 (valve-aware NLC), ``pid_dp`` (Eq D.19) or
                                                 ``none`` (the action is the whole current)
``controller_gains``      thesis gains           dict: ``nlc_poles`` (front, rear) [1/s],
                                                 ``pid`` ((K_p [A/m], K_dp [A/Pa]) front, rear),
                                                 ``spool_bandwidth`` [rad/s] (``nlc_valve``);
                                                 four-poster: -1000/-900, 18 mA/cm & 0.004
                                                 mA/MPa / 3.5 mA/cm & 0.005 mA/MPa; test rig:
                                                 -300, 40 mA/cm
``controller_rate_hz``    physics rate           inner-loop sample rate [Hz] (5 kHz on the
                                                 four-poster: the front PID+Delta p gain is
                                                 unstable at 1 kHz, the NLC needs kHz too)
``agent_rate_hz``         500                    agent steps per second; divides the physics rate
``road``                  ``"default"``          ``"default"`` (bundled IRI-170 road), a profile
                                                 file, or ``"iso8608:C"`` / ``"iso8608:B-D"``
                                                 (a class drawn and synthesized per episode)
``speed_mph``             35                     vehicle speed, or a (low, high) range per episode
``episode_length``        None (whole road)      seconds until truncation
``preview``               5                      future reference samples in the observation
``vehicle_accelerations`` True                   append the sprung / front / rear axle
                                                 accelerations (four-poster)
``residual_fraction``     0.1                    action 1 = this fraction of i_max
``tracking_scale_mm``     1.0                    tracking error that costs 1 reward unit [mm],
                                                 one number or one per actuator
``effort_weight``         0.01                   weight of the residual effort in the reward
``observation_noise``     0.0                    std of Gaussian noise on each observation entry
``randomize``             None                   {parameter: relative half-width}, drawn per
                                                 episode: ``bulk_modulus``, ``flow_coefficient``,
                                                 ``leakage_internal``, ``friction``,
                                                 ``supply_pressure`` (hydraulics/uncertainty.py);
                                                 the controllers keep the nominal values
``plant``                 None                   {parameter: fixed relative change}, e.g.
                                                 ``{"bulk_modulus": -0.5}`` (model mismatch)
``stroke_margin``         0.0                    terminate this fraction short of the stroke end
``render_mode``           None                   ``"rgb_array"`` (offscreen) or ``"human"``
                                                 (viewer; offered where a display exists)
``width``, ``height``     640, 360               image size of ``rgb_array``
========================  =====================  =============================================

Action space
============
``Box(-1, 1, (n,))``, one entry per actuator (FL, FR, RR, RL, or the single piston): a
residual valve current ``action * residual_fraction * i_max`` [A] added to the inner
loop's (with ``controller="none"``: the valve current ``action * i_max``), held over the
agent step. NaN or out-of-range actions raise ``ValueError``.

Observation space
=================
``Box(-inf, inf, (n * (7 + preview) [+ 3],), float64)``. Per actuator, in order: plate
position x_p / 1 cm, velocity / 0.1 m/s, load pressure p_L / p_S, tracking error
(x_p - x_d) / 1 mm, load (tire) force / 50 kN, reference velocity x_d' / 0.1 m/s, the
valve current applied over the last physics step / i_max, then
the preview (x_d(t + j T) - x_p) / 1 mm for j = 1..preview (T the agent period); with
``vehicle_accelerations`` the sprung mass and front and rear axle vertical accelerations
/ g close the vector.

Reward
======
``-mean_i ((x_p,i - x_d,i) / tracking_scale_i)^2 - effort_weight * mean_i action_i^2``.

Episode end
===========
Terminated when a piston leaves the stroke (``stroke``), the state turns non-finite
(``non_finite``), a chamber pressure leaves [-0.1 p_S, 1.5 p_S] (``pressure``), or the
plugin's implicit step fails (``integration_failure``); ``info["termination_reason"]``
names it. Truncated at the end of the road (or ``episode_length``). ``info`` carries the
running metrics: ``time``, ``euclidean_position_error_mm`` per actuator (Eq 5.15 so far),
``valve_current_a``, ``road``, ``speed_mph``.
"""

from __future__ import annotations

import os

import gymnasium as gym
import mujoco
import numpy as np

from roadsim.envs.rig_core import RigCore, RigEnvConfig, SingleBackend


def _has_display() -> bool:
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


class RigEnv(gym.Env):
    """A rig with inner position loops and a residual agent; see the module docstring."""

    # "human" (the MuJoCo viewer) only where a display exists; rgb_array renders offscreen
    # (headless: MUJOCO_GL=egl or osmesa)
    metadata = {"render_modes": ["rgb_array"] + (["human"] if _has_display() else []), "render_fps": 50}

    def __init__(self, rig: str = "four_post", *, render_mode: str | None = None, width: int = 640,
                 height: int = 360, **kwargs):
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise ValueError(f"render_mode = {render_mode!r}; allowed: None, "
                             + ", ".join(repr(m) for m in self.metadata["render_modes"]))
        self.config = RigEnvConfig(rig=rig, **kwargs)
        self.core = RigCore(self.config, SingleBackend, 1)
        n, size = self.config.n_posts, self.config.observation_size
        self.action_space = gym.spaces.Box(-1.0, 1.0, (n,), dtype=np.float64)
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, (size,), dtype=np.float64)
        self.render_mode, self.width, self.height = render_mode, width, height
        self._renderer = None
        self._viewer = None

    @property
    def model(self) -> mujoco.MjModel:
        return self.core.backend.model

    @property
    def data(self) -> mujoco.MjData:
        return self.core.backend.data

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        self.core.reset_rows([0], [self.np_random])
        if self._renderer is not None and self._renderer.model is not self.model:
            self._close_renderer()
        obs = self.core.observe([0])[0]
        return obs, self.core.metrics(0)

    def step(self, action):
        self.core.apply(np.asarray(action)[None])
        obs, reward, terminated, truncated, reasons = self.core.advance()
        info = self.core.metrics(0)
        if terminated[0]:
            info["termination_reason"] = reasons[0]
        if self.render_mode == "human":
            self.render()
        return obs[0], float(reward[0]), bool(terminated[0]), bool(truncated[0]), info

    def _camera(self) -> mujoco.MjvCamera:
        cam = mujoco.MjvCamera()
        cam.type = mujoco.mjtCamera.mjCAMERA_FREE
        if self.config.rig == "four_post":
            cam.lookat[:] = [1.0, 0.0, 0.8]
            cam.distance, cam.azimuth, cam.elevation = 16.0, 135.0, -18.0
        else:
            cam.lookat[:] = [0.0, 0.0, 0.0]
            cam.distance, cam.azimuth, cam.elevation = 1.5, 90.0, -10.0
        return cam

    def render(self):
        if self.render_mode == "rgb_array":
            if self._renderer is None:
                self._renderer = mujoco.Renderer(self.model, self.height, self.width)
            self._renderer.update_scene(self.data, camera=self._camera())
            return self._renderer.render()
        if self.render_mode == "human":
            if self._viewer is None:
                from mujoco import viewer

                self._viewer = viewer.launch_passive(self.model, self.data)
            self._viewer.sync()
        return None

    def _close_renderer(self):
        self._renderer.close()
        self._renderer = None

    def close(self):
        if self._renderer is not None:
            self._close_renderer()
        if self._viewer is not None:
            self._viewer.close()
            self._viewer = None


class FourPostEnv(RigEnv):
    """``roadsim/FourPost-v0``: the four-poster with the bus (Ch. 5)."""

    def __init__(self, **kwargs):
        super().__init__("four_post", **kwargs)


class SingleActuatorEnv(RigEnv):
    """``roadsim/SingleActuator-v0``: the Ch. 3-4 test rig (Tables B-1/B-2, 12 kg piston),
    tracking the front-left track of the road."""

    def __init__(self, **kwargs):
        kwargs.setdefault("vehicle_accelerations", False)
        super().__init__("single_actuator", **kwargs)
