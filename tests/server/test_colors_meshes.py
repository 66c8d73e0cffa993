"""Heatmap values and colours, and the meshes drawn in the 3D view."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from smi_console.errors import UnknownNameError
from smi_console.server.colors import COLOR_STOPS, cell_values, colormap, heat_colors
from smi_console.server.meshes import body_meshes, geom_mesh, hexagon_prism
from smi_console.skin.frame import N_CELLS, N_CHANNELS


def _frame(force=0.0, prox=0.0, acc=(0.5, 0.5, 0.5), cell=None) -> np.ndarray:
    cells = np.zeros((N_CELLS, N_CHANNELS), np.float32)
    cells[:, 4:7] = 0.5
    rows = slice(None) if cell is None else slice(cell, cell + 1)
    cells[rows, 0:3] = force
    cells[rows, 3] = prox
    cells[rows, 4:7] = acc
    return cells.reshape(-1)


def test_cell_values_per_modality() -> None:
    f = _frame(force=0.6, prox=0.3, acc=(0.5, 0.5, 0.9), cell=7)
    v = {m: cell_values(f, m) for m in ("force", "proximity", "acceleration", "combined")}
    assert v["force"][7] == pytest.approx(0.6) and v["force"][6] == 0
    assert v["proximity"][7] == pytest.approx(0.3)
    assert v["acceleration"][7] == pytest.approx(0.8)  # 2 * |0.4|
    assert v["acceleration"][0] == 0  # 0.5 encodes zero
    assert v["combined"][7] == pytest.approx(0.8)


def test_cell_values_work_on_batches_and_reject_unknown_modalities() -> None:
    f = np.stack([_frame(force=0.2), _frame(force=0.4)])
    assert cell_values(f, "force").shape == (2, N_CELLS)
    with pytest.raises(UnknownNameError, match="combined"):
        cell_values(f, "heat")


def test_colormap_hits_its_end_stops_and_is_monotonic_in_brightness() -> None:
    c = colormap(np.array([0.0, 1.0]))
    assert tuple(c[0]) == COLOR_STOPS[0][1] and tuple(c[1]) == COLOR_STOPS[-1][1]
    ramp = colormap(np.linspace(0, 1, 50)).astype(int).sum(axis=1)
    assert np.all(np.diff(ramp) >= 0)
    assert heat_colors(_frame(force=1.0), "force").shape == (N_CELLS, 3)


def test_geom_meshes_have_the_geom_size() -> None:
    xml = """<mujoco><worldbody><body name="b">
      <geom name="box" type="box" size="0.1 0.2 0.3"/>
      <geom name="cyl" type="cylinder" size="0.05 0.1" pos="1 0 0" rgba="1 0 0 1"/>
      <geom name="cap" type="capsule" size="0.05 0.1" pos="0 1 0"/>
    </body></worldbody></mujoco>"""
    m = mujoco.MjModel.from_xml_string(xml)
    v, f = geom_mesh(m, 0)
    np.testing.assert_allclose(v.max(axis=0), [0.1, 0.2, 0.3])
    assert f.shape == (12, 3)
    v, _ = geom_mesh(m, 2)
    assert v[:, 2].max() == pytest.approx(0.15)  # half length + radius
    meshes = body_meshes(m)
    assert len(meshes) == 2  # grey box + capsule merged, red cylinder apart
    merged = next(b for b in meshes if b.rgba[0] != 1.0)
    assert merged.faces.max() < len(merged.vertices)
    red = next(b for b in meshes if b.rgba[0] == 1.0)
    assert red.vertices[:, 0].min() == pytest.approx(0.95)  # placed at the geom's pos


def test_hexagon_cell_is_flat_and_of_the_given_radius() -> None:
    v, f = hexagon_prism(0.01, 0.002)
    assert np.linalg.norm(v[:6, :2], axis=1) == pytest.approx(np.full(6, 0.01))
    assert np.ptp(v[:, 2]) == pytest.approx(0.002)
    assert f.max() == len(v) - 1


def test_local_poses_recover_the_model_body_frames() -> None:
    from smi_console.server.viser_scene import local_poses

    xml = """<mujoco><worldbody>
      <body name="a" pos="1 0 0" quat="0.7071068 0 0 0.7071068"><geom size="0.1"/>
        <body name="b" pos="0 2 0" quat="0.7071068 0.7071068 0 0"><geom size="0.1"/></body>
      </body></worldbody></mujoco>"""
    m = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    pos, quat = local_poses(d.xpos, d.xquat, np.asarray(m.body_parentid))
    np.testing.assert_allclose(pos[1:], m.body_pos[1:], atol=1e-9)
    np.testing.assert_allclose(quat[1:], m.body_quat[1:], atol=1e-7)
