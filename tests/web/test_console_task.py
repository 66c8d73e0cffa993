"""A demonstration task in a real browser: pick it, run the simulated operator, take over
with an injection, resume, stop, and run it again to success.

The real console (the live loop in its own process, viser, FastAPI) on free loopback
ports, driven through Debian's Chromium by Playwright. Screenshots go to test-artifacts/.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from tests.web.browser import ARTIFACTS, MARKS, browser_page, until

pytestmark = MARKS

SEEDS = (0, 4, 5)  # box placements the shipped model's operator completes offline


@pytest.fixture
def console(tmp_path: Path):
    from smi_console.server.bootstrap import ServeOptions, build_console
    from smi_console.server.config import ServerConfig

    cfg = ServerConfig(
        port=0, viser_port=0, data_dir=tmp_path / "data", models_dir=tmp_path / "models"
    )
    con = build_console(ServeOptions(config=cfg))
    con.start()
    yield con
    con.stop()


def _task(page) -> dict:
    m = json.loads(page.evaluate("JSON.stringify(window.__smi_last || null)") or "null")
    return (m or {}).get("task") or {}


def test_a_task_runs_to_success_in_the_browser(console) -> None:
    with browser_page() as page:
        page.goto(console.url)
        page.wait_for_selector("body[data-ready='1']")
        panel = page.locator("#task-panel")
        assert panel.get_attribute("data-task") == "none"
        assert page.is_disabled("#btn-demo")  # nothing to run in the plain scene

        # pick the task: the live loop rebuilds its scene, the 3D view draws the box
        page.select_option("#task-pick", "box")
        until(lambda: panel.get_attribute("data-task") == "box", 60, "the box scene")
        view = console.scene_view
        box = view.model.body("box").id
        assert box in view._bodies and view._path(box).endswith("/box")
        assert "move box" in page.inner_text("#task-state")
        assert page.locator("#task-steps li").count() == 6
        page.screenshot(path=str(ARTIFACTS / "task-01-loaded.png"))
        page.click("#btn-3d")  # software WebGL takes most of a core: off for the runs

        # run, take over with an injection, resume, stop
        page.click("#btn-demo")
        until(lambda: panel.get_attribute("data-state") == "running", 30, "the demo to run")
        assert _task(page)["seed"] == 0
        page.fill("#inj-duration", "0.5")
        page.select_option("#inj-motion", "no-touch")
        page.click("#btn-inject")
        until(lambda: panel.get_attribute("data-state") == "taken-over", 10, "the take-over")
        assert "taken over" in page.inner_text("#task-state")
        assert page.is_enabled("#btn-demo-resume")
        page.click("#btn-demo-resume")
        until(lambda: panel.get_attribute("data-state") == "running", 10, "the resume")
        page.click("#btn-demo-stop")
        until(lambda: panel.get_attribute("data-state") == "loaded", 10, "the stop")

        # a run from the home pose, left alone, to success
        outcomes = []
        for seed in SEEDS:
            page.fill("#task-seed", str(seed))
            page.click("#btn-demo")
            until(lambda s=seed: _task(page).get("seed") == s, 10, "the new run")
            state = until(
                lambda: (
                    panel.get_attribute("data-state") in ("success", "failed")
                    and panel.get_attribute("data-state")
                ),
                180,
                "the demo's outcome",
            )
            t = _task(page)
            outcomes.append((seed, state, t["elapsed_s"], t["motions"], t["message"]))
            if state == "success":
                break
        print("box demo in the browser (seed, outcome, s, motions, message):", outcomes)
        assert outcomes[-1][1] == "success", outcomes
        assert len(outcomes) == 1 or all(o[1] == "failed" for o in outcomes[:-1])
        assert "success" in page.inner_text("#task-state")
        assert page.locator("#task-steps li.done").count() == 6
        assert "motions" in page.inner_text("#task-info")
        page.screenshot(path=str(ARTIFACTS / "task-02-success.png"))
