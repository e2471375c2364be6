"""Copies of the environments: pickle and deepcopy of the single and the vector env step
bit for bit as the original, and freeing a copy leaves the original intact (the plugin's
C++ object lives in MjData.plugin_data: a copied pointer would be freed twice)."""

import copy
import gc
import pickle

import gymnasium as gym
import numpy as np
import pytest

import roadsim  # noqa: F401  (registers the environments)
from roadsim.envs.rig_env import FourPostEnv, SingleActuatorEnv

KW = dict(road="iso8608:B-D", speed_mph=(20, 60), episode_length=0.2, observation_noise=0.01,
          randomize={"bulk_modulus": 0.4, "friction": 1.0})


def _run(env, actions) -> np.ndarray:
    out = []
    for a in actions:
        obs, reward, *_ = env.step(a)
        out.append(np.append(np.ravel(obs), reward))
    return np.concatenate(out)


MAKERS = {"four_post": lambda: FourPostEnv(**KW), "single_actuator": lambda: SingleActuatorEnv(**KW),
          "four_post_vector": lambda: gym.make_vec("roadsim/FourPost-v0", num_envs=3, **KW).unwrapped}


@pytest.mark.parametrize("name", list(MAKERS))
def test_pickled_and_deep_copied_envs_step_as_the_original_after_the_copies_are_freed(name):
    original, untouched = MAKERS[name](), MAKERS[name]()
    actions = np.random.default_rng(2).uniform(-1, 1, (30,) + original.action_space.shape)
    for env in (original, untouched):
        env.reset(seed=7)
        _run(env, actions[:10])
    copies = [pickle.loads(pickle.dumps(original)), copy.deepcopy(original)]
    from_copies = [_run(c, actions[10:]) for c in copies]
    for c in copies:
        c.close()
    del copies, c
    gc.collect()
    expected = _run(untouched, actions[10:])
    assert np.array_equal(_run(original, actions[10:]), expected)
    for trajectory in from_copies:
        assert np.array_equal(trajectory, expected)


def test_a_copy_resets_and_steps_on_its_own():
    env = FourPostEnv(**KW)
    env.reset(seed=3)
    twin = copy.deepcopy(env)
    assert twin.data is not env.data and twin.model is not env.model
    twin.reset(seed=4)
    _run(twin, np.zeros((5, 4)))
    del twin
    gc.collect()
    assert env.task.k[0] == 0 and np.all(np.isfinite(env.step(np.zeros(4))[0]))


@pytest.mark.parametrize("copy_of", [copy.deepcopy, lambda env: pickle.loads(pickle.dumps(env))])
def test_a_vector_envs_copy_keeps_its_shared_info_arrays_read_only(copy_of):
    # the masks, roads and speeds are shared by the steps' infos: a write into one would
    # change every later info, so they are refused, in a copy too
    from roadsim.envs.vector import RigVectorEnv

    venv = RigVectorEnv(2, episode_length=0.2)
    venv.reset(seed=0)
    venv = copy_of(venv)
    _, _, _, _, info = venv.step(np.zeros((2, 4)))
    for key in ("_time", "_FL", "road", "speed_mph"):
        values = info["euclidean_position_error_mm"][key] if key == "_FL" else info[key]
        with pytest.raises(ValueError, match="read-only"):
            values[0] = values[1]
