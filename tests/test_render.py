"""Rendering: the cameras of both rigs frame something and differ, and a video's
exaggerated motion moves more pixels than the true one (offscreen through EGL, in a fresh
interpreter where roadsim is imported before mujoco)."""

import os
import subprocess
import sys

import numpy as np

from roadsim.envs.cameras import exaggerated

FRAMES = """
import numpy as np, roadsim
from roadsim.envs.rig_env import FourPostEnv, SingleActuatorEnv
from roadsim.roads import spec
from roadsim.runs.road_evaluation import evaluate, road_setup
from roadsim.experiments import road_video
from roadsim.setups import ROAD_SIMULATOR
views = {}
for cls in (FourPostEnv, SingleActuatorEnv):
    env = cls(render_mode="rgb_array", episode_length=0.05)
    env.reset(seed=0)
    for name in ("chase", "side", "free"):
        env.camera = name
        frame = env.render()
        assert frame.shape == (360, 640, 3)
        assert frame.std() > 10, (cls.__name__, name)
        views[cls.__name__, name] = frame
    env.close()
assert not np.array_equal(views["FourPostEnv", "chase"], views["FourPostEnv", "side"])
assert not np.array_equal(views["FourPostEnv", "side"], views["FourPostEnv", "free"])
run = evaluate(road_setup("nlc_valve", 35.0, spec.resolve(spec.parse("default"))), t_end=0.6,
               state_every=road_video.frame_stride(ROAD_SIMULATOR.timestep))
moved = {}
for k in (1.0, 50.0):
    frames = road_video.Frames(run, exaggerate=k)
    a, b = frames.frame(1)[:, :640], frames.frame(len(frames) - 1)[:, :640]
    moved[k] = int(np.sum(np.any(a != b, axis=2)))
    frames.close()
assert moved[50.0] > 5 * moved[1.0], moved
print("ok", moved)
"""


def test_cameras_frame_both_rigs_and_exaggeration_shows_the_motion():
    environ = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY", "MUJOCO_GL")}
    run = subprocess.run([sys.executable, "-c", FRAMES], env=environ, capture_output=True, text=True, timeout=300)
    assert run.returncode == 0 and "ok" in run.stdout, run.stderr[-2000:]


def test_exaggerated_scales_the_motion_about_the_rest_pose():
    rest, q = np.array([0.0, 1.0]), np.array([0.001, 1.002])
    np.testing.assert_allclose(exaggerated(q, rest, 50.0), [0.05, 1.1])
    np.testing.assert_array_equal(exaggerated(q, rest, 1.0), q)
