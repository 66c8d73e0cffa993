"""Triangle meshes of MuJoCo geoms, merged per body and colour, for drawing in viser."""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

_G = mujoco.mjtGeom


@dataclass(frozen=True)
class BodyMesh:
    """The geoms of one body that share a colour, as one mesh in the body frame.

    Attributes:
        body: body id.
        vertices: ``(V, 3)`` float32, body frame.
        faces: ``(F, 3)`` uint32.
        rgba: colour (0..1).
    """

    body: int
    vertices: np.ndarray
    faces: np.ndarray
    rgba: tuple[float, float, float, float]


def _box(half: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    c = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], np.float64)
    f = np.array(
        [[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
         [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]]
    )  # fmt: skip
    return c * half, f


def _cylinder(r: float, h: float, n: int = 20) -> tuple[np.ndarray, np.ndarray]:
    a = np.linspace(0, 2 * np.pi, n, endpoint=False)
    ring = np.stack([r * np.cos(a), r * np.sin(a)], axis=1)
    v = np.vstack(
        [np.c_[ring, -h * np.ones(n)], np.c_[ring, h * np.ones(n)], [[0, 0, -h], [0, 0, h]]]
    )
    f = []
    for i in range(n):
        j = (i + 1) % n
        f += [[i, j, n + j], [i, n + j, n + i], [2 * n, j, i], [2 * n + 1, n + i, n + j]]
    return v, np.asarray(f)


def _sphere(r: np.ndarray, n: int = 12, stretch: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """A UV sphere of radii ``r`` (3,), its two halves pulled apart by ``stretch`` along z."""
    th = np.linspace(0, np.pi, n + 1)
    ph = np.linspace(0, 2 * np.pi, 2 * n, endpoint=False)
    v = []
    for t in th:
        for p in ph:
            z = np.cos(t) * r[2]
            v.append(
                [
                    np.sin(t) * np.cos(p) * r[0],
                    np.sin(t) * np.sin(p) * r[1],
                    z + np.sign(z) * stretch,
                ]
            )
    m = len(ph)
    f = []
    for i in range(n):
        for j in range(m):
            a, b = i * m + j, i * m + (j + 1) % m
            f += [[a, a + m, b + m], [a, b + m, b]]
    return np.asarray(v), np.asarray(f)


def geom_mesh(model: mujoco.MjModel, g: int) -> tuple[np.ndarray, np.ndarray] | None:
    """Vertices (geom frame) and faces of geom ``g``; ``None`` for types not drawn (planes)."""
    t, s = int(model.geom_type[g]), model.geom_size[g]
    if t == _G.mjGEOM_BOX:
        return _box(s)
    if t == _G.mjGEOM_CYLINDER:
        return _cylinder(float(s[0]), float(s[1]))
    if t == _G.mjGEOM_SPHERE:
        return _sphere(np.full(3, s[0]))
    if t == _G.mjGEOM_ELLIPSOID:
        return _sphere(np.asarray(s))
    if t == _G.mjGEOM_CAPSULE:
        return _sphere(np.full(3, s[0]), stretch=float(s[1]))
    if t == _G.mjGEOM_MESH:
        mid = int(model.geom_dataid[g])
        v0, nv = int(model.mesh_vertadr[mid]), int(model.mesh_vertnum[mid])
        f0, nf = int(model.mesh_faceadr[mid]), int(model.mesh_facenum[mid])
        return model.mesh_vert[v0 : v0 + nv].astype(np.float64), model.mesh_face[f0 : f0 + nf]
    return None


def body_meshes(
    model: mujoco.MjModel, *, groups: tuple[int, ...] = (0, 1, 2), skip: tuple[str, ...] = ()
) -> list[BodyMesh]:
    """Visual geoms (in ``groups``, names not starting with any of ``skip``) merged per body/colour."""
    parts: dict[tuple[int, tuple[float, ...]], list[tuple[np.ndarray, np.ndarray]]] = {}
    for g in range(model.ngeom):
        if int(model.geom_group[g]) not in groups or model.geom_rgba[g][3] == 0:
            continue
        name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, g) or ""
        if skip and name.startswith(skip):
            continue
        mesh = geom_mesh(model, g)
        if mesh is None:
            continue
        v, f = mesh
        rot = np.zeros(9)
        mujoco.mju_quat2Mat(rot, model.geom_quat[g])
        v = v @ rot.reshape(3, 3).T + model.geom_pos[g]
        key = (int(model.geom_bodyid[g]), tuple(np.round(model.geom_rgba[g], 3)))
        parts.setdefault(key, []).append((v, f))
    out = []
    for (body, rgba), items in parts.items():
        verts, faces, off = [], [], 0
        for v, f in items:
            verts.append(v)
            faces.append(f + off)
            off += len(v)
        out.append(
            BodyMesh(
                body,
                np.vstack(verts).astype(np.float32),
                np.vstack(faces).astype(np.uint32),
                rgba,  # type: ignore[arg-type]
            )
        )
    return out


def hexagon_prism(radius: float, thickness: float) -> tuple[np.ndarray, np.ndarray]:
    """A flat hexagonal cell (pointy side along y), centred, ``thickness`` along z."""
    a = np.pi / 6 + np.arange(6) * np.pi / 3
    ring = np.stack([radius * np.cos(a), radius * np.sin(a)], axis=1)
    h = thickness / 2
    v = np.vstack(
        [np.c_[ring, -h * np.ones(6)], np.c_[ring, h * np.ones(6)], [[0, 0, -h], [0, 0, h]]]
    )
    f = []
    for i in range(6):
        j = (i + 1) % 6
        f += [[i, j, 6 + j], [i, 6 + j, 6 + i], [12, j, i], [13, 6 + i, 6 + j]]
    return v.astype(np.float32), np.asarray(f, np.uint32)
