"""In headless Chromium: the console on a UDP source fed by ``smi-console skin-send``.

The page shows where frames come from, disables the injection controls with the reason,
records a labelled trajectory from the network stream, and shows the skin-health panel.
"""

from __future__ import annotations

import socket
import subprocess
import sys
from itertools import islice
from pathlib import Path

import numpy as np
import pytest

from tests.web.browser import ARTIFACTS, MARKS, browser_page, until

pytestmark = MARKS

# pixels of the health map that are not its background
PAINTED_JS = """() => {
  const c = document.getElementById("health-map"), ctx = c.getContext("2d");
  const px = ctx.getImageData(0, 0, c.width, c.height).data;
  let n = 0;
  for (let i = 0; i < px.length; i += 4) if (px[i + 1] > 100 && px[i] < 60) n++;  // ok-green
  return n;
}"""


def _free_udp_port() -> int:
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    return port


@pytest.fixture
def udp_console(tmp_path: Path):
    from smi_console.server.bootstrap import ServeOptions, build_console
    from smi_console.server.config import ServerConfig
    from smi_console.sources.sender import sim_frames
    from smi_console.sources.spec import parse_source

    frames = np.stack(list(islice(sim_frames(every_s=2.0, duration_s=1.5), 400)))  # 4 s
    np.save(tmp_path / "hands.npy", frames)
    port = _free_udp_port()
    cfg = ServerConfig(
        port=0, viser=False, data_dir=tmp_path / "data", models_dir=tmp_path / "models"
    )
    con = build_console(ServeOptions(config=cfg, source=parse_source(f"udp://127.0.0.1:{port}")))
    con.start()
    driver = subprocess.Popen(  # the emulated patch driver, a process of its own
        [sys.executable, "-m", "smi_console.cli", "skin-send", "--to", f"udp://127.0.0.1:{port}",
         "--from", f"replay:{tmp_path / 'hands.npy'}"],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )  # fmt: skip
    yield con, port, driver
    driver.kill()
    driver.wait()
    con.stop()


def _check_sizes(page) -> None:
    """Usable at 1280x800 and 1920x1080: no sideways scroll; a screenshot of each."""
    for w, h in ((1280, 800), (1920, 1080)):
        page.set_viewport_size({"width": w, "height": h})
        page.wait_for_timeout(300)
        overflow = page.evaluate("document.documentElement.scrollWidth - innerWidth")
        assert overflow <= 1, f"{w}x{h}: the page is {overflow} px wider than the window"
        page.screenshot(path=str(ARTIFACTS / f"udp-size-{w}x{h}.png"))
    page.set_viewport_size({"width": 1400, "height": 1000})


def _check_history_chart(page) -> None:
    """The probability history: a uPlot chart per patch with a time axis and a legend
    entry for every class."""
    names = page.evaluate("fetch('/api/meta').then((r) => r.json())")["class_names"]
    legend = page.inner_text("#history-box")
    assert all(n in legend for n in names), legend
    assert page.locator("#history-box .uplot").count() == 2
    assert page.locator("#history-box .u-legend .u-series").count() == 2 * len(names)


def _kill_the_driver(page, driver) -> None:
    """The skin's driver dies: the watchdog badge turns red and the source says silent."""
    driver.kill()
    dog = page.locator("#pill-watchdog")
    until(lambda: "bad" in dog.get_attribute("class"), 20, "the watchdog badge")
    assert dog.inner_text().startswith("WATCHDOG")
    # the source's counters are recounted every 0.1 s: its badge may follow a tick later
    until(lambda: "silent" in page.inner_text("#pill-source"), 10, "the source badge")
    page.screenshot(path=str(ARTIFACTS / "udp-03-watchdog.png"))


def test_the_console_records_from_a_udp_skin_and_shows_its_health(udp_console) -> None:
    console, port, driver = udp_console
    state = console.state
    with browser_page() as page:
        page.goto(console.url)
        page.wait_for_selector("body[data-ready='1']")
        pill = page.locator("#pill-source")
        until(lambda: "Hz" in pill.inner_text(), 20, "the stream's rate in the header")
        assert f"udp://127.0.0.1:{port}" in pill.inner_text()
        # no simulated hand on a real skin: the controls say why
        assert page.is_disabled("#btn-inject") and page.is_disabled("#btn-hold")
        assert "skin's driver" in page.inner_text("#inject-off")
        page.screenshot(path=str(ARTIFACTS / "udp-01-open.png"))
        _check_sizes(page)
        _check_history_chart(page)

        n0 = state.revs.store
        page.click("button[data-tab='data']")
        page.select_option("#rec-label", "pull")
        page.select_option("#rec-patch", "both")
        page.click("#btn-record")
        until(lambda: (state.recording or {}).get("finished"), 60, "the recording")
        assert "error" not in state.recording, state.recording
        until(lambda: state.revs.store > n0, 30, "the store revision")
        recs = state.dataset.list()
        assert len(recs) == 2 and {r["label"] for r in recs} == {"pull"}
        x, _ = state.dataset.get(recs[0]["id"])
        assert np.asarray(x).std() > 0  # real frames from the stream, not zeros

        page.click("button[data-tab='live']")
        until(
            lambda: page.get_attribute("#health-panel", "data-verdict") in ("ok", "warn", "bad"),
            30,
            "the health panel's verdict",
        )
        assert page.evaluate(PAINTED_JS) > 1000  # cells drawn in their verdict's colour
        assert "received" in page.inner_text("#health-stream")
        page.screenshot(path=str(ARTIFACTS / "udp-02-health.png"))

        _kill_the_driver(page, driver)
