"""The benchmark's tasks (``roadsim.envs.tasks``): every id made without arguments, both
env checkers silent, finite float32 spaces, the dm_env form, held-out and training seeds
disjoint, the observation delay and clip, and one seed giving one trajectory in the
single, the batched and a subprocess vector env."""

import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import roadsim  # noqa: F401  (registers the tasks)
from roadsim.envs import suite, tasks
from roadsim.envs.rig_env import FourPostEnv

IDS = [t.gym_id for t in tasks.TASKS.values()]


@pytest.mark.parametrize("env_id", IDS)
def test_every_task_passes_both_checkers_without_a_warning(env_id):
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        env = gym.make(env_id)
        check_env(env.unwrapped, skip_render_check=True)
        sb3_check_env(gym.make(env_id).unwrapped)
        env.reset(seed=0)
        env.step(env.action_space.sample())  # through gymnasium's passive checker too
    space = env.observation_space
    assert space.dtype == np.float32 and env.action_space.dtype == np.float32
    assert np.all(np.isfinite(space.low)) and np.all(np.isfinite(space.high))
    assert np.all(env.action_space.low == -1) and np.all(env.action_space.high == 1)


def test_ids_are_versioned_camel_case_names_of_the_tasks():
    assert IDS == ["roadsim/Track-v1", "roadsim/TrackMismatch-v1", "roadsim/TrackRandomized-v1",
                   "roadsim/TrackNoisy-v1", "roadsim/TrackCar-v1", "roadsim/TrackTruck-v1"]
    assert gym.make("roadsim/TrackTruck-v1").action_space.shape == (6,)
    assert gym.make("roadsim/TrackCar-v1").unwrapped.config.vehicle == "car"


def test_the_v0_ids_keep_their_infinite_bounds():
    assert np.isinf(gym.make("roadsim/FourPost-v0").observation_space.high[0])


def test_held_out_road_seeds_and_reset_seeds_lie_outside_the_training_draws():
    env = gym.make("roadsim/Track-v1").unwrapped
    low, high = env.config.road_seeds
    for t in tasks.TASKS.values():
        for episode in t.heldout:
            assert not low <= episode.road_seed < high
            assert episode.seed >= 2**30


def test_a_training_episode_draws_its_road_from_the_training_seeds(monkeypatch):
    from roadsim.roads import spec

    drawn = []
    original = spec.iso8608_profile
    monkeypatch.setattr(spec, "iso8608_profile", lambda c, seed, length: drawn.append(seed) or original(c, seed, length))
    env = gym.make("roadsim/Track-v1")
    for s in range(5):
        env.reset(seed=s)
    assert len(drawn) == 5 and all(0 <= d < 2**30 for d in drawn)


def test_observation_delay_shows_the_reading_of_steps_before():
    plain = FourPostEnv(episode_length=0.05)
    delayed = FourPostEnv(episode_length=0.05, observation_delay=2)
    first, _ = plain.reset(seed=3)
    assert np.array_equal(delayed.reset(seed=3)[0], first)
    seen, lagged = [first], []
    for _ in range(6):
        action = np.full(4, 0.3)
        seen.append(plain.step(action)[0])
        lagged.append(delayed.step(action)[0])
    assert np.array_equal(lagged[0], first) and np.array_equal(lagged[1], first)
    for k in range(2, 6):
        assert np.array_equal(lagged[k], seen[k - 1])  # step k+1 shows the reading after step k-1


def test_observation_clip_bounds_every_entry():
    env = FourPostEnv(episode_length=0.05, observation_clip=1.0)
    obs, _ = env.reset(seed=0)
    assert np.all(np.abs(obs) <= 1.0) and env.observation_space.high.max() == 1.0
    assert np.max(np.abs(FourPostEnv(episode_length=0.05).reset(seed=0)[0])) > 1.0  # something was clipped


def _run(step, first, n=12):
    actions = np.random.default_rng(7).uniform(-1, 1, (n, 4)).astype(np.float32)
    observations = [first]
    for a in actions:
        observations.append(step(a))
    return np.array(observations)


def test_one_seed_one_trajectory_in_single_vector_and_subprocess_envs():
    env_id = "roadsim/TrackNoisy-v1"  # noise and delay: the generators and the history carried alike
    single = gym.make(env_id)
    expected = _run(lambda a: single.step(a)[0], single.reset(seed=11)[0])
    again = gym.make(env_id)
    assert np.array_equal(_run(lambda a: again.step(a)[0], again.reset(seed=11)[0]), expected)
    batched = gym.make_vec(env_id, num_envs=2)
    got = _run(lambda a: batched.step(np.stack([a, a]))[0][0], batched.reset(seed=11)[0][0])
    assert np.array_equal(got, expected)
    async_env = gym.vector.AsyncVectorEnv([lambda: gym.make(env_id)] * 2)
    try:
        got = _run(lambda a: async_env.step(np.stack([a, a]))[0][0], async_env.reset(seed=11)[0][0])
    finally:
        async_env.close()
    assert np.array_equal(got, expected)


def test_dm_env_tasks_match_the_gymnasium_ids():
    env = suite.load("four_post", "track-mismatch", task_kwargs={"random": 4})
    step = env.reset()
    gym_env = gym.make("roadsim/TrackMismatch-v1")
    obs, _ = gym_env.reset(seed=4)
    assert np.array_equal(np.concatenate(list(step.observation.values())), obs)
    action = np.full(4, 0.2, dtype=np.float32)
    step = env.step(action)
    obs, reward, *_ = gym_env.step(action)
    assert np.array_equal(np.concatenate(list(step.observation.values())), obs) and step.reward == reward
    with pytest.raises(ValueError, match="task_name = 'track'"):
        suite.load("single_actuator", "track")


def test_an_unknown_task_is_refused_naming_the_tasks():
    with pytest.raises(ValueError, match="task = 'walk'; allowed: track, track-mismatch"):
        tasks.task("walk")
