"""MP4 video of a rollout from a free camera that follows the robot's base.

The robot model has no camera of its own, so a ``mujoco.MjvCamera`` of type FREE is placed
at ``distance`` from the base, looking at it from ``azimuth``/``elevation`` (degrees;
azimuth 90 looks along +y, i.e. a side view of a course running along +x), and follows the
base at every frame. Rendering is offscreen (set ``MUJOCO_GL=egl`` before mujoco is
imported; ``sparsevis.evaluate`` does). Shadows and reflections are off by default: on a
CPU renderer they cost most of the frame time.

Frames: one after the reset, then one after every ``frame_every``-th control step while the
recorded episode lasts, so an episode of ``L`` steps gives ``1 + L // frame_every`` frames,
played at ``fps = 1 / (frame_every * control_dt)`` (real time).
"""

from __future__ import annotations

import os
from typing import Sequence

import numpy as np

__all__ = ["TrackingCamera", "VideoRecorder", "write_mp4"]


class TrackingCamera:
    """Offscreen renderer of one dm_control ``Physics`` from a camera following its base."""

    def __init__(
        self,
        physics,
        *,
        width: int = 320,
        height: int = 240,
        distance: float = 3.0,
        azimuth: float = 90.0,
        elevation: float = -20.0,
        shadows: bool = False,
        reflections: bool = False,
        geom_groups: Sequence[int] = (0, 1, 2, 3),
    ):
        import mujoco

        model = physics.model.ptr
        vis = model.vis.global_
        if width > vis.offwidth or height > vis.offheight:
            raise ValueError(
                f"video size {width}x{height} exceeds the model's offscreen buffer {vis.offwidth}x{vis.offheight}"
            )
        # even sizes (H.264, yuv420p): the schema's relation (VideoOptions), before any rollout
        self._mujoco = mujoco
        self._physics = physics
        self._renderer = mujoco.Renderer(model, height, width)
        cam = mujoco.MjvCamera()
        cam.type = mujoco.mjtCamera.mjCAMERA_FREE
        cam.distance, cam.azimuth, cam.elevation = float(distance), float(azimuth), float(elevation)
        self._camera = cam
        opt = mujoco.MjvOption()
        opt.geomgroup[:] = 0
        for g in geom_groups:
            opt.geomgroup[g] = 1
        self._option = opt
        self._flags = {
            mujoco.mjtRndFlag.mjRND_SHADOW: int(shadows),
            mujoco.mjtRndFlag.mjRND_REFLECTION: int(reflections),
        }
        self.width, self.height = int(width), int(height)

    def render(self, lookat: Sequence[float]) -> np.ndarray:
        """One ``(height, width, 3)`` uint8 frame looking at ``lookat`` (world m)."""
        data = self._physics.data.ptr
        self._camera.lookat[:] = np.asarray(lookat, dtype=np.float64)
        self._renderer.update_scene(data, camera=self._camera, scene_option=self._option)
        for flag, value in self._flags.items():
            self._renderer.scene.flags[flag] = value
        return self._renderer.render().copy()

    def close(self) -> None:
        self._renderer.close()


class VideoRecorder:
    """Collects the frames of one sub-environment's first episode during a rollout."""

    def __init__(self, *, env_index: int = 0, frame_every: int = 4, **camera_kwargs):
        # frame_every >= 1: its rule in the schema (VideoOptions), checked before any rollout
        self.env_index = int(env_index)
        self.frame_every = int(frame_every)
        self._camera_kwargs = camera_kwargs
        self._camera: TrackingCamera | None = None
        self.frames: list[np.ndarray] = []

    def start(self, physics, base_pos) -> None:
        self._camera = TrackingCamera(physics, **self._camera_kwargs)
        self.frames = [self._camera.render(base_pos)]

    def step(self, k: int, base_pos) -> None:
        """Called after control step ``k`` (0-based) while the episode lasts."""
        if self._camera is not None and (k + 1) % self.frame_every == 0:
            self.frames.append(self._camera.render(base_pos))

    def finish(self) -> None:
        if self._camera is not None:
            self._camera.close()
            self._camera = None


def write_mp4(path: str | os.PathLike, frames: Sequence[np.ndarray], fps: float) -> str:
    """Write ``frames`` (uint8 HxWx3) as an H.264 MP4 with imageio-ffmpeg; returns the path."""
    import imageio.v2 as imageio

    if not frames:
        raise ValueError("write_mp4: no frames")
    path = str(path)
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    with imageio.get_writer(
        path,
        fps=float(fps),
        codec="libx264",
        format="FFMPEG",
        macro_block_size=1,
        ffmpeg_log_level="error",
        output_params=["-pix_fmt", "yuv420p"],
    ) as writer:
        for frame in frames:
            writer.append_data(np.asarray(frame, dtype=np.uint8))
    return path
