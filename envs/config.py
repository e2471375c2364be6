"""The rig environments' configuration: their constructor arguments, validated, and what
follows from them with the thesis's setups (``roadsim.setups``): the physics step and the
agent's substeps, the inner loops with their gains, each episode's plant parameters, and
the rig's compiled model with its ``RigLayout``. Shared by the Gymnasium environments
(``rig_env``, ``vector``) and the dm_env suite (``suite``).
"""

from __future__ import annotations

import dataclasses
import functools
import numbers
from dataclasses import dataclass

import mujoco
import numpy as np

from roadsim.assets import catalog, four_poster
from roadsim.assets.single_actuator import SingleActuatorRig
from roadsim.controllers import kinds
from roadsim.envs.episode import ROAD_SEEDS, check_road, parse_speed
from roadsim.roads import drive, spec
from roadsim.envs.physics import RigLayout
from roadsim.hydraulics.schema import SERVOACTUATOR_ATTRIBUTES, accepts_rate, allowed_rates
from roadsim.hydraulics.uncertainty import PARAMETERS, draw, perturbed
from roadsim.setups import LoopGains, Setup, axle_controllers

RIGS = tuple(catalog.SETUPS)
CONTROLLERS = (*kinds.NAMES, kinds.NONE)
GAINS = tuple(f.name for f in dataclasses.fields(LoopGains))

_REAL, _INTEGER, _OPTIONAL = numbers.Real, numbers.Integral, type(None)
TYPES = {"rig": (str,), "vehicle": (str,), "rig_file": (str, type(None)), "controller": (str,), "road": (str,),
         "agent_rate_hz": (_REAL,),
         "controller_rate_hz": (_REAL, _OPTIONAL), "episode_length": (_REAL, _OPTIONAL), "preview": (_INTEGER,),
         "vehicle_accelerations": (bool,), "residual_fraction": (_REAL,), "effort_weight": (_REAL,),
         "observation_noise": (_REAL,), "observation_delay": (_INTEGER,),
         "observation_clip": (_REAL, _OPTIONAL), "stroke_margin": (_REAL,), "controller_gains": (dict, _OPTIONAL),
         "randomize": (dict, _OPTIONAL), "plant": (dict, _OPTIONAL)}
"""The type each scalar argument must have (``speed_mph``, ``tracking_scale_mm`` and
``road_seeds``, a number or numbers, are checked by their own rules); a bool is no number here."""


@dataclass(frozen=True)
class RigEnvConfig:
    """The environments' constructor arguments, validated (the Arguments of ``FourPostEnv``)."""

    rig: str = "four_post"
    vehicle: str = catalog.DEFAULT_VEHICLE
    rig_file: str | None = None
    controller: str = "nlc"
    controller_gains: dict | None = None
    controller_rate_hz: float | None = None
    agent_rate_hz: float = 500.0
    road: str = "default"
    speed_mph: float | tuple = 35.0
    episode_length: float | None = None
    preview: int = 5
    vehicle_accelerations: bool = True
    residual_fraction: float = 0.1
    tracking_scale_mm: float | tuple = 1.0
    effort_weight: float = 0.01
    observation_noise: float = 0.0
    observation_delay: int = 0
    observation_clip: float | None = None
    road_seeds: tuple = ROAD_SEEDS
    randomize: dict | None = None
    plant: dict | None = None
    stroke_margin: float = 0.0

    def __post_init__(self):
        def check(name, ok, allowed):
            if not ok:
                raise ValueError(f"{name} = {getattr(self, name)!r}; allowed: {allowed}")

        for name, types in TYPES.items():
            value = getattr(self, name)
            if not isinstance(value, types) or (isinstance(value, bool) and bool not in types):
                names = {str: "a string", _REAL: "a number", _INTEGER: "an integer", bool: "True or False",
                         dict: "a dict", _OPTIONAL: "None"}
                raise ValueError(f"{name} = {value!r}; allowed: {' or '.join(names[t] for t in types)}")
        check("rig", self.rig in RIGS, ", ".join(RIGS))
        check("rig_file", self.rig_file is None or self.rig == "four_post", "None for the single actuator")
        if self.rig == "four_post":
            self.vehicle_model  # an unknown or unreadable vehicle or rig file fails here, not at reset
            check("rig_file", not self.post_rig.post_actuators,
                  "a rig file changing every post alike ([actuator], plate_mass_kg): the observation's scales "
                  "and the stroke check are one per env")
            if self.vehicle_accelerations:
                several = [k for k, sensors in self.vehicle_model.accelerometers().items() if len(sensors) != 1]
                check("vehicle_accelerations", not several, f"False for {self.vehicle!r}, whose {', '.join(several)} "
                                                            "have no one accelerometer (independent wheels)")
        check("controller", self.controller in CONTROLLERS, ", ".join(CONTROLLERS))
        timestep = self.timestep
        check("agent_rate_hz", np.isfinite(self.agent_rate_hz) and 0 < self.agent_rate_hz <= 1 / timestep
              and abs(round(1 / (timestep * self.agent_rate_hz)) * timestep * self.agent_rate_hz - 1) < 1e-9,
              f"a rate dividing the physics rate {1 / timestep:g} Hz")
        if self.controller_rate_hz is not None:  # the plugin's rule for its controller_rate
            rate, substeps = SERVOACTUATOR_ATTRIBUTES["controller_rate"], self.nominal.substeps
            check("controller_rate_hz", accepts_rate(rate, self.controller_rate_hz, timestep, substeps),
                  allowed_rates(rate, timestep, substeps))
        check_road(self.road)  # a missing or unreadable profile fails here, not at reset
        parse_speed(self.speed_mph)
        if self.episode_length is not None:
            check("episode_length", np.isfinite(self.episode_length) and self.episode_length > 0, "> 0 s or None")
        check("preview", isinstance(self.preview, int) and 0 <= self.preview <= 100, "an integer in [0, 100]")
        check("residual_fraction", np.isfinite(self.residual_fraction) and 0 < self.residual_fraction <= 1, "(0, 1]")
        scale = np.atleast_1d(np.asarray(self.tracking_scale_mm, dtype=float))
        check("tracking_scale_mm", scale.size in (1, self.n_posts) and np.all(np.isfinite(scale)) and np.all(scale > 0),
              f"a number > 0 or one per actuator ({self.n_posts})")
        check("effort_weight", np.isfinite(self.effort_weight) and self.effort_weight >= 0, ">= 0")
        check("observation_noise", np.isfinite(self.observation_noise) and self.observation_noise >= 0, ">= 0")
        check("observation_delay", 0 <= self.observation_delay <= 100, "an integer in [0, 100] agent steps")
        check("observation_clip", self.observation_clip is None
              or (np.isfinite(self.observation_clip) and self.observation_clip >= 1), "None or a number >= 1")
        seeds = tuple(self.road_seeds) if isinstance(self.road_seeds, (tuple, list)) else ()
        check("road_seeds", len(seeds) == 2 and all(isinstance(v, _INTEGER) and not isinstance(v, bool) for v in seeds)
              and ROAD_SEEDS[0] <= seeds[0] < seeds[1] <= ROAD_SEEDS[1], "(low, high) integers, 0 <= low < high <= 2^31")
        check("stroke_margin", np.isfinite(self.stroke_margin) and 0 <= self.stroke_margin < 0.5, "[0, 0.5)")
        for name in ("randomize", "plant"):
            value = getattr(self, name) or {}
            check(name, isinstance(value, dict) and set(value) <= set(PARAMETERS), f"a dict over {', '.join(PARAMETERS)}")
            for key, v in value.items():
                nonneg = key in ("leakage_internal", "friction")
                ok = isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool) and np.isfinite(v)
                if name == "randomize":
                    allowed, ok = "a relative half-width >= 0", ok and v >= 0
                else:
                    allowed = "a relative change >= -1" if nonneg else "a relative change > -1"
                    ok = ok and (v >= -1 if nonneg else v > -1)
                if not ok:
                    raise ValueError(f"{name}[{key!r}] = {v!r}; allowed: {allowed}")
        gains = self.controller_gains or {}
        check("controller_gains", isinstance(gains, dict) and set(gains) <= set(GAINS), "a dict over " + ", ".join(GAINS))

    @property
    def setup(self) -> Setup:
        return catalog.SETUPS[self.rig]

    @property
    def timestep(self) -> float:
        return self.setup.timestep

    @property
    def substeps(self) -> int:
        return int(round(1 / (self.timestep * self.agent_rate_hz)))

    @property
    def nominal(self):
        """The posts' actuator: the setup's, or as ``rig_file`` changes it."""
        return self.post_rig.actuator if self.rig == "four_post" else self.setup.actuator

    @functools.cached_property
    def post_rig(self) -> four_poster.PostRig:
        """The vehicle on its rig, changed by ``rig_file`` (``catalog.post_rig``), made once."""
        return catalog.post_rig(self.vehicle, self.rig_file)

    @property
    def vehicle_model(self):
        """The multi-post rig's vehicle model (``catalog.vehicle_model`` of ``vehicle``: a
        bundled name or a vehicle file), made once."""
        return self.post_rig.vehicle

    @functools.cached_property
    def post_names(self) -> tuple[str, ...]:
        """The posts: one per wheel of the vehicle (the bus's FL FR RR RL), or the single
        actuator's ``piston``; made once (read at every step)."""
        return ("piston",) if self.rig == "single_actuator" else tuple(self.vehicle_model.wheels)

    @property
    def n_posts(self) -> int:
        return len(self.post_names)

    @functools.cached_property
    def accelerations(self) -> tuple[str, ...]:
        """The vehicle's accelerations observed (``vehicle_accelerations``): the body's and
        each axle's (its model's ``accelerometers``), or none."""
        if not (self.vehicle_accelerations and self.rig == "four_post"):
            return ()
        return tuple(self.vehicle_model.accelerometers())

    @property
    def speeds(self) -> tuple[float, float]:
        return parse_speed(self.speed_mph)

    def gains(self) -> LoopGains:
        return self.setup.gains.replace(**(self.controller_gains or {}))

    def controllers(self) -> tuple:
        """The inner loops, one per post, on the nominal parameters (none: ())."""
        if self.controller == "none":
            return ()
        if self.rig == "single_actuator":
            return axle_controllers(self.controller, self.setup, rate_hz=self.controller_rate_hz, gains=self.gains())[:1]
        front, rear = axle_controllers(self.controller, self.setup, rate_hz=self.controller_rate_hz, gains=self.gains(),
                                       params=self.nominal, moving_mass=self.post_rig.plate_mass)
        return self.post_rig.axle_loops(front, rear)

    def plant_factors(self, rng: np.random.Generator | None) -> dict[str, float]:
        """The plant's parameter factors of an episode: ``plant`` times a ``randomize`` draw."""
        factors = dict(self.plant or {})
        for k in factors:
            factors[k] = 1.0 + float(factors[k])
        if self.randomize and rng is not None:
            for k, f in draw(rng, self.randomize).items():
                factors[k] = factors.get(k, 1.0) * f
        return factors

    def plant_params(self, factors: dict[str, float]):
        """The plant's ``ServoActuatorParams`` for ``plant_factors``."""
        return perturbed(self.nominal, factors) if factors else self.nominal

    def build(self, factors: dict[str, float]) -> mujoco.MjModel:
        """The rig's compiled model with the plant of ``factors`` and the inner loops."""
        params = self.plant_params(factors)
        controllers = self.controllers()
        if self.rig == "single_actuator":
            rig = SingleActuatorRig(params=params, piston_mass=self.setup.moving_mass, timestep=self.timestep,
                                    controller=controllers[0] if controllers else None).balanced()
        else:
            rig = dataclasses.replace(self.post_rig, actuator=params, controllers=controllers)
        return rig.model()

    def plant_model(self, factors: dict[str, float], base_model: mujoco.MjModel) -> mujoco.MjModel:
        """The model of an episode's plant: ``base_model`` (``build({})``) for the nominal plant."""
        return self.build(factors) if factors else base_model

    def layout(self, model: mujoco.MjModel) -> RigLayout:
        """Where the posts' quantities are in ``model``'s arrays (the same for every plant)."""
        if self.rig == "single_actuator":
            return RigLayout.of(model)
        sensors = self.vehicle_model.accelerometers()
        return RigLayout.of(model, load_sensors=[f"tire_{w.lower()}_suspension" for w in self.post_names],
                            accelerometers=[four_poster.VEHICLE_PREFIX + sensors[k][0] for k in self.accelerations]
                            if self.accelerations else None)

    def keyframe(self, model: mujoco.MjModel) -> int:
        """The rest keyframe's id (the four-poster's static equilibrium), or -1 (the defaults)."""
        return model.key(four_poster.KEYFRAME).id if model.nkey else -1

    def lags(self) -> dict[str, float]:
        """Each wheel's distance behind the front axle [m] (the vehicle model's ``lags``)."""
        return self.vehicle_model.lags()

    @functools.cached_property
    def limits(self):
        """The rig's limits under the vehicle (``drive.RigLimits.of``), which every episode's
        drive is checked against, made once."""
        return drive.RigLimits.of(self.post_rig)

    @property
    def track_m(self) -> float:
        """The front track [m]: where the wheels run on an OpenCRG road (``spec.front_track_m``)."""
        return spec.front_track_m(self.vehicle_model)

    @property
    def wheels(self) -> tuple[int, ...]:
        """Which of the vehicle's wheels (by index in its ``wheels``) the posts follow: all,
        or the front-left one for the single actuator."""
        return (0,) if self.rig == "single_actuator" else tuple(range(self.n_posts))
