"""The 3D view: the MuJoCo robot in viser, patch heatmaps on the shoulders, EE targets.

Geoms are merged per body and colour into one mesh each, attached under a scene node
per body whose pose follows the live loop's views. Each patch is one batched mesh of 43
hexagonal cells (one ``add_batched_meshes_simple`` per patch) whose ``batched_colors``
are replaced when the frame changes. A click on a cell queues a :class:`Poke`; GUI
callbacks only queue intents. The publisher thread never blocks the loop: it reads the
latest immutable view at fixed rates.
"""

from __future__ import annotations

import contextlib
import io
import socket
import threading
import time
from collections.abc import Callable
from typing import Any

import mujoco
import numpy as np

from smi_console.errors import UnknownNameError
from smi_console.server.colors import HEAT_MODALITIES, HeatModality, heat_colors
from smi_console.server.live import Command, LiveLoop, Poke
from smi_console.server.meshes import body_meshes, hexagon_prism
from smi_console.sim import names
from smi_console.skin.frame import N_CELLS, SIDES, side_index
from smi_console.skin.layout import CELL_RADIUS_M
from smi_console.worker import Worker


def free_port(host: str = "127.0.0.1") -> int:
    """A TCP port that is free on ``host`` right now."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind((host if host not in ("", "0.0.0.0") else "127.0.0.1", 0))
        return int(s.getsockname()[1])


def local_poses(
    xpos: np.ndarray, xquat: np.ndarray, parent: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Body poses relative to their parent body, from world poses (vectorised).

    Args:
        xpos: ``(nbody, 3)`` world positions.
        xquat: ``(nbody, 4)`` world orientations (wxyz, unit).
        parent: ``(nbody,)`` parent body ids (the world's parent is itself).
    """
    qp = xquat[parent]
    conj = qp * np.array([1.0, -1.0, -1.0, -1.0])
    d = xpos - xpos[parent]
    # rotate d by conj(qp): v' = v + 2 w (u x v) + 2 u x (u x v), with (w, u) = conj(qp)
    w, u = conj[:, :1], conj[:, 1:]
    t = 2.0 * np.cross(u, d)
    pos = d + w * t + np.cross(u, t)
    a, b = conj, xquat
    quat = np.stack(
        [
            a[:, 0] * b[:, 0] - a[:, 1] * b[:, 1] - a[:, 2] * b[:, 2] - a[:, 3] * b[:, 3],
            a[:, 0] * b[:, 1] + a[:, 1] * b[:, 0] + a[:, 2] * b[:, 3] - a[:, 3] * b[:, 2],
            a[:, 0] * b[:, 2] - a[:, 1] * b[:, 3] + a[:, 2] * b[:, 0] + a[:, 3] * b[:, 1],
            a[:, 0] * b[:, 3] + a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1] + a[:, 3] * b[:, 0],
        ],
        axis=1,
    )
    return pos, quat


def _mat_to_wxyz(mat: np.ndarray) -> np.ndarray:
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.asarray(mat, np.float64).reshape(9))
    return q


def frame_patches_and_arms(m: mujoco.MjModel, d: mujoco.MjData) -> tuple[np.ndarray, np.ndarray]:
    """Where the 3D view's camera starts: looking at both patches and both end effectors,
    from the front and above, far enough for all four to fit a 50 degree view."""
    points = []
    for side in SIDES:
        b = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, names.patch_mount(side))
        if b >= 0:
            points.append(d.xpos[b])
        s = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, f"{side}_ee")
        if s >= 0:
            points.append(d.site_xpos[s])
    if not points:
        torso = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "torso")
        look = d.xpos[torso] if torso >= 0 else np.array([0.0, 0.0, 0.8])
        return look, look + np.array([2.2, -1.9, 0.9])
    pts = np.asarray(points)
    look = pts.mean(axis=0)
    radius = float(np.max(np.linalg.norm(pts - look, axis=1))) + 0.15
    # in front (+x), to the right and above: the patches face sideways (their normals are
    # +-y), so the right one is seen at about 45 degrees and the left one at its edge
    direction = np.array([1.0, -0.85, 0.75])
    distance = radius / np.tan(np.radians(25.0)) + 0.3
    return look, look + direction / np.linalg.norm(direction) * distance


class SceneView:
    """viser server drawing ``model`` from the views of ``loop``.

    Args:
        model: the live loop's model (only its static geometry is read).
        loop: where views come from and pokes go.
        port: viser port (0: a free one).
        pose_hz: body pose update rate.
        heatmap_hz: heatmap colour update rate.
        modality: initial heatmap modality.
        shadows: cast and receive shadows (a shadow map per light: costly without a GPU).
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        loop: LiveLoop,
        *,
        port: int = 0,
        pose_hz: float = 30.0,
        heatmap_hz: float = 30.0,
        modality: HeatModality = "force",
        shadows: bool = False,
    ) -> None:
        self.model = model
        self.loop = loop
        self.port = port
        self.pose_hz = pose_hz
        self.heatmap_hz = heatmap_hz
        self.modality: HeatModality = modality
        self.shadows = shadows
        self.on_modality: Callable[[str], None] | None = None  # told of changes in its GUI
        self._modality_gui: Any = None
        self.server: Any = None
        self._worker = Worker("smi-viser-publisher", self._publish)
        self._bodies: dict[int, Any] = {}
        self._heat: dict[str, Any] = {}
        self._targets: dict[str, Any] = {}
        self._sent_pose: dict[int, np.ndarray] = {}
        self._sent_colors: dict[str, np.ndarray] = {}
        self._lock = threading.Lock()  # the publisher against a rebuild for a new scene
        self.updates = {"pose": 0, "heat": 0}  # messages sent, for the benchmark
        self.cpu_s = {"pose": 0.0, "heat": 0.0}  # publisher-thread CPU time per kind

    def start(self, host: str) -> str:
        """Start viser on ``host`` (the same as FastAPI) and the publisher; returns its URL."""
        import viser

        port = self.port or free_port(host)
        with contextlib.redirect_stdout(io.StringIO()):  # viser prints its own URL box
            self.server = viser.ViserServer(
                host=host, port=port, label="SMI Console", verbose=False
            )
        self.port = int(self.server.get_port())
        self._build()
        self._build_gui()
        self._worker.start()
        shown = "127.0.0.1" if host in ("0.0.0.0", "::", "") else host
        return f"http://{shown}:{self.port}/"

    def stop(self) -> None:
        """Stop the publisher and the viser server."""
        self._worker.stop()
        if self.server is not None:
            with contextlib.redirect_stdout(io.StringIO()):
                self.server.stop()
            self.server = None

    def rebuild(self, model: mujoco.MjModel) -> None:
        """Draw ``model`` instead (the live loop loaded another task's scene)."""
        with self._lock:
            self.model = model
            if self.server is None:
                return
            self.server.scene.reset()
            for d in (self._bodies, self._heat, self._targets, self._sent_pose, self._sent_colors):
                d.clear()
            self._build()

    def _build(self) -> None:
        srv, m = self.server, self.model
        srv.scene.set_up_direction("+z")
        # shadow maps re-render the scene once per light each frame: off by default, since
        # a browser without a GPU renders in software on the CPU the console needs
        srv.scene.configure_default_lights(cast_shadow=self.shadows)
        srv.scene.add_grid("/grid", width=4.0, height=4.0, cell_size=0.25, position=(0, 0, 0.0005))
        d = mujoco.MjData(m)
        key = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_KEY, "home")
        if key >= 0:
            mujoco.mj_resetDataKeyframe(m, d, key)
        mujoco.mj_forward(m, d)
        look, position = frame_patches_and_arms(m, d)
        srv.initial_camera.look_at = tuple(look)
        srv.initial_camera.position = tuple(position)
        # Body nodes nest like the kinematic tree, so a moving base is one update, not 26.
        self._parent = np.asarray(m.body_parentid)
        lpos, lquat = local_poses(d.xpos, d.xquat, self._parent)
        for b in range(1, m.nbody):
            self._bodies[b] = srv.scene.add_frame(
                self._path(b), show_axes=False, position=lpos[b], wxyz=lquat[b]
            )
        for i, bm in enumerate(body_meshes(m, skip=("left_cell", "right_cell"))):
            parent = "/world" if bm.body == 0 else self._path(bm.body)
            srv.scene.add_mesh_simple(
                f"{parent}/mesh{i}",
                bm.vertices,
                bm.faces,
                color=tuple(int(255 * c) for c in bm.rgba[:3]),
                opacity=None if bm.rgba[3] >= 0.999 else float(bm.rgba[3]),
                flat_shading=True,
                cast_shadow=self.shadows,
                receive_shadow=self.shadows,
            )
        verts, faces = hexagon_prism(CELL_RADIUS_M * 0.95, 0.002)
        for side in SIDES:
            bid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, f"{side}_patch_body")
            if bid < 0:
                continue
            rb = d.xmat[bid].reshape(3, 3)
            pos, quats = [], []
            for c in range(N_CELLS):
                sid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, f"{side}_cell{c:02d}")
                rs = d.site_xmat[sid].reshape(3, 3)
                local_r = rb.T @ rs
                pos.append(rb.T @ (d.site_xpos[sid] - d.xpos[bid]) + local_r[:, 2] * 0.004)
                quats.append(_mat_to_wxyz(local_r))
            handle = srv.scene.add_batched_meshes_simple(
                f"{self._path(bid)}/heatmap",
                verts,
                faces,
                batched_wxyzs=np.asarray(quats, np.float32),
                batched_positions=np.asarray(pos, np.float32),
                batched_colors=np.full((N_CELLS, 3), 40, np.uint8),
                cast_shadow=False,
                receive_shadow=False,
            )
            handle.on_click(self._poker(side))
            self._heat[side] = handle

    def _build_gui(self) -> None:
        gui = self.server.gui.add_dropdown(
            "Heatmap", options=HEAT_MODALITIES, initial_value=self.modality
        )
        self._modality_gui = gui

        @gui.on_update
        def _(_: Any) -> None:
            value = gui.value  # read once: a request thread may set it meanwhile
            if value != self.modality:
                if self.on_modality is not None:
                    self.on_modality(value)  # the console sets the shared state and this view
                else:
                    self.set_modality(value)

    def set_modality(self, modality: HeatModality) -> None:
        """Colour the heatmaps by ``modality`` from the next update (and show it in the GUI)."""
        if modality not in HEAT_MODALITIES:
            raise UnknownNameError("heatmap modality", modality, HEAT_MODALITIES)
        self.modality = modality  # the publisher picks it up
        self._sent_colors.clear()
        if self._modality_gui is not None and self._modality_gui.value != modality:
            self._modality_gui.value = modality

    def _path(self, body: int) -> str:
        """Scene-node path of ``body``: ``/robot/<root>/.../<body>``."""
        m, parts = self.model, []
        while body > 0:
            parts.append(mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, body) or f"body{body}")
            body = int(m.body_parentid[body])
        return "/robot/" + "/".join(reversed(parts))

    def _poker(self, side: str) -> Callable[[Any], None]:
        def on_click(event: Any) -> None:
            idx = getattr(event, "instance_index", None)
            if idx is not None and 0 <= int(idx) < N_CELLS:
                cmd: Command = Poke(side=side, cell=int(idx))  # type: ignore[arg-type]
                self.loop.submit(cmd)

        return on_click

    def _publish(self, stop: threading.Event) -> None:
        period = 1.0 / max(self.pose_hz, self.heatmap_hz)
        heat_every = max(1, round(max(self.pose_hz, self.heatmap_hz) / self.heatmap_hz))
        pose_every = max(1, round(max(self.pose_hz, self.heatmap_hz) / self.pose_hz))
        tick, last_seq = 0, -1
        next_t = time.perf_counter()
        while not stop.is_set():
            view = self.loop.snapshot()
            if view.seq != last_seq:
                last_seq = view.seq
                try:
                    with self._lock:
                        c0 = time.thread_time()
                        if tick % pose_every == 0:
                            self._update_poses(view)
                        c1 = time.thread_time()
                        if tick % heat_every == 0:
                            self._update_heat(view.frames)
                        self.cpu_s["pose"] += c1 - c0
                        self.cpu_s["heat"] += time.thread_time() - c1
                except Exception:  # a client hiccup must not end the publisher
                    if stop.is_set():
                        return
            tick += 1
            next_t += period
            delay = next_t - time.perf_counter()
            if delay > 0:
                stop.wait(delay)
            else:
                next_t = time.perf_counter()

    def _update_poses(self, view: Any) -> None:
        if view.xpos is not None and view.xquat is not None and len(view.xpos) == len(self._parent):
            pose = np.hstack(local_poses(view.xpos, view.xquat, self._parent))
            for b, h in self._bodies.items():
                if b >= len(pose):
                    break
                last = self._sent_pose.get(b)
                if last is not None and np.abs(last - pose[b]).max() < 1e-4:
                    continue
                self._sent_pose[b] = pose[b].copy()
                h.position = pose[b, :3]
                h.wxyz = pose[b, 3:]
                self.updates["pose"] += 1
        for side, (pos, wxyz) in view.targets.items():
            name = f"{side}_target"
            h = self._targets.get(name)
            if h is None:
                h = self.server.scene.add_frame(
                    f"/targets/{name}", axes_length=0.06, axes_radius=0.004
                )
                self._targets[name] = h
            h.position = np.asarray(pos)
            h.wxyz = np.asarray(wxyz)

    def _update_heat(self, frames: np.ndarray) -> None:
        for side, h in self._heat.items():
            colors = heat_colors(frames[side_index(side)], self.modality)
            last = self._sent_colors.get(side)
            if last is not None and np.array_equal(last, colors):
                continue
            self._sent_colors[side] = colors
            h.batched_colors = colors
            self.updates["heat"] += 1
