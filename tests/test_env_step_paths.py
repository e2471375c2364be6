"""The env's fast paths against the plain computation: the physics steps without sensors
(backends.step_data) give the same state and, after the final forward pass, the same
sensors bit for bit as mj_step with every sensor on; the termination checks, made over all
rows at once, keep their order, and one test per kind over all rows agrees with their
table; the observation gathered at once equals the accessors' quantities scaled as the
Observation Space table states."""

import mujoco
import numpy as np
import pytest

from roadsim.envs import backends
from roadsim.hydraulics import schema
from roadsim.envs.rig_env import FourPostEnv


def test_steps_without_sensors_end_in_the_same_state_and_sensors():
    env = FourPostEnv()
    env.reset(seed=1)
    model = env.model
    plain, fast = mujoco.MjData(model), mujoco.MjData(model)
    for d in (plain, fast):
        mujoco.mj_resetDataKeyframe(model, d, env.core.keyframe)
        d.ctrl[:] = 1e-3  # a residual current [A] on each post's loop
        mujoco.mj_forward(model, d)
    for _ in range(20):
        mujoco.mj_step(model, plain, nstep=env.config.substeps)
        mujoco.mj_forward(model, plain)
        backends.step_data(model, fast, env.config.substeps)
    assert model.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_SENSOR == 0  # restored
    for field in ("qpos", "qvel", "plugin_state", "sensordata"):
        assert np.array_equal(getattr(plain, field), getattr(fast, field)), field
    assert np.ptp(plain.sensordata) > 0


def _ordered_pairs(task, checked):
    """[lower bounds | checked] and [checked | upper bounds], the pairs the termination
    checks compare."""
    m = checked.shape[1]
    return (np.concatenate((task._bounds[:, :m], checked), axis=1),
            np.concatenate((checked, task._bounds[:, m:]), axis=1))


def test_termination_reasons_follow_the_documented_order():
    from roadsim.envs.task import TrackingTask

    env = FourPostEnv()
    cfg = env.config
    n, p_s, half = cfg.n_posts, cfg.nominal.supply_pressure, 0.5 * cfg.nominal.stroke * (1 - cfg.stroke_margin)
    task = TrackingTask(cfg, 4)
    # rows: 0 fine; 1 past the stroke with a pressure out of range (pressure comes first);
    # 2 non-finite and flagged diverged (non-finite comes first); 3 integration failure and
    # a pressure below -0.1 p_S (the fault comes first)
    finite = np.array([True, True, False, True])
    x = np.zeros((4, n))
    x[1, 1] = 1.1 * half
    p = np.full((4, 2 * n), 0.5 * p_s)  # (p_b of each post, p_t of each post)
    p[1, n + 1] = 1.6 * p_s
    p[3, 2] = -0.2 * p_s
    faults = np.zeros((4, n), dtype=int)
    faults[2, 1] = schema.FAULTS["diverged"][0]
    faults[3, 3] = schema.FAULTS["integration_failure"][0]
    def reasons():
        state = np.ones((4, 5))
        state[~finite, 3] = np.inf
        return task._termination_reasons(state, faults, *_ordered_pairs(task, np.concatenate((p, x), axis=1)))

    assert reasons()[0] == [None, "pressure", "non_finite", "integration_failure"]
    p[1, n + 1] = 0.5 * p_s
    faults[3, 3] = 0
    out, ended = reasons()
    assert out == [None, "stroke", "non_finite", "pressure"] and ended.tolist() == [False, True, True, True]
    finite[2] = True
    assert reasons()[0][2] == "diverged"
    x[1, 1] = -half  # at the margin: still inside
    assert reasons()[0][1] is None
    x[1, 1] = -1.01 * half
    assert reasons()[0][1] == "stroke"


def test_the_one_test_per_kind_check_names_the_tables_reasons():
    # rows on their bounds (inside), with non-ending fault bits (cavitation, end stop) and
    # finite states, then one entry of one row moved just past a bound, made non-finite or
    # given an ending fault bit: the check over all rows and the full table agree
    from roadsim.envs.task import TrackingTask

    task = TrackingTask(FourPostEnv(randomize={"supply_pressure": 0.1}).config, 8)
    n, rng = task.config.n_posts, np.random.default_rng(0)
    ending = [schema.FAULTS[k][0] for k in ("diverged", "integration_failure")]
    other = [schema.FAULTS[k][0] for k in ("cavitation", "end_stop")]
    lower, upper = task._bounds[:, :3 * n], task._bounds[:, 3 * n:]
    for trial in range(400):
        checked = rng.uniform(lower, upper)
        on_bound = rng.random(checked.shape) < 0.1
        checked[on_bound] = np.where(rng.random(checked.shape) < 0.5, lower, upper)[on_bound]
        faults = rng.choice([0] + other, (8, n))
        state = rng.normal(size=(8, 30))
        r, kind = rng.integers(8), trial % 5
        if kind == 1:
            c = rng.integers(3 * n)
            checked[r, c] = np.nextafter(upper[r, c], np.inf) if rng.random() < 0.5 else np.nextafter(
                lower[r, c], -np.inf)
        elif kind == 2:
            state[r, rng.integers(30)] = rng.choice([np.inf, -np.inf, np.nan])
        elif kind == 3:
            faults[r, rng.integers(n)] |= rng.choice(ending)
        reasons, rows = task._termination_reasons(state, faults, *_ordered_pairs(task, checked))
        table_reasons, table_rows = task._reasons_by_table(state, faults, *_ordered_pairs(task, checked))
        assert reasons == table_reasons and np.array_equal(rows, table_rows)
        assert rows.any() == (kind in (1, 2, 3))


def _table_observation(env) -> np.ndarray:
    """The Observation Space table computed from the named accessors, entry by entry."""
    from roadsim.envs import task as t

    ph, task, cfg = env.physics, env.task, env.config
    x, v, ref = ph.plate_positions()[0], ph.plate_velocities()[0], task.reference([0], 0, cfg.preview + 1)[0]
    p_s = task.params[0].supply_pressure
    i_max = cfg.nominal.valve.current_max
    out = []
    for p in range(cfg.n_posts):
        out += [x[p] / t.POSITION_SCALE, v[p] / t.VELOCITY_SCALE, ph.load_pressures()[0, p] / p_s,
                (x[p] - ref[0, 0, p]) / t.ERROR_SCALE, ph.load_forces()[0, p] / t.FORCE_SCALE,
                ref[0, 1, p] / t.VELOCITY_SCALE, ph.valve_currents()[0, p] / i_max]
        out += [(ref[j, 0, p] - x[p]) / t.ERROR_SCALE for j in range(1, cfg.preview + 1)]
    if task.has_accelerations:
        out += list(ph.vehicle_accelerations()[0] / t.ACCEL_SCALE)
    return np.array(out, dtype=np.float32)


def test_the_gathered_observation_is_the_tables():
    from roadsim.envs.rig_env import SingleActuatorEnv

    rng = np.random.default_rng(2)
    for env in (FourPostEnv(preview=3, randomize={"supply_pressure": 0.1}), SingleActuatorEnv()):
        obs, _ = env.reset(seed=4)
        assert np.array_equal(obs, _table_observation(env))
        for _ in range(30):
            obs, *_ = env.step(rng.uniform(-1, 1, env.action_space.shape))
            assert np.array_equal(obs, _table_observation(env))
        assert np.ptp(obs) > 0


def test_a_state_past_mujocos_limits_ends_the_episode_as_diverged_at_one_substep_per_step():
    # agent at the physics rate: each agent step is one mj_step, whose position check must
    # still see a coordinate past mjMAXVAL (1e10) and reset the state
    env = FourPostEnv(agent_rate_hz=5000.0)
    env.reset(seed=0)
    env.step(np.zeros(4, np.float32))
    env.data.qpos[-1] = 2e10
    mujoco.mj_forward(env.model, env.data)
    _, _, terminated, _, info = env.step(np.zeros(4, np.float32))
    assert terminated and info["termination_reason"] == "diverged"


@pytest.mark.parametrize("where, reason", [("p_t", "pressure"), ("x", "stroke")])
def test_a_step_past_a_bound_in_the_rig_state_ends_with_its_reason(where, reason):
    # end to end through the step's gather: the bounds columns read from the rig's own state
    env = FourPostEnv()
    env.reset(seed=0)
    task, physics, layout = env.task, env.physics, env.physics.layout
    if where == "p_t":  # the FR post's top chamber above 1.5 p_S
        env.data.plugin_state[layout.chambers[1, 1]] = 1.5 * task.params[0].supply_pressure * (1 + 1e-9)
    else:  # the RL plate past the stroke margin
        env.data.qpos[layout.qpos[3]] = 0.5 * task.params[0].stroke * (1 - env.config.stroke_margin) * (1 + 1e-9)
    task.after_step(physics)
    assert task.reasons[0] == reason and task.terminated()[0]
