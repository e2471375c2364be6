"""MP4 of a road run (``roadsim experiment road --video``): the bus on the rig from one of
the cameras of ``envs/cameras.py``, offscreen, beside the four plates' tracking errors up to
the frame's time. The displayed motion can be exaggerated about the rest pose
(``exaggerate``, stated on every frame). Headless machines need MUJOCO_GL=egl (roadsim
selects it when imported first); the frames are written with imageio's ffmpeg writer.
"""

from __future__ import annotations

import mujoco
import numpy as np
from tqdm import tqdm

from roadsim import plotting
from roadsim.envs.cameras import camera, exaggerated
from roadsim.runs.road_evaluation import RoadEvaluation
from roadsim.roads.road_profile import WHEELS
from roadsim.controllers import kinds

FPS = 25
"""Frames per second."""
PANEL_WIDTH = 480
"""Width of the error panel beside the rendered view [pixels]."""


def frame_stride(timestep: float, fps: int = FPS) -> int:
    """Physics steps of ``timestep`` [s] per video frame."""
    return max(1, int(round(1.0 / (fps * timestep))))


class Frames:
    """The video's frames of ``evaluation``: the view ``camera_name`` at ``width`` x
    ``height`` beside an error panel ``PANEL_WIDTH`` wide, motion times ``exaggerate``.
    ``frame(k)`` is frame k as an (height, width + PANEL_WIDTH, 3) uint8 array; ``close``."""

    def __init__(self, evaluation: RoadEvaluation, fps: int = FPS, width: int = 640, height: int = 360,
                 camera_name: str = "chase", exaggerate: float = 1.0):
        if evaluation.states is None:
            raise ValueError("the evaluation has no states: evaluate with state_every=frame_stride(timestep)")
        if not (np.isfinite(exaggerate) and exaggerate > 0):
            raise ValueError(f"exaggerate = {exaggerate!r}; allowed: a factor > 0")
        plt = plotting.pyplot()
        self.evaluation, self.fps, self.exaggerate = evaluation, fps, exaggerate
        self.model = model = evaluation.model
        self.data = mujoco.MjData(model)
        self.rest = model.key_qpos[0].copy() if model.nkey else model.qpos0.copy()
        self.stride = frame_stride(model.opt.timestep, fps)
        self.err_mm = 1e3 * (evaluation.x - evaluation.reference)
        self.renderer = mujoco.Renderer(model, height, width)
        self.cam = camera(model, camera_name)
        dpi = 100
        self.fig, self.ax = plt.subplots(figsize=(PANEL_WIDTH / dpi, height / dpi), dpi=dpi)
        limit = max(1e-3, float(np.max(np.abs(self.err_mm))))
        self.lines = [self.ax.plot([], [], lw=0.8, label=w)[0] for w in WHEELS]
        self.window_s = 2.0
        self.ax.set(xlim=(-self.window_s, 0.0), ylim=(-limit, limit), xlabel="time before the frame [s]",
                    ylabel="plate error x_p - x_d [mm]")
        self.ax.grid(True, alpha=0.3)
        self.ax.legend(fontsize=7, loc="upper left", ncol=4)
        name = kinds.label(evaluation["controller"])
        self.title = f"{name}, {evaluation['speed_mph']:g} mph" + (
            f", motion x{exaggerate:g}" if exaggerate != 1 else "")
        self.text = self.ax.set_title("", fontsize=8, animated=True)
        for line in self.lines:
            line.set_animated(True)
        self.fig.subplots_adjust(left=0.16, right=0.97, top=0.9, bottom=0.15)
        self.fig.canvas.draw()  # the static panel once; each frame blits its lines and title on it
        self.background = self.fig.canvas.copy_from_bbox(self.fig.bbox)

    def __len__(self) -> int:
        return len(self.evaluation.states)

    def frame(self, k: int) -> np.ndarray:
        model, data, t = self.model, self.data, self.evaluation.t
        mujoco.mj_setState(model, data, self.evaluation.states[k], mujoco.mjtState.mjSTATE_FULLPHYSICS)
        data.qpos[:] = exaggerated(data.qpos, self.rest, self.exaggerate)
        mujoco.mj_kinematics(model, data)
        self.renderer.update_scene(data, camera=self.cam)
        image = self.renderer.render()
        end = (k + 1) * self.stride
        window = slice(max(0, end - int(round(self.window_s * self.fps)) * self.stride), end)
        canvas = self.fig.canvas
        canvas.restore_region(self.background)
        for i, line in enumerate(self.lines):
            line.set_data(t[window] - t[end - 1], self.err_mm[window, i])
            self.ax.draw_artist(line)
        self.text.set_text(f"{self.title}, t = {data.time:5.2f} s")
        self.fig.draw_artist(self.text)
        panel = np.array(canvas.buffer_rgba())[:, :, :3]
        return np.hstack([image, panel])

    def close(self) -> None:
        import matplotlib.pyplot as plt

        plt.close(self.fig)
        self.renderer.close()


def write(evaluation: RoadEvaluation, path, seconds: float | None = 10.0, fps: int = FPS, width: int = 640,
          height: int = 360, progress: bool = True, camera_name: str = "chase", exaggerate: float = 1.0) -> int:
    """Writes the video of ``evaluation`` (``evaluate(..., state_every=frame_stride(dt))``)
    to ``path``: its first ``seconds`` (None: all), from ``camera_name``, the motion times
    ``exaggerate``. Returns the number of frames."""
    import imageio.v2 as imageio  # imported only when a video is asked for

    frames = Frames(evaluation, fps, width, height, camera_name, exaggerate)
    n_frames = len(frames) if seconds is None else min(len(frames), int(seconds * fps))
    try:
        with imageio.get_writer(str(path), fps=fps, codec="libx264", quality=7, macro_block_size=8) as out:
            for k in tqdm(range(n_frames), disable=not progress, desc="video", unit="frame"):
                out.append_data(frames.frame(k))
    finally:
        frames.close()
    return n_frames
