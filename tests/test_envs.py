"""The Gymnasium environments: registration, the env checker, spaces and errors,
determinism, the batched vector env against single envs, and physical termination."""

import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import roadsim  # noqa: F401  (registers the environments)
from roadsim.envs.rig_env import FourPostEnv, SingleActuatorEnv

SHORT = dict(episode_length=0.1)


@pytest.mark.parametrize("form", ["import roadsim, gymnasium; gymnasium.make('roadsim/FourPost-v0')",
                                  "import gymnasium; gymnasium.make('roadsim:roadsim/SingleActuator-v0')"])
def test_envs_are_made_in_a_fresh_interpreter(form):
    subprocess.run([sys.executable, "-c", form], check=True, timeout=120)


@pytest.mark.parametrize("env_id", ["roadsim/FourPost-v0", "roadsim/SingleActuator-v0"])
def test_gymnasium_env_checker_passes(env_id):
    check_env(gym.make(env_id, **SHORT).unwrapped, skip_render_check=False)


@pytest.mark.parametrize("action, message", [([np.nan, 0, 0, 0], "non-finite"), ([0, 1.5, 0, 0], "outside"),
                                             ([0, 0], "shape")])
def test_bad_actions_are_refused_clearly(action, message):
    env = FourPostEnv(**SHORT)
    env.reset(seed=0)
    with pytest.raises(ValueError, match=message):
        env.step(np.array(action, dtype=float))


def test_bad_constructor_arguments_name_the_parameter():
    with pytest.raises(ValueError, match="controller = 'lqr'"):
        FourPostEnv(controller="lqr")
    with pytest.raises(ValueError, match="agent_rate_hz"):
        FourPostEnv(agent_rate_hz=333.0)
    with pytest.raises(ValueError, match="road"):
        FourPostEnv(road="iso8608:Z")
    with pytest.raises(ValueError, match="randomize"):
        FourPostEnv(randomize={"mass": 0.1})
    with pytest.raises(ValueError, match="tracking_scale_mm"):
        FourPostEnv(tracking_scale_mm=(1.0, 2.0))


def test_reward_is_the_documented_normalized_error_and_effort():
    scale = np.array([0.1, 0.2, 0.4, 0.8])
    env = FourPostEnv(tracking_scale_mm=tuple(scale), effort_weight=0.5, **SHORT)
    env.reset(seed=0)
    action = np.array([0.2, -0.4, 0.0, 0.6])
    _, reward, *_ = env.step(action)
    err_mm = 1e3 * (env.physics.plate_positions()[0] - env.task.reference([0])[0, 0])
    assert reward == pytest.approx(-np.mean((err_mm / scale) ** 2) - 0.5 * np.mean(action**2), rel=1e-12)


MANUAL_SECTIONS = ("## Description", "## Action Space", "## Observation Space", "## Rewards", "## Starting State",
                   "## Episode End", "## Arguments", "## Version History")


@pytest.mark.parametrize("cls", ["FourPostEnv", "SingleActuatorEnv", "RigVectorEnv"])
def test_help_shows_the_manual(cls):
    import pydoc

    from roadsim.envs import rig_env, vector

    text = pydoc.render_doc(getattr(rig_env, cls, None) or getattr(vector, cls), renderer=pydoc.plaintext)
    assert all(section in text for section in MANUAL_SECTIONS)
    assert "| Index | Observation | Unit (scale) |" in text or cls == "RigVectorEnv"


def test_reward_terms_in_info_sum_to_the_reward():
    env = FourPostEnv(effort_weight=0.5, **SHORT)
    env.reset(seed=0)
    venv = gym.make_vec("roadsim/FourPost-v0", num_envs=2, effort_weight=0.5, **SHORT)
    venv.reset(seed=0)
    for a in np.random.default_rng(0).uniform(-1, 1, (5, 4)):
        _, reward, *_, info = env.step(a)
        assert info["reward_effort"] < 0 and reward == info["reward_tracking"] + info["reward_effort"]
        _, rewards, *_, infos = venv.step(np.stack([a, a]))
        np.testing.assert_array_equal(rewards, infos["reward_tracking"] + infos["reward_effort"])
        assert rewards[0] == reward


def _rollout(env, seed, steps, rng_seed=1):
    actions = np.random.default_rng(rng_seed).uniform(-1, 1, (steps,) + env.action_space.shape)
    out = [env.reset(seed=seed)[0]]
    for a in actions:
        obs, reward, term, trunc, _ = env.step(a)
        out.append(np.append(obs, reward))
        if term or trunc:
            break
    return np.concatenate(out)


def test_seeded_resets_reproduce_bit_for_bit():
    kw = dict(road="iso8608:B-D", speed_mph=(20, 60), episode_length=0.1, observation_noise=0.01,
              randomize={"bulk_modulus": 0.4, "friction": 1.0})
    a, b = FourPostEnv(**kw), FourPostEnv(**kw)
    first = _rollout(a, 11, 40)
    assert np.array_equal(first, _rollout(b, 11, 40))
    assert np.array_equal(first, _rollout(a, 11, 40))  # the same env, again
    assert not np.array_equal(first, _rollout(a, 12, 40))


def test_sixteen_vectorized_simulations_equal_sixteen_single_envs_bit_for_bit():
    # per-episode plant draws (each simulation its own model in the batch) and a fixed
    # mismatch included: the plugin must follow each simulation's model
    n, steps = 16, 70
    kw = dict(road="iso8608:B-D", speed_mph=(20, 60), episode_length=0.05, controller="pid_dp",
              randomize={"bulk_modulus": 0.4, "flow_coefficient": 0.16, "friction": 1.0},
              plant={"leakage_internal": 1.0})
    venv = gym.make_vec("roadsim/FourPost-v0", num_envs=n, **kw)
    actions = np.random.default_rng(3).uniform(-1, 1, (steps, n, 4))
    obs0, _ = venv.reset(seed=100)
    vec = [(obs0, np.zeros(n))]
    for a in actions:
        obs, reward, *_ = venv.step(a)
        vec.append((obs, reward))
    for i in range(n):
        env = FourPostEnv(**kw)
        obs, _ = env.reset(seed=100 + i)
        assert np.array_equal(obs, vec[0][0][i])
        pending = False
        for k, a in enumerate(actions):
            if pending:  # NEXT_STEP autoreset, as the vector env does
                (obs, _), reward, pending = env.reset(), 0.0, False
            else:
                obs, reward, term, trunc, _ = env.step(a[i])
                pending = term or trunc
            assert np.array_equal(obs, vec[k + 1][0][i]) and reward == vec[k + 1][1][i], (i, k)


def test_the_vector_env_runs_the_plant_it_is_given():
    from roadsim.envs.vector import RigVectorEnv

    plant = {"bulk_modulus": -0.5, "flow_coefficient": 0.15}
    errors = []
    for kw in ({}, {"plant": plant}):
        venv = RigVectorEnv(2, controller="nlc", episode_length=1.0, **kw)
        venv.reset(seed=0)
        for _ in range(499):
            *_, info = venv.step(np.zeros((2, 4)))
        single = FourPostEnv(controller="nlc", episode_length=1.0, **kw)
        single.reset(seed=0)
        for _ in range(499):
            *_, single_info = single.step(np.zeros(4))
        vector_errors = np.array([info["euclidean_position_error_mm"][w][0] for w in single_info[
            "euclidean_position_error_mm"]])
        np.testing.assert_array_equal(vector_errors, list(single_info["euclidean_position_error_mm"].values()))
        errors.append(vector_errors)
    assert np.all(errors[1] > 1.3 * errors[0])  # the mismatched NLC rings harder (Sec. 4.2 / Table 5-1 runs)


def test_full_current_drives_the_piston_into_the_stroke_end():
    env = SingleActuatorEnv(controller="none", episode_length=2.0)
    env.reset(seed=0)
    for _ in range(1000):
        _, _, term, trunc, info = env.step(np.ones(1))
        if term:
            break
    assert term and info["termination_reason"] == "stroke"
    # the piston moved at the valve's no-load velocity order, not instantly: >= 10 ms
    assert info["time"] > 0.01


def test_zero_residual_reproduces_the_native_road_run():
    from roadsim.roads.drive import prepare
    from roadsim.runs.road_evaluation import rig_for, run_on_rig
    from roadsim.roads.road_profile import load
    from roadsim.assets.vehicles import TRANSIT_BUS

    env = FourPostEnv(agent_rate_hz=5000.0, episode_length=0.2)
    env.reset(seed=0)
    x_env = [env.physics.plate_positions()[0]]
    for _ in range(999):
        env.step(np.zeros(4))
        x_env.append(env.physics.plate_positions()[0])
    inputs, _ = prepare(load("default"), 35 * 0.44704, TRANSIT_BUS.lags())  # the drive the env plays
    x_rig = run_on_rig(rig_for("nlc"), inputs, 999).x
    np.testing.assert_array_equal(np.array(x_env[1:]), x_rig)
    assert np.ptp(x_rig) > 1e-4  # the plates followed the road


def test_rgb_array_rendering_gives_an_image():
    env = FourPostEnv(render_mode="rgb_array", width=160, height=90, **SHORT)
    env.reset(seed=0)
    image = env.render()
    assert image.shape == (90, 160, 3) and image.dtype == np.uint8 and image.std() > 0
    env.close()


def test_a_damping_residual_stops_the_mismatched_nlc_limit_cycle():
    """With beta_e -50 % and C_v +15 % the thesis NLC (66 Hz spool) rings at ~150 Hz with
    a saturated current; the residual path at the loop's rate, -0.8 times the last valve
    current, lowers its loop gain and removes the limit cycle (errors fall ~10x). The
    margin is small: at -0.7 the front-right post of the bundled road, regenerated for the
    IRI fix, still rings, and on its prepared drive FL rings again from about 1.5 s; -0.8
    keeps all four quiet through 2.5 s."""
    plant = {"bulk_modulus": -0.5, "flow_coefficient": 0.15}
    rms = []
    for alpha in (0.0, 0.8):
        env = FourPostEnv(controller="nlc", agent_rate_hz=5000.0, residual_fraction=1.0, plant=plant,
                          episode_length=1.5)
        env.reset(seed=0)
        errors = []
        for _ in range(7500):
            action = np.clip(-alpha * env.physics.valve_currents()[0] / 0.009, -1, 1)
            env.step(action)
            errors.append(env.task.last_error[0].copy())
        rms.append(np.sqrt(np.mean(np.square(errors[2500:]), axis=0)))
    assert np.all(rms[0] > 1e-3) and np.all(rms[1] < 0.3 * rms[0])


@pytest.mark.parametrize("make", [lambda: FourPostEnv(**SHORT), lambda: SingleActuatorEnv(**SHORT),
                                  lambda: gym.make_vec("roadsim/FourPost-v0", num_envs=2, **SHORT)])
def test_spaces_are_float32_with_the_valve_current_bounded_and_hold_the_observations(make):
    env = make()
    space = getattr(env, "single_observation_space", env.observation_space)
    assert space.dtype == np.float32 and env.action_space.dtype == np.float32
    n = env.unwrapped.config.n_posts if hasattr(env, "unwrapped") else 4
    per_post = space.shape[0] // n if n == 1 else (space.shape[0] - 3) // n
    assert np.all(space.high[[p * per_post + 6 for p in range(n)]] == 1.0)
    assert np.isinf(space.high[0]) and np.isinf(space.low[3])
    obs, _ = env.reset(seed=0)
    for _ in range(10):
        assert obs.dtype == np.float32 and env.observation_space.contains(obs)
        obs, *_ = env.step(env.action_space.sample())


@pytest.mark.parametrize("action, message", [(np.zeros((1, 4)), "shape"), (np.zeros(4, dtype=bool), "dtype"),
                                             (np.zeros(4, dtype=complex), "dtype")])
def test_actions_of_another_shape_or_dtype_are_refused(action, message):
    env = FourPostEnv(**SHORT)
    env.reset(seed=0)
    with pytest.raises(ValueError, match=message):
        env.step(action)
    venv = gym.make_vec("roadsim/FourPost-v0", num_envs=2, **SHORT)
    venv.reset(seed=0)
    with pytest.raises(ValueError, match="shape"):
        venv.step(np.zeros(4))


def test_step_before_reset_and_after_the_episode_ended_raises():
    from gymnasium.error import ResetNeeded

    env = FourPostEnv(episode_length=0.01)
    with pytest.raises(ResetNeeded):
        env.step(np.zeros(4))
    env.reset(seed=0)
    for _ in range(5):
        *_, truncated, _ = env.step(np.zeros(4))
    assert truncated
    with pytest.raises(ResetNeeded, match="reset"):
        env.step(np.zeros(4))
    env.reset(seed=0)
    env.step(np.zeros(4))


@pytest.mark.parametrize("kwargs, message", [
    ({"road": "/nonexistent/road.csv"}, "road = '/nonexistent/road.csv'"),
    ({"plant": {"bulk_modulus": -1.5}}, r"plant\['bulk_modulus'\] = -1.5"),
    ({"plant": {"friction": "x"}}, r"plant\['friction'\]"),
    ({"randomize": {"friction": -0.1}}, r"randomize\['friction'\] = -0.1"),
    ({"render_mode": "human"}, "needs a display"),
    ({"width": 0}, "width = 0")])
def test_bad_arguments_fail_at_construction_naming_parameter_and_value(kwargs, message, monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    with pytest.raises(ValueError, match=message):
        FourPostEnv(**kwargs)


def test_reset_options_set_this_episodes_speed_and_road_and_refuse_unknown_keys():
    env = FourPostEnv(road="iso8608:B-D", speed_mph=(20, 60), **SHORT)
    _, info = env.reset(seed=0, options={"speed_mph": 40, "road": "iso8608:C", "road_seed": 5})
    assert info["speed_mph"] == pytest.approx(40) and info["road"] == "iso8608_C_5"
    _, info = env.reset(seed=0)
    assert info["speed_mph"] != pytest.approx(40)
    with pytest.raises(ValueError, match="reset option 'speed'; allowed: road, speed_mph, road_seed"):
        env.reset(options={"speed": 40})
    venv = gym.make_vec("roadsim/FourPost-v0", num_envs=2, **SHORT)
    _, infos = venv.reset(seed=0, options={"speed_mph": 45})
    assert np.allclose(infos["speed_mph"], 45)


def test_vector_info_has_the_single_env_keys_with_masks():
    env = FourPostEnv(**SHORT)
    env.reset(seed=0)
    *_, single = env.step(np.zeros(4))
    venv = gym.make_vec("roadsim/FourPost-v0", num_envs=2, **SHORT)
    venv.reset(seed=0)
    *_, info = venv.step(np.zeros((2, 4)))
    assert {k for k in info if not k.startswith("_")} == set(single)
    assert all(info["_" + k].tolist() == [True, True] for k in single)
    assert info["road"][0] == single["road"] and info["speed_mph"][0] == single["speed_mph"]
    for post, value in single["euclidean_position_error_mm"].items():
        assert info["euclidean_position_error_mm"][post][0] == value
        assert info["euclidean_position_error_mm"]["_" + post].all()


RENDER = """
import gymnasium as gym, roadsim
from gymnasium.utils.env_checker import check_env
for env_id in ("roadsim/FourPost-v0", "roadsim/SingleActuator-v0"):
    env = gym.make(env_id, render_mode="rgb_array", episode_length=0.05)
    check_env(env.unwrapped)
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (360, 640, 3) and frame.std() > 1, frame.shape
    env.close()
print("ok")
"""

BROKEN_GL = """
import mujoco, roadsim
from roadsim.envs.rig_env import FourPostEnv
env = FourPostEnv(render_mode="rgb_array", episode_length=0.05)
env.reset(seed=0)
for _ in range(2):
    try:
        env.render()
    except RuntimeError as e:
        assert "MUJOCO_GL=egl" in str(e) and "\\n" not in str(e), e
    else:
        raise AssertionError("render without GL should raise")
print("ok")
"""


@pytest.mark.parametrize("mujoco_gl", [None, "egl"])
def test_env_checker_with_rendering_without_display(mujoco_gl):
    """Headless, ``MUJOCO_GL`` unset (roadsim selects EGL) or ``egl``: the env checker's
    render check passes on both envs."""
    import os

    environ = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY", "MUJOCO_GL")}
    if mujoco_gl:
        environ["MUJOCO_GL"] = mujoco_gl
    run = subprocess.run([sys.executable, "-c", RENDER], env=environ, capture_output=True, text=True, timeout=300)
    assert run.returncode == 0 and "ok" in run.stdout, run.stderr[-2000:]


def test_render_without_working_gl_raises_one_line_twice_and_never_aborts():
    import os

    environ = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    environ["MUJOCO_GL"] = "glfw"  # no display: GLFW cannot make a context
    run = subprocess.run([sys.executable, "-c", BROKEN_GL], env=environ, capture_output=True, text=True, timeout=300)
    assert run.returncode == 0 and "ok" in run.stdout, run.stderr[-2000:]


@pytest.mark.parametrize("env_id, rig", [("roadsim/FourPost-v0", "four_post"),
                                         ("roadsim/SingleActuator-v0", "single_actuator")])
def test_sb3_ppo_and_sac_train_on_both_envs_without_a_space_warning(env_id, rig):
    import warnings

    from stable_baselines3 import PPO, SAC
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    from roadsim.envs.sb3 import RigSB3VecEnv

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        env = gym.make(env_id, episode_length=0.05)
        sb3_check_env(env.unwrapped)
        PPO("MlpPolicy", env, n_steps=32, batch_size=32, n_epochs=1, device="cpu").learn(32)
        SAC("MlpPolicy", RigSB3VecEnv.make(2, rig, episode_length=0.05), learning_starts=8, batch_size=8,
            device="cpu").learn(24)
    messages = [str(w.message) for w in caught]
    assert not [m for m in messages if "space" in m.lower() or "box" in m.lower() or "float" in m.lower()], messages


@pytest.mark.parametrize("make", [lambda: gym.make("roadsim/FourPost-v0", episode_length=0.05).unwrapped,
                                  lambda: gym.make_vec("roadsim/FourPost-v0", num_envs=2, episode_length=0.05)])
def test_step_and_reset_after_close_raise(make):
    from gymnasium.error import ClosedEnvironmentError

    env = make()
    env.reset(seed=0)
    actions = env.action_space.sample()
    env.step(actions)
    env.close()
    with pytest.raises(ClosedEnvironmentError, match="after close"):
        env.step(actions)
    with pytest.raises(ClosedEnvironmentError, match="after close"):
        env.reset(seed=0)


@pytest.mark.parametrize("argument, value", [("speed_mph", "35"), ("speed_mph", ("30", 40)), ("agent_rate_hz", "500"),
                                             ("preview", 2.0), ("vehicle_accelerations", 1), ("episode_length", True),
                                             ("road", 3), ("controller", None)])
def test_a_constructor_argument_of_the_wrong_type_is_refused_by_name(argument, value):
    with pytest.raises(ValueError, match=f"^{argument} = "):
        gym.make("roadsim/FourPost-v0", **{argument: value})


def test_the_car_env_passes_both_env_checkers_and_tracks_with_its_own_load(tmp_path):
    """``vehicle="car"``: the passenger car on the posts passes Gymnasium's and SB3's
    checks, and its posts carry the car's static wheel loads (its tires' forces at rest:
    the load the posts feel, about 1/12 of the bus's)."""
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    from roadsim.assets import catalog, vehicle_model

    env = gym.make("roadsim/FourPost-v0", vehicle="car", episode_length=0.05)
    check_env(env.unwrapped, skip_render_check=True)
    sb3_check_env(gym.make("roadsim/FourPost-v0", vehicle="car", episode_length=0.05).unwrapped)
    env.reset(seed=0)
    loads = env.unwrapped.physics.load_forces()[0]
    expected = vehicle_model.static_wheel_loads(catalog.VEHICLES["car"])
    np.testing.assert_allclose(loads, [expected[w] for w in ("FL", "FR", "RR", "RL")], rtol=2e-3)


def test_the_truck_env_has_six_posts_and_passes_both_env_checkers():
    """``vehicle="truck3"``: six actions and 6 (7 + 5) + 4 observations (the body and three
    axles), named by wheel in the dm_env form too; Gymnasium's and SB3's checks pass; the
    posts carry the truck's static wheel loads at rest; zero residuals over 0.1 s keep the
    plates within 0.05 mm of the road."""
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    from roadsim.assets import catalog, vehicle_model
    from roadsim.envs import suite

    env = gym.make("roadsim/FourPost-v0", vehicle="truck3", episode_length=0.1)
    assert env.action_space.shape == (6,) and env.observation_space.shape == (6 * 12 + 4,)
    check_env(env.unwrapped, skip_render_check=True)
    sb3_check_env(gym.make("roadsim/FourPost-v0", vehicle="truck3", episode_length=0.05).unwrapped)
    _, info = env.reset(seed=0)
    wheels = ("FL", "FR", "ML", "MR", "RL", "RR")
    assert tuple(info["euclidean_position_error_mm"]) == wheels
    expected = vehicle_model.static_wheel_loads(catalog.VEHICLES["truck3"])
    np.testing.assert_allclose(env.unwrapped.physics.load_forces()[0], [expected[w] for w in wheels], rtol=2e-3)
    terminated = truncated = False
    while not (terminated or truncated):
        _, _, terminated, truncated, info = env.step(np.zeros(6))
    assert truncated and max(info["euclidean_position_error_mm"].values()) < 0.05
    dm = suite.load("four_post", "track_road", task_kwargs={"vehicle": "truck3", "episode_length": 0.05, "random": 0})
    assert list(dm.observation_spec()) == [f"post_{w.lower()}" for w in wheels] + ["vehicle_accelerations"]
    assert dm.action_spec().shape == (6,)
