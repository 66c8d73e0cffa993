"""End to end in headless Chromium: open, inject, record, relabel, undo, retrain, activate, e-stop.

Runs the real console (simulated robot, viser, FastAPI) on free loopback ports and drives
Debian's Chromium through Playwright. A screenshot of each step goes to test-artifacts/.
"""

from __future__ import annotations

import json
import threading
import time
from pathlib import Path

import httpx
import numpy as np
import pytest

from smi_console.classes import CLASS_SLUGS
from tests.web.browser import ARTIFACTS, MARKS, TIMEOUT_SCALE, browser_page, until

pytestmark = MARKS

# Filled width (0..1) of class k's bar on a probability canvas, read from its pixels.
BAR_FILL_JS = """([id, k]) => {
  const c = document.getElementById(id), ctx = c.getContext("2d");
  const rowH = c.height / 17, x0 = 118, w = c.width - 118 - 40;
  const px = ctx.getImageData(x0, Math.floor(k * rowH + rowH / 2), w, 1).data;
  let filled = 0;
  for (let i = 0; i < w; i++) {
    const [r, g, b] = [px[4 * i], px[4 * i + 1], px[4 * i + 2]];
    if (Math.abs(r - 0x2c) + Math.abs(g - 0x33) + Math.abs(b - 0x3d) > 24) filled++;
  }
  return filled / w;
}"""
XSS = '<img src=x onerror="window.__xss=1">'


# animation frames the 3D view's page grants per second, over 2 s
FPS_PROBE = """() => new Promise((done) => {
  let n = 0; const t0 = performance.now();
  const f = () => { n++; const dt = performance.now() - t0;
    if (dt < 2000) requestAnimationFrame(f); else done(n / (dt / 1000)); };
  requestAnimationFrame(f);
})"""


@pytest.fixture
def console(tmp_path: Path):
    from smi_console.server.bootstrap import ServeOptions, build_console
    from smi_console.server.config import ServerConfig

    # "nice", not SCHED_IDLE: software WebGL in headless Chromium keeps both cores of a
    # small CI machine busy, and an idle-class trainer would then never get a time slice.
    cfg = ServerConfig(
        port=0,
        viser_port=0,
        data_dir=tmp_path / "data",
        models_dir=tmp_path / "models",
        train_priority="nice",
    )
    con = build_console(ServeOptions(config=cfg))
    con.start()
    yield con
    con.stop()


def _click_at(view, cam, pos: np.ndarray) -> dict[str, float]:
    """Click the page's 3D view where the world point ``pos`` is drawn by camera ``cam``."""
    import mujoco

    canvas = view.locator("canvas[data-engine]")  # three.js's (viser has other canvases)
    box = canvas.bounding_box()
    rot = np.empty(9)
    mujoco.mju_quat2Mat(rot, np.asarray(cam.wxyz, float))
    x, y, z = rot.reshape(3, 3).T @ (pos - np.asarray(cam.position))
    assert z > 0, "the cell is behind the 3D view's camera"
    f = box["height"] / 2 / np.tan(cam.fov / 2)
    at = {"x": box["width"] / 2 + f * x / z, "y": box["height"] / 2 + f * y / z}
    assert 0 < at["x"] < box["width"] and 0 < at["y"] < box["height"], at
    canvas.click(position=at)
    return at


class _ViewWatch:
    """What the 3D view shows of a patch, sampled every 20 ms on a thread: the largest
    change of each cell's colour since the start, and the hand's distance to ``pos``."""

    def __init__(self, scene_view, side: str, pos: np.ndarray) -> None:
        import mujoco

        self.cells = scene_view._heat[side]
        body = mujoco.mj_name2id(scene_view.model, mujoco.mjtObj.mjOBJ_BODY, f"{side}_hand")
        self.hand = scene_view._bodies[body]  # a child of the world: its pose is the world's
        self.pos = pos
        self.colour0 = np.asarray(self.cells.batched_colors, int).copy()
        self.colour = np.zeros(len(self.colour0))
        self.hand_first = self.hand_min = self._hand()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _hand(self) -> float:
        return float(np.linalg.norm(np.asarray(self.hand.position) - self.pos))

    def _run(self) -> None:
        while not self._stop.wait(0.02):
            change = np.abs(np.asarray(self.cells.batched_colors, int) - self.colour0).max(1)
            np.maximum(self.colour, change, out=self.colour)
            self.hand_min = min(self.hand_min, self._hand())

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(1.0)


class Flow:
    """The page and the console under test, with one method per step of the flow."""

    def __init__(self, console, page) -> None:
        self.console, self.state, self.page = console, console.state, page
        self.job: dict = {}

    def last(self) -> dict:
        return json.loads(self.page.evaluate("JSON.stringify(window.__smi_last || null)") or "null")

    def shot(self, name: str) -> None:
        self.page.screenshot(path=str(ARTIFACTS / f"{name}.png"))

    def record(self, label_select: str) -> None:
        state, n0 = self.state, self.state.revs.store
        self.page.select_option("#rec-label", label_select)
        self.page.click("#btn-record")
        until(lambda: (state.recording or {}).get("finished"), 60, "the recording")
        assert "error" not in state.recording, state.recording
        until(lambda: state.revs.store > n0, 30, "the store revision")

    def open(self) -> None:
        self.page.goto(self.console.url)
        self.page.wait_for_selector("body[data-ready='1']")
        until(self.last, 30, "the first stream message")
        src = self.page.get_attribute("#viser", "src")
        assert src.startswith("/viser/?websocket="), src  # through the console's relay

        def frame():
            f = self.page.query_selector("#viser").content_frame()
            return f if f is not None and "/viser/" in f.url else None

        view = until(frame, 30, "the 3D view's frame")
        # viser drew its scene: a canvas with a size (the first one stays 0x0 until the
        # layout settles, which on a slow CPU under the suite's load took over 30 s)
        view.wait_for_function(
            "() => [...document.querySelectorAll('canvas')].some(c => c.width > 0 && c.height > 0)",
            timeout=60_000 * TIMEOUT_SCALE,
        )
        fps = view.evaluate(FPS_PROBE)  # the page's render loop, behind the cap
        assert 3 < fps <= 1.1 * self.state.config.view_fps, fps
        # one heatmap modality for the page and the 3D view, both ways
        self.page.select_option("#modality", "proximity")
        until(lambda: self.state.scene_view.modality == "proximity", 10, "the 3D modality")
        with httpx.Client(base_url=self.console.url) as c:  # as another tab would
            assert c.put("/api/view", json={"modality": "acceleration"}).status_code == 200
            assert c.put("/api/view", json={"modality": "sound"}).status_code in (400, 404, 422)
        until(lambda: self.page.input_value("#modality") == "acceleration", 10, "the page selector")
        self.page.select_option("#modality", "force")
        until(lambda: self.state.heat_modality == "force", 10, "the modality back")
        self.no_software_notice_over_the_view(view)
        self.poke_a_cell_in_3d(view)
        self.shot("01-open")
        self.page.click("#btn-3d")  # software WebGL takes ~1.7 cores: off for the rest
        self.teleop_on()

    def teleop_on(self) -> None:
        """The console starts with teleop off and says how to turn it on; T does."""
        badge = self.page.locator("#pill-teleop")
        assert not self.last()["safety"]["teleop"] and "T to enable" in badge.inner_text()
        assert "warn" in badge.get_attribute("class")
        self.page.keyboard.press("?")  # the shortcut help
        assert self.page.is_visible("#help") and "teleop on / off" in self.page.inner_text("#help")
        self.page.keyboard.press("Escape")
        assert not self.page.is_visible("#help")
        assert not self.last()["safety"]["estop"]  # Esc closed the help, no e-stop
        self.page.keyboard.press("t")
        until(lambda: self.last()["safety"]["teleop"], 10, "teleop to turn on")
        until(lambda: badge.inner_text() == "TELEOP ON", 10, "the teleop badge")

    def no_software_notice_over_the_view(self, view) -> None:
        """Headless Chromium renders WebGL in software: viser's notice about it, which
        would cover the view, is closed, and the panel's title says it instead."""
        time.sleep(1.0)  # viser shows its notices once its page has mounted
        notice = view.get_by_text("Software WebGL rendering detected")
        assert notice.count() == 0 or not notice.first.is_visible()
        note = self.page.locator("#viser-note")
        renderer = self.page.evaluate("document.getElementById('viser-note').title")
        if "swiftshader" in renderer.lower() or "software" in renderer.lower():
            assert note.is_visible() and "software WebGL" in note.inner_text(), renderer

    def poke_a_cell_in_3d(self, view) -> None:
        """Aim the page's 3D camera at a cell of the right patch and click it: the hand
        pokes that cell (its pad force rises there)."""
        import mujoco

        from smi_console.skin.layout import CELL_PITCH_M, patch_layout

        centres = patch_layout("right").centres
        cell = int(np.argmin(np.linalg.norm(centres - centres.mean(0), axis=1)))
        m = self.console.scene_view.model
        d = mujoco.MjData(m)
        key = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_KEY, "home")
        mujoco.mj_resetDataKeyframe(m, d, key)
        mujoco.mj_forward(m, d)
        sid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, f"right_cell{cell:02d}")
        pos, normal = d.site_xpos[sid].copy(), d.site_xmat[sid].reshape(3, 3)[:, 2].copy()
        clients = self.console.scene_view.server.get_clients()
        assert clients, "the page's 3D view is not connected to viser"
        # viser's setters update its own copy of the camera at once: wait for a page's
        # own report of the aimed camera (its camera message), then click with that.
        aim = pos + 0.3 * normal
        reports: dict[int, np.ndarray] = {}
        for cid, client in clients.items():
            client.camera.on_update(
                lambda c, cid=cid: reports.__setitem__(cid, np.array(c.position))
            )
            client.camera.position = tuple(aim)  # (moves the look-at along)
            client.camera.look_at = tuple(pos)

        def page_aimed() -> list[int]:  # (a list: a client id may be 0)
            return [c for c, p in reports.items() if float(np.linalg.norm(p - aim)) < 0.01]

        aimed = until(page_aimed, 20, "the page to report the aimed camera")
        cam = clients[aimed[0]].camera  # as the page reports it (OpenCV axes)
        clicks: list[tuple] = []  # what viser got from the page (instance = cell)
        self.console.scene_view._heat["right"].on_click(
            lambda e: clicks.append((e.instance_index, e.ray_origin, e.ray_direction))
        )
        loop = self.state.loop
        watch = _ViewWatch(self.console.scene_view, "right", pos)
        # Software WebGL may draw the aimed camera a while after the page reports it: a
        # click before that lands elsewhere. Click again, waiting longer, up to 3 times.
        for attempt in range(3):
            time.sleep(0.5 + 1.5 * attempt)  # for the page to draw with the aimed camera
            self.shot("01b-aim-3d")
            t_click = loop.snapshot().seq
            at = _click_at(view, cam, pos)
            try:
                until(lambda: clicks, 8, "viser to get the click on the right heatmap")
                break
            except AssertionError as e:
                if attempt == 2:
                    raise AssertionError(
                        f"{e}: clicked at {at} with the page's camera at {cam.position} "
                        f"looking {cam.wxyz}, fov {cam.fov}"
                    ) from e
        hit = int(clicks[0][0])
        near = float(np.linalg.norm(centres[hit] - centres[cell]))
        assert near < 1.5 * CELL_PITCH_M, f"clicked cell {hit}, {near * 1000:.0f} mm from {cell}"

        load = self.wait_pressed(t_click, clicks)
        self.shot("01c-poke-3d")
        # the 3D view showed it: the poked cell changed colour, and the hand came to it
        until(lambda: watch.colour[hit] > 20, 10, "the 3D view's cell to change colour")
        watch.stop()
        assert watch.hand_min < 0.15 < watch.hand_first, (watch.hand_first, watch.hand_min)
        top = int(np.argmax(load))
        assert np.linalg.norm(centres[top] - centres[hit]) < 1.5 * CELL_PITCH_M, (
            f"clicked cell {hit}, the most pressed is {top}: {np.round(load, 2).tolist()}"
        )
        until(lambda: self.last()["injecting"] is None, 30, "the poke to end")

    def wait_pressed(self, t_click: int, clicks: list[tuple]) -> np.ndarray:
        """Peak pad force per right-patch cell since tick ``t_click``, once one is pressed.

        Read from the loop's own frames, not the page's stream: a 0.6 s poke can fall
        between two reads of a page that software WebGL slows down."""
        loop = self.state.loop

        def pressed() -> list[np.ndarray]:
            since = loop.snapshot().seq - t_click + 20
            f = np.asarray(loop.history(min(since, 1400)))[:, 1].reshape(-1, 43, 7)
            load = f[:, :, :3].sum(2).max(0)
            return [load] if load.max() > 0.1 else []

        try:
            return until(pressed, 15, "the hand to press the right patch")[0]
        except AssertionError as e:
            v = loop.snapshot()
            raise AssertionError(
                f"{e}: viser got {clicks}; the loop is at tick {v.seq} (clicked at "
                f"{t_click}), injecting {v.source.injecting}, safety {v.safety}"
            ) from e

    def record_dataset(self) -> None:
        """Push on both patches and no-touch, twice each: 8 trajectories."""
        page = self.page
        page.click("button[data-tab='data']")
        page.select_option("#inj-patch", "both")
        page.select_option("#inj-motion", "push")
        page.fill("#inj-duration", "6")
        for _ in range(2):
            page.click("#btn-inject")
            self.record("")  # labelled with the injected motion
            until(lambda: self.last()["injecting"] is None, 60, "the hand to park")
            self.record("no-touch")
        items = self.state.dataset.list()
        assert len(items) == 8
        assert sorted({i["label"] for i in items}) == ["no-touch", "push"]
        page.wait_for_selector("#traj-table tr[data-id]")
        self.shot("03-recorded")

    def relabel_delete_undo(self) -> None:
        ds, page = self.state.dataset, self.page
        tid = ds.list()[-1]["id"]
        row = f"#traj-table tr[data-id='{tid}'] select.relabel"
        old = ds.get(tid)[1]["label"]
        page.select_option(row, "pull")
        until(lambda: ds.get(tid)[1]["label"] == "pull", 30, "the relabel")
        ds.edit(tid, add_tags=(XSS,))  # a tag with markup is shown as text, never run
        self.state.revs.store += 1
        cell = f"#traj-table tr[data-id='{tid}'] td.tags"
        until(lambda: XSS in page.inner_text(cell), 30, "the tag to show")
        assert page.evaluate(
            "window.__xss === undefined && !document.querySelector('#traj-table img')"
        )
        assert page.locator(f"{cell} button.tag-rm").count() == 1  # the row's only tag
        page.click(f"{cell} button.tag-rm")  # its chip's remove button
        until(lambda: XSS not in ds.get(tid)[1]["tags"], 30, "the tag removal")
        page.click(f"#traj-table tr[data-id='{tid}'] button.play")  # playback with a scrubber
        page.wait_for_selector("#playback:not(.hidden)")
        page.fill("#pb-scrub", "200")
        page.dispatch_event("#pb-scrub", "input")
        assert f"#{tid} pull" in page.inner_text("#pb-info") and "201/375" in page.inner_text(
            "#pb-info"
        )
        self.shot("04-relabelled-playback")
        page.click("#pb-close")
        page.wait_for_selector(row)
        page.select_option(row, old)
        until(lambda: ds.get(tid)[1]["label"] == old, 30, "the relabel back")
        page.click(f"#traj-table tr[data-id='{tid}'] button.delete")
        until(lambda: len(ds.list()) == 7, 30, "the delete")
        page.click("#btn-undo")
        until(lambda: len(ds.list()) == 8, 30, "the undo")
        page.wait_for_selector(f"#traj-table tr[data-id='{tid}']")
        self.shot("05-undone")

    def retrain_and_activate(self, epochs: int = 20) -> None:
        page = self.page
        page.click("button[data-tab='train']")
        page.fill("#tr-epochs", str(epochs))
        page.select_option("#tr-preset", "quick")
        page.uncheck("#tr-finetune")
        page.click("#btn-train")
        page.wait_for_selector("#tr-state[data-state='done']", timeout=160_000 * TIMEOUT_SCALE)
        assert page.evaluate("document.getElementById('tr-progress').value") == epochs
        page.wait_for_selector("#tr-result:not(.hidden)")
        # the curves are a uPlot chart with axes and a legend (loss, val ACC)
        legend = page.inner_text("#tr-curves-box .u-legend")
        assert "loss" in legend and "val ACC" in legend
        assert page.locator("#tr-curves-box .u-axis").count() == 3  # epoch, loss, ACC
        # both confusion matrices as labelled heatmaps (17 rows and a header), and the
        # change per class beside the two models' ACC
        for cm in ("#cm-current", "#cm-new"):
            assert page.locator(f"{cm} table.cm tr").count() in (0, 18)
        assert page.locator("#cm-new table.cm tr").count() == 18
        assert "pp" in page.inner_text("#tr-compare")
        # which classes activating would make worse, said before the button
        worse = page.inner_text("#tr-worse")
        assert "worse" in worse and "validation" in worse
        self.job = self.state.jobs.status()
        self.shot("06-trained")
        page.click("#btn-activate-new")
        until(lambda: self.last()["model"] == self.job["version"], 30, "the loop to swap models")

    def inject_push(self, shot: str) -> None:
        """The push bar rises and the robot moves (push drives the wheels)."""
        self.page.click("button[data-tab='live']")
        until(lambda: self.last()["injecting"] is None, 60, "the hand to be free")
        before = self.last()["targets"]
        k = CLASS_SLUGS.index("push")

        def risen() -> bool:
            m = self.last()
            return m["probs"] is not None and max(m["probs"][0][k], m["probs"][1][k]) > 0.5

        def moved() -> bool:
            now = self.last()["targets"]
            return (
                max(float(np.linalg.norm(np.subtract(now[n], before[n]))) for n in before) > 0.002
            )

        def bar(side: str) -> float:
            return float(self.page.evaluate(BAR_FILL_JS, [f"bars-{side}", k]))

        self.page.click("button[data-tab='live']")
        self.page.select_option("#inj-patch", "both")
        self.page.select_option("#inj-motion", "push")
        self.page.fill("#inj-duration", "3.75")
        bar0 = max(bar("left"), bar("right"))
        self.page.click("#btn-inject")
        until(risen, 30, "the push probability to rise")
        until(lambda: max(bar("left"), bar("right")) > 0.5, 10, "the drawn push bar to rise")
        assert bar0 < 0.5, f"the push bar was already {bar0:.2f} before the injection"
        until(moved, 30, "the robot to move")
        self.shot(shot)
        until(lambda: self.last()["injecting"] is None, 60, "the injection to end")

    def base_lock(self) -> None:
        self.page.click("#btn-base")
        until(lambda: self.last()["safety"]["base_locked"], 30, "the base to lock")
        until(lambda: self.page.inner_text("#btn-base") == "Base: locked", 10, "the button")
        self.page.keyboard.press("b")  # the shortcut frees it again
        until(lambda: not self.last()["safety"]["base_locked"], 30, "the base to be freed")
        until(lambda: self.page.inner_text("#btn-base") == "Base: free", 10, "the button")

    def estop(self) -> None:
        self.page.click("#btn-estop")
        until(lambda: self.last()["safety"]["estop"], 30, "the e-stop to latch")
        time.sleep(0.3)
        assert np.all(np.asarray(self.last()["commands"]) == 0.0)
        assert "latched" in self.page.inner_text("#btn-estop").lower()
        estop = self.page.locator("#pill-estop")
        until(lambda: "bad" in estop.get_attribute("class"), 10, "the e-stop badge to turn red")
        assert estop.inner_text().startswith("E-STOP LATCHED")
        self.shot("08-estop")


def test_console_flow_in_a_real_browser(console) -> None:
    with browser_page() as page:
        flow = Flow(console, page)
        flow.open()
        flow.inject_push("02-inject")  # the model shipped with the package
        flow.record_dataset()
        flow.relabel_delete_undo()
        flow.retrain_and_activate()
        flow.inject_push("07-inject-new-model")  # the model just trained and activated
        flow.base_lock()
        flow.estop()
    print(f"val ACC of the retrained model: {flow.job['metrics']['acc']:.3f}")
