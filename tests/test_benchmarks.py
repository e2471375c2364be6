"""The speed benchmarks' baselines run the physics of what they are compared with: the bare
MuJoCo calls of ``benchmarks/env_step.py`` follow the env's and the vector env's road bit
for bit, so a ratio measures the env's own cost, not a cheaper motion."""

import mujoco
import numpy as np

from roadsim.benchmarks.env_step import following_batch, following_data
from roadsim.envs.rig_env import FourPostEnv
from roadsim.envs.vector import RigVectorEnv

STEPS = 25


def test_the_bare_mujoco_baseline_follows_the_env_bit_for_bit():
    env = FourPostEnv()
    env.reset(seed=3)
    bare, follow = following_data(env)
    nsub = env.config.substeps
    for _ in range(STEPS):
        env.step(np.zeros(4))
        mujoco.mj_step(env.model, bare, nstep=nsub)
        mujoco.mj_forward(env.model, bare)
        follow()
    assert np.abs(env.data.qvel).max() > 1e-3  # on the road, not at rest
    for name in ("qpos", "qvel", "plugin_state", "sensordata", "userdata"):
        np.testing.assert_array_equal(getattr(bare, name), getattr(env.data, name), err_msg=name)


def test_the_bare_batch_baseline_follows_each_sub_environment_bit_for_bit():
    venv = RigVectorEnv(3, road="iso8608:C")
    venv.reset(seed=5)
    bare, follow = following_batch(venv, nthread=1)
    for _ in range(STEPS):
        venv.step(np.zeros((3, 4)))
        bare.step(nstep=venv.config.substeps, stage=mujoco.mjtStage.mjSTAGE_ACC)
        follow()
    roads = venv.core.backend.arrays("userdata")
    assert not np.array_equal(roads[0], roads[1])  # each its own road
    for name in ("qpos", "qvel", "plugin_state", "sensordata", "userdata"):
        np.testing.assert_array_equal(bare.bind(name), venv.core.backend.arrays(name), err_msg=name)


def test_the_per_post_key_compares_six_posts_with_four_on_the_road():
    from roadsim.benchmarks import rig_step

    result = rig_step.per_post_ratio(steps=50, rounds=1)
    assert set(result) == {"fourpost_road_step_us", "sixpost_road_step_us", "sixpost_step_per_post_vs_fourpost_ratio"}
    assert all(np.isfinite(v) and v > 0 for v in result.values())


def test_the_replication_key_times_iterations_and_the_road_run_of_one_replication():
    from roadsim.benchmarks import replication

    result = replication.run(rounds=2, target_seconds=1.5, identification_s=16.0)
    assert set(result) == {"replication_iteration_s", "replication_road_run_s", "replication_rig_run_s",
                           "replication_iteration_vs_road_run_ratio", "replication_iteration_vs_rig_run_ratio"}
    assert all(np.isfinite(v) and v > 0 for v in result.values())
