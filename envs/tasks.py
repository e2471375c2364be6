"""The benchmark's tasks: the one table of them (``TASKS``), each a named, versioned
configuration of ``FourPostEnv`` with a fixed held-out evaluation set.

Every task is the residual task of ``FourPostEnv`` (its manual) on PID+Delta p
(``controllers.kinds.BASELINE``): the agent adds a residual valve current to each post's
PID+Delta p loop, which alone scores 0 and the valve-aware NLC alone 100
(``train/scores.py``). What a task fixes beyond ``FourPostEnv``'s defaults (``COMMON``):
the base loop, the training episodes (``TRAINING_EPISODES``: ISO 8608 classes A-C, 20-60
mph, 4 s, the same as ``roadsim train``'s), the observation clipped to +-``OBSERVATION_CLIP``
scale units (finite bounds), and the road synthesis seeds drawn in training
(``TRAINING_ROAD_SEEDS``). Then its own ``env`` entries (plant, vehicle, sensing).

Names: a task's ``name`` (``track-mismatch``) is its dm_env task
(``roadsim.envs.suite.load("four_post", "track-mismatch")``), its ``roadsim benchmark
--tasks`` word and its key in the benchmark's JSON; its Gymnasium id is
``roadsim/<CamelCase name>-v<VERSION>`` (``roadsim/TrackMismatch-v1``), registered when
``roadsim`` is imported, made by ``gymnasium.make(id)`` without arguments (and
``gymnasium.make_vec``: the batched ``RigVectorEnv``).

Held-out evaluation (``HELDOUT``): the same fixed episodes for every task, each an ISO
8608 class, a road synthesis seed, a speed and a reset seed (the plant draw of
``track-randomized``, the noise of ``track-noisy``). Training never draws them: every
training episode's road seed is drawn from ``TRAINING_ROAD_SEEDS`` = [0, 2^30) (the env's
``road_seeds``), every held-out road seed lies in [2^30, 2^31) (``HELDOUT_SEEDS_FROM``),
and the held-out reset seeds are there too, above the training runs' seeds (the
benchmark refuses a run seed >= 2^30).

Version policy (docs/benchmark.md): any change to a task's dynamics, reward, spaces or
evaluation set (this table, ``COMMON``, ``HELDOUT``, or the code of ``FourPostEnv`` it
runs) makes ``VERSION`` one more for every task; old ids are not kept.
"""

from __future__ import annotations

from dataclasses import dataclass

from roadsim.controllers import kinds
from roadsim.hydraulics.uncertainty import MISMATCH, THESIS_RANGES

VERSION = 1
"""The tasks' version: the ``-v1`` of their Gymnasium ids."""

OBSERVATION_CLIP = 100.0
"""Every observation entry clipped to +-100 scale units (1 m of plate position, 10 m/s,
100 p_S, 100 mm of tracking error, 5 MN, 100 g): beyond anything the rig reaches before
an episode terminates, so the clip only bounds the space."""

HELDOUT_SEEDS_FROM = 2**30
"""Held-out road seeds and reset seeds start here; training road seeds lie below."""

TRAINING_ROAD_SEEDS = (0, HELDOUT_SEEDS_FROM)
"""[low, high) of the road synthesis seeds the training episodes draw (``road_seeds``)."""

TRAINING_EPISODES = {"road": "iso8608:A-C", "speed_mph": (20.0, 60.0), "episode_length": 4.0}
"""Training episodes: an ISO 8608 class A-C road drawn per episode, 20-60 mph, 4 s."""

COMMON = {"controller": kinds.BASELINE, "observation_clip": OBSERVATION_CLIP, "road_seeds": TRAINING_ROAD_SEEDS,
          **TRAINING_EPISODES}
"""What every task sets beyond ``FourPostEnv``'s defaults."""


@dataclass(frozen=True)
class HeldOutEpisode:
    """One held-out evaluation episode: an ISO 8608 class, its synthesis seed, a speed
    [mph] and the reset seed; 4 s long (``TRAINING_EPISODES``' length)."""

    road_class: str
    road_seed: int
    speed_mph: float
    seed: int

    def reset_options(self) -> dict:
        """``reset``'s ``options`` of this episode."""
        return {"road": f"iso8608:{self.road_class}", "road_seed": self.road_seed, "speed_mph": self.speed_mph}


HELDOUT = tuple(HeldOutEpisode(road_class, HELDOUT_SEEDS_FROM + k, speed, HELDOUT_SEEDS_FROM + k)
                for k, (road_class, speed) in enumerate((c, v) for c in "ABC" for v in (25.0, 45.0)))
"""The held-out set: classes A, B, C, each at 25 and 45 mph, one road each (6 episodes)."""


@dataclass(frozen=True)
class Task:
    """A benchmark task.

    Attributes:
      name: the dm_env task and the CLI's word (``track-mismatch``).
      gym_name: the Gymnasium id's name (``TrackMismatch``).
      summary: one line of what it tests.
      env: its ``FourPostEnv`` arguments beyond ``COMMON``.
      heldout: its held-out episodes.
    """

    name: str
    gym_name: str
    summary: str
    env: dict
    heldout: tuple[HeldOutEpisode, ...] = HELDOUT

    @property
    def gym_id(self) -> str:
        return f"roadsim/{self.gym_name}-v{VERSION}"

    def kwargs(self) -> dict:
        """The ``FourPostEnv`` arguments of the task (what ``gymnasium.make(gym_id)`` builds)."""
        return {**COMMON, **self.env}


TASKS = {task.name: task for task in (
    Task("track", "Track", "the bus, nominal plant", {}),
    Task("track-mismatch", "TrackMismatch", "fixed plant mismatch: beta_e -50 %, C_v +15 % against the loops' model",
         {"plant": dict(MISMATCH)}),
    Task("track-randomized", "TrackRandomized",
         "plant drawn per episode: beta_e +-40 %, C_v +-16 %, C_L +-200 %, friction +-100 % (Ch. 4)",
         {"randomize": dict(THESIS_RANGES)}),
    Task("track-noisy", "TrackNoisy", "observation noise 0.02 scale units and a 2-step (4 ms) observation delay",
         {"observation_noise": 0.02, "observation_delay": 2}),
    Task("track-car", "TrackCar", "the passenger car, nominal plant", {"vehicle": "car"}),
    Task("track-truck", "TrackTruck", "the three-axle truck (6 posts, 6 actions), nominal plant",
         {"vehicle": "truck3"}),
)}
"""Task name -> ``Task``: the one list of the benchmark's tasks."""


REPLICATE_ID = f"roadsim/Replicate-v{VERSION}"
"""The ``replicate`` task's Gymnasium id (``envs.replication_env.ReplicateEnv``): beside
``TASKS``, not in it, since its episodes are replications, not tracking runs of
``FourPostEnv``, and its held-out set and comparison are its own
(``replication_env.HELDOUT``, ``roadsim experiment replicate-task``); no dm_env form."""


def task(name: str) -> Task:
    """The task ``name``, or ValueError naming it and the tasks."""
    if name not in TASKS:
        raise ValueError(f"task = {name!r}; allowed: {', '.join(TASKS)}")
    return TASKS[name]


def register() -> None:
    """Registers every task's Gymnasium id (``FourPostEnv`` with the task's arguments; the
    vector entry point ``RigVectorEnv``) and ``REPLICATE_ID``."""
    import gymnasium

    for t in TASKS.values():
        if t.gym_id not in gymnasium.registry:
            gymnasium.register(id=t.gym_id, entry_point="roadsim.envs.rig_env:FourPostEnv",
                               vector_entry_point="roadsim.envs.vector:four_post", kwargs=t.kwargs(),
                               disable_env_checker=False)
    if REPLICATE_ID not in gymnasium.registry:
        gymnasium.register(id=REPLICATE_ID, entry_point="roadsim.envs.replication_env:ReplicateEnv",
                           disable_env_checker=False)
