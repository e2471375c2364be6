"""Speed of the four-poster: the road run, the Gymnasium step and the vector step against
bare MuJoCo, and a reset on a synthesized road.

* ``fourpost_realtime_factor``: the realtime factor of ``roadsim experiment road
  --controller nlc`` (the whole bundled 500 m road's prepared drive at 35 mph under the
  NLC, native loops, 5 kHz, one core), run as that command runs it (``realtime_factor``).
* ``env_vs_bare_mujoco_ratio``: wall time of ``FourPostEnv.step`` (agent 500 Hz, so 10
  physics steps, plus observation, reward and checks) over ``mj_step(nstep=10)`` followed
  by ``mj_forward``, the physics the step runs as plain MuJoCo calls (the env's own skips
  the substeps' sensors, ``backends.step_data``), on a second MjData of the same model that
  follows the env's road: it starts from the env's reset state and gets the episode's next
  reference blocks in its userdata after each step (``TrackingTask.reference_blocks``), as
  the env writes them, so both run the same trajectory bit for bit (zero actions;
  tests/test_benchmarks.py). The plugin's cost depends on the motion (its implicit
  pressure solves iterate until converged; the env's physics measured 91 against 81 us
  per agent step at rest, at 6b9465d, load 0.5), so a baseline at rest would not be the
  step's physics.
* ``vector_env_vs_batch_ratio``: {threads: ratio} for 1 and 2 threads, the throughput of
  ``RigVectorEnv`` with 16 simulations over that of a bare ``mujoco.batch.Batch`` of the
  same models, 16 simulations, stepping ``nstep=10`` then ``mjSTAGE_ACC`` (its physics),
  each simulation following its sub-environment's road in the same way.
* ``env_steps_per_s``, ``vector_env_steps_per_s``: agent steps per second of one env and
  of 16 batched simulations (all of them counted) on one thread.
* ``iso8608_reset_s``: median wall time of ``FourPostEnv.reset`` on a class C ISO 8608
  road (a new road synthesized each time, ``iso8608.synthesize``).

The ratios are medians over rounds of the env and its baseline timed in turn
(``timing.interleaved``).
"""

from __future__ import annotations

from typing import Callable

import mujoco
import numpy as np
from mujoco import batch

from roadsim.benchmarks.timing import interleaved, median_ratio, seconds
from roadsim.envs.physics import RigPhysics, mjdata_array
from roadsim.envs.rig_env import FourPostEnv
from roadsim.experiments import road

VECTOR_SIMULATIONS = 16
VECTOR_THREADS = (1, 2)


def realtime_factor(speed_mph: float = 35.0) -> dict:
    """``roadsim experiment road --controller nlc --speed-mph speed_mph`` itself
    (``road.run`` of its default ``Settings``: ``road_evaluation.evaluate`` of the bundled
    road's drive as ``road_drive`` prepares it, high-passed, faded in and out and checked
    against the rig's limits). Timed, as that command's ``realtime_factor``: its rig run,
    ``rollout_rig`` over the whole drive (each chunk's references, ``mujoco.rollout`` and
    the streamed metrics and fault counts); not the model's compilation, the drive's
    preparation, nor the bus on the road. Simulated [s], wall [s] (simulated over the
    factor) and the factor."""
    result = road.run(road.Settings(controller="nlc", speed_mph=speed_mph), progress=False)
    simulated, factor = result["duration_s"], result["realtime_factor"]
    return {"fourpost_road_simulated_s": simulated, "fourpost_road_wall_s": simulated / factor,
            "fourpost_realtime_factor": factor}


def env_overhead(steps: int = 200, rounds: int = 15) -> dict:
    env = FourPostEnv(episode_length=(rounds + 1) * steps / 500.0 + 1.0)
    env.reset(seed=0)
    model, nsub = env.model, env.config.substeps
    bare, follow = following_data(env)
    zero = np.zeros(4)

    def env_steps():
        for _ in range(steps):
            env.step(zero)

    def bare_steps():
        for _ in range(steps):
            mujoco.mj_step(model, bare, nstep=nsub)
            mujoco.mj_forward(model, bare)
            follow()

    t = interleaved({"env": env_steps, "bare": bare_steps}, rounds)
    env_s = float(np.median(t["env"])) / steps
    return {"env_step_s": env_s, "bare_mujoco_step_s": float(np.median(t["bare"])) / steps,
            "env_vs_bare_mujoco_ratio": median_ratio(t, "env", "bare"), "env_steps_per_s": 1.0 / env_s}


def following_data(env: FourPostEnv) -> tuple[mujoco.MjData, Callable[[], None]]:
    """A bare MjData of ``env``'s model in the state its reset left (keyframe, ctrl and the
    first reference blocks in userdata, forward pass), and the call that, after each agent
    period of plain MuJoCo steps, writes the episode's next reference blocks as the env's
    step does (an env with an inner loop: one without reads none)."""
    model = env.model
    bare = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, bare, env.core.keyframe)
    bare.ctrl[:], bare.userdata[:] = env.data.ctrl, env.data.userdata
    mujoco.mj_forward(model, bare)
    return bare, follower(env, {"userdata": mjdata_array(bare, "userdata")})


def follower(env, arrays: dict) -> Callable[[], None]:
    """Writes the reference blocks of ``env``'s (a ``FourPostEnv`` or ``RigVectorEnv``)
    episodes at agent step k = 1, 2, ... (one per call) into the userdata of ``arrays``
    (``{"userdata": (nsim, nuserdata) array}``), through ``RigPhysics.set_reference_blocks``."""
    physics = RigPhysics(env.core.physics.layout, arrays.get)
    table = env.core.task.reference_blocks()
    k = [0]

    def follow():
        k[0] += 1
        physics.set_reference_blocks(table[:, k[0]])
    return follow


def following_batch(venv, nthread: int) -> tuple[batch.Batch, Callable[[], None]]:
    """``following_data`` for a ``RigVectorEnv``: a bare persistent batch of its models."""
    backend = venv.core.backend
    bare = batch.Batch(venv.core.base_model, venv.num_envs, nthread, persistent=True)
    bare.set_models(venv.core.models)
    bare.reset(keyframe=venv.core.keyframe, stage=mujoco.mjtStage.mjSTAGE_NONE)
    for name in ("ctrl", "userdata"):
        bare.bind(name)[:] = backend.arrays(name)
    bare.forward()
    return bare, follower(venv, {"userdata": bare.bind("userdata")})


def vector_against_batch(nthread: int, steps: int = 50, rounds: int = 9) -> tuple[float, float]:
    """(ratio of throughputs, vector env agent steps per second) on ``nthread`` threads."""
    from roadsim.envs.vector import RigVectorEnv

    n = VECTOR_SIMULATIONS
    venv = RigVectorEnv(n, nthread=nthread, episode_length=(rounds + 1) * steps / 500.0 + 1.0)
    venv.reset(seed=0)
    nsub = venv.config.substeps
    bare, follow = following_batch(venv, nthread)
    actions = np.zeros((n, venv.config.n_posts))

    def vector_steps():
        for _ in range(steps):
            venv.step(actions)

    def batch_steps():
        for _ in range(steps):
            bare.step(nstep=nsub, stage=mujoco.mjtStage.mjSTAGE_ACC)
            follow()

    t = interleaved({"vector": vector_steps, "batch": batch_steps}, rounds)
    return median_ratio(t, "batch", "vector"), n * steps / float(np.median(t["vector"]))


def vector_throughput() -> dict:
    ratios, rates = {}, {}
    for nthread in VECTOR_THREADS:
        ratios[str(nthread)], rates[str(nthread)] = vector_against_batch(nthread)
    return {"vector_env_num_envs": VECTOR_SIMULATIONS, "vector_env_vs_batch_ratio": ratios,
            "vector_env_steps_per_s": rates["1"]}


def iso8608_reset(resets: int = 5) -> dict:
    env = FourPostEnv(road="iso8608:C")
    env.reset(seed=0)
    times = [seconds(lambda: env.reset(seed=s)) for s in range(1, resets + 1)]
    return {"iso8608_reset_s": float(np.median(times))}


def run() -> dict:
    return {**realtime_factor(), **env_overhead(), **vector_throughput(), **iso8608_reset()}
