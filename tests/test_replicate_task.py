"""The ``replicate`` task (``envs.replication_env``): both env checkers silent, and its
constant-gain action reproducing ``roadsim replicate``'s iteration errors for the same
target, identification and gain, on the nominal bus and through a model error (a target
made by the bus with 20 % more sprung mass, given to ``roadsim replicate`` as a vehicle
file)."""

import pathlib
import re
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import roadsim  # noqa: F401  (registers the task)
from roadsim.assets import catalog
from roadsim.envs import tasks
from roadsim.envs.replication_env import ReplicateEnv, ReplicationTarget
from roadsim.experiments import replicate

SHORT = {"target_seconds": 3.0, "identification_s": 8.0, "frf_resolution_hz": 1.0, "band_hz": (1.0, 30.0)}


def test_the_task_passes_both_checkers_without_a_warning():
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        env = gym.make(tasks.REPLICATE_ID)
        check_env(env.unwrapped, skip_render_check=True)
        sb3_check_env(env.unwrapped)
        env.reset(seed=0)
        env.step(env.action_space.sample())
    space = env.observation_space
    assert space.dtype == np.float32 and env.action_space.dtype == np.float32
    assert np.all(np.isfinite(space.low)) and np.all(np.isfinite(space.high))


@pytest.mark.parametrize("heavier", [False, True])
def test_a_constant_gain_reproduces_roadsim_replicates_iterations(tmp_path, heavier):
    gain = 0.8
    env = ReplicateEnv(**SHORT)
    target = ReplicationTarget("B", 5, 35.0, sprung_mass_factor=1.2 if heavier else 1.0)
    _, info = env.reset(options={"target": target})
    ours = [info["rms_error_pct"]]
    for _ in range(2):
        _, _, terminated, truncated, info = env.step(np.full(env.action_space.shape, 2 * gain / 1.5 - 1))
        ours.append(info["rms_error_pct"])
    vehicle = {}
    if heavier:  # the model error as a lab gives it: a vehicle file
        text = pathlib.Path(catalog.VEHICLES["bus"].source).read_text()
        mass = float(re.search(r"^mass_kg = ([0-9.e+]+)", text, re.M).group(1))
        heavy = tmp_path / "bus_plus20.toml"
        heavy.write_text(re.sub(r"^mass_kg = [0-9.e+]+", f"mass_kg = {1.2 * mass!r}", text, count=1, flags=re.M))
        vehicle = {"target_vehicle": str(heavy)}
    result = replicate.run(replicate.Settings(
        controller="pid_dp", target="onroad:iso8608:B:5", speed_mph=35.0, iterations=2, all_iterations=True,
        gain=(gain,), **SHORT, **vehicle), progress=False)
    theirs = [h["rms_error_pct"] for h in result["iterations"]]
    assert len(theirs) == len(ours) == 3
    for a, b in zip(ours, theirs):
        np.testing.assert_allclose(list(a.values()), list(b.values()), rtol=1e-9)
