"""A poke (a click on a cell in the console) presses that cell, on both patches."""

import numpy as np
import pytest

from smi_console.control.commands import Poke
from smi_console.control.loop import TeleopLoop
from smi_console.skin.frame import N_CELLS
from smi_console.sources.sim import POKE_S, SimSource, build_teleop_scene

pytestmark = pytest.mark.slow


@pytest.mark.parametrize("side", ["right", "left"])
def test_a_poke_presses_the_poked_cell_and_reports_it(side):
    k = 0 if side == "left" else 1
    scene = build_teleop_scene(seed=1)
    source = SimSource(scene, seed=1)
    loop = TeleopLoop(scene, source, None)
    loop.run(0.3)
    cells = range(0, N_CELLS, 3)
    hits = 0
    for cell in cells:
        loop.submit(Poke(side, cell))
        forces, status = [], None
        for _ in range(int(POKE_S / 0.01)):
            snap = loop.tick()
            forces.append(snap.frames[k].reshape(N_CELLS, 7)[:, :3].sum(1))
            status = status or source.status().injecting
        assert status[side].poke == cell  # the console shows which cell is pressed
        pressed = np.asarray(forces)[20:].mean(0)  # after the fingertip came down
        assert pressed.max() > 0.1, f"cell {cell}: nothing pressed"
        hits += int(pressed.argmax() == cell)
        loop.run(0.3)
    assert hits >= 0.8 * len(cells), f"{hits} of {len(cells)} pokes pressed their own cell most"
