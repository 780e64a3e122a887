"""The composer model's worlds on one Warp device: ``DeviceWorlds`` holds MJWarp's model and
data (the terrain pool's geom fields batched per world), the ray buffers, zero-copy torch
views of both (``views``), and runs what MJWarp runs: the physics sub-steps (a captured CUDA
graph on CUDA), ``step1``, ``reset_data`` and the ray casts, on Warp's stream."""

from __future__ import annotations

import contextlib

import numpy as np
import torch

#: Model fields with a leading world dimension here: the terrain pool's geometry.
BATCHED_GEOM_FIELDS = ("geom_pos", "geom_quat", "geom_size", "geom_aabb", "geom_rbound")


def import_warp():
    try:
        import mujoco_warp as mjw
        import warp as wp
    except ImportError as err:  # pragma: no cover - optional dependency
        raise ImportError(
            "the Warp backend needs the optional extra: pip install -e '.[warp]' (mujoco-warp 4.0.x and warp-lang)"
        ) from err
    return wp, mjw


class DeviceWorlds:
    """``n`` worlds of ``mj_model`` on ``device`` (``cpu``: Warp's CPU device, or CUDA).

    ``n_sub`` physics steps make one control step; ``geomgroup`` is the ray fan's geom group
    (the terrain's); ``nconmax``/``njmax`` MJWarp's contact and constraint capacity per world;
    ``cuda_graph``: capture the sub-steps once and replay them (CUDA only)."""

    def __init__(
        self,
        mj_model,
        n: int,
        device: torch.device,
        n_rays: int,
        geomgroup,
        n_sub: int,
        nconmax: int,
        njmax: int,
        cuda_graph: bool,
    ):
        wp, mjw = import_warp()
        self.wp, self.mjw = wp, mjw
        self.device, self.n_sub, self.n_rays = device, n_sub, n_rays
        self.wdev = "cpu" if device.type == "cpu" else f"cuda:{device.index or 0}"
        with wp.ScopedDevice(self.wdev):
            self.model = mjw.put_model(mj_model, batch_sizes={k: n for k in BATCHED_GEOM_FIELDS})
            self.data = mjw.make_data(mj_model, nworld=n, nconmax=nconmax, njmax=njmax)
            self.reset_mask = wp.zeros(n, dtype=bool)
            self.ray_pnt = wp.zeros((n, n_rays), dtype=wp.vec3)
            self.ray_vec = wp.zeros((n, n_rays), dtype=wp.vec3)
            self.ray_dist = wp.zeros((n, n_rays), dtype=float)
            self.ray_geomid = wp.zeros((n, n_rays), dtype=int)
            self.ray_normal = wp.zeros((n, n_rays), dtype=wp.vec3)
            self.ray_exclude = wp.full(n_rays, -1, dtype=int)
        self.geomgroup = mjw._src.types.vec6(*(int(g) for g in geomgroup))
        t = wp.to_torch
        m, d = self.model, self.data
        #: torch views of MJWarp's arrays (writes go to the device arrays themselves)
        self.views = {
            "qpos": t(d.qpos),
            "qvel": t(d.qvel),
            "ctrl": t(d.ctrl),
            "xpos": t(d.xpos),
            "xmat": t(d.xmat),
            "site_xpos": t(d.site_xpos),
            "actuator_force": t(d.actuator_force),
            "geom_xpos": t(d.geom_xpos),
            "geom_xmat": t(d.geom_xmat),
            "con_geom": t(d.contact.geom),
            "con_worldid": t(d.contact.worldid),
            "con_type": t(d.contact.type),
            "nacon": t(d.nacon),
            "reset_mask": t(self.reset_mask),
            "ray_pnt": t(self.ray_pnt),
            "ray_vec": t(self.ray_vec),
            "ray_dist": t(self.ray_dist),
            "ray_geomid": t(self.ray_geomid),
            **{k: t(getattr(m, k)) for k in BATCHED_GEOM_FIELDS},
        }
        self._graph, self._graph_warm = None, False
        self._use_graph = bool(cuda_graph) and device.type == "cuda"

    @contextlib.contextmanager
    def stream(self):
        """Warp's launches and the caller's torch ops on Warp's stream (CUDA), ordered after the
        caller's stream (its actions) and before it again (our outputs)."""
        if self.device.type != "cuda":
            yield
            return
        caller = torch.cuda.current_stream(self.device)
        ours = self.wp.stream_to_torch(self.wp.get_stream(self.wdev))
        ours.wait_stream(caller)
        with torch.cuda.stream(ours):
            yield
        caller.wait_stream(ours)

    def _substeps(self) -> None:
        mjw, m, d = self.mjw, self.model, self.data
        mjw.step2(m, d)
        for _ in range(self.n_sub - 1):
            mjw.step(m, d)
        mjw.step1(m, d)

    def physics(self) -> None:
        """One control step of physics: dm_control's order (``step2``, ``step`` x (n_sub - 1),
        ``step1``), so that kinematics and contacts belong to the new state."""
        wp = self.wp
        with wp.ScopedDevice(self.wdev):
            if not self._use_graph:
                self._substeps()
                return
            if self._graph is None:
                if not self._graph_warm:  # kernels load (compile) outside a capture
                    self._graph_warm = True
                    self._substeps()
                    return
                with wp.ScopedCapture() as capture:
                    self._substeps()
                self._graph = capture.graph
            wp.capture_launch(self._graph)

    def step1(self) -> None:
        """Kinematics and contacts of the current state, in every world."""
        with self.wp.ScopedDevice(self.wdev):
            self.mjw.step1(self.model, self.data)

    def reset_data(self, mask: torch.Tensor) -> None:
        """MJWarp's ``reset_data`` of the worlds of the bool ``mask``."""
        self.views["reset_mask"].copy_(mask)
        with self.wp.ScopedDevice(self.wdev):
            self.mjw.reset_data(self.model, self.data, self.reset_mask)

    def set_state(self, qpos, qvel, qacc_warmstart=None) -> None:
        """Every world's full state (``(W, nq)``, ``(W, nv)``), then ``step1``; ``qacc_warmstart``
        (W, nv) seeds the solver as MuJoCo's own would be."""
        dev, v = self.device, self.views
        with self.stream():
            v["qpos"].copy_(torch.as_tensor(np.asarray(qpos), dtype=torch.float32, device=dev))
            v["qvel"].copy_(torch.as_tensor(np.asarray(qvel), dtype=torch.float32, device=dev))
            if qacc_warmstart is not None:
                self.wp.to_torch(self.data.qacc_warmstart).copy_(
                    torch.as_tensor(np.asarray(qacc_warmstart), dtype=torch.float32, device=dev)
                )
            self.step1()

    def cast_rays(self, pos_site: torch.Tensor, directions: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """``mujoco_warp.rays`` from ``pos_site`` (W, 3) along ``directions`` (W, n_rays, 3) on
        the terrain's geom group: (distances, hit geom ids), -1 where nothing was hit."""
        v = self.views
        v["ray_pnt"].copy_(pos_site[:, None, :].expand(-1, self.n_rays, -1))
        v["ray_vec"].copy_(directions)
        with self.wp.ScopedDevice(self.wdev):
            self.mjw.rays(
                self.model,
                self.data,
                self.ray_pnt,
                self.ray_vec,
                self.geomgroup,
                True,
                self.ray_exclude,
                self.ray_dist,
                self.ray_geomid,
                self.ray_normal,
            )
        return v["ray_dist"], v["ray_geomid"]
