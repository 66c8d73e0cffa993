"""The page's scripts, read as source: no store- or user-provided string is parsed as HTML."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from smi_console.paths import web_dir

JS = Path(web_dir()) / "js"
SCRIPTS = sorted(JS.rglob("*.js"))
HTML_SINKS = re.compile(r"\.(innerHTML|outerHTML)\s*[+]?=|insertAdjacentHTML|document\.write")


def _name(p: Path) -> str:
    return p.relative_to(JS).as_posix()


def test_the_page_has_scripts_to_check() -> None:
    assert {_name(p) for p in SCRIPTS} >= {
        "app.js", "store.js", "api.js", "dom.js", "panels/data.js", "panels/train.js",
        "panels/live.js", "panels/status.js", "panels/view3d.js",
    }  # fmt: skip


@pytest.mark.parametrize("script", SCRIPTS, ids=_name)
def test_no_script_writes_strings_as_html(script: Path) -> None:
    hits = [
        f"{script.name}:{n}: {line.strip()}"
        for n, line in enumerate(script.read_text().splitlines(), 1)
        if HTML_SINKS.search(line)
    ]
    assert not hits, "build DOM nodes with dom.js el() instead:\n" + "\n".join(hits)


IMPORT = re.compile(r"""^\s*import\s+(?:[^'"]*\s+from\s+)?["'](\.\.?/[\w./-]+)["']""", re.MULTILINE)


def _imports() -> dict[str, set[str]]:
    """Each module's local imports, as paths relative to web/js."""
    graph = {}
    for p in SCRIPTS:
        deps = {(p.parent / d).resolve() for d in IMPORT.findall(p.read_text())}
        graph[_name(p)] = {d.relative_to(JS.resolve()).as_posix() for d in deps}
    return graph


def test_the_page_s_modules_form_no_import_circle() -> None:
    """Panels import the shared state (store.js), never the page's entry (app.js)."""
    graph = _imports()
    assert graph["app.js"] >= {"store.js", "panels/data.js", "panels/train.js"}  # it parses
    for name, deps in graph.items():
        assert deps <= set(graph), f"{name} imports a module that is not there: {deps}"

    def visit(node: str, path: tuple[str, ...]) -> None:
        for dep in graph[node]:
            assert dep not in path, "import circle: " + " -> ".join((*path, node, dep))
            visit(dep, (*path, node))

    for name in graph:
        visit(name, ())
    assert not any("app.js" in deps for deps in graph.values())


PANELS = sorted(p for p in SCRIPTS if p.parent.name == "panels")


@pytest.mark.parametrize("panel", PANELS, ids=_name)
def test_each_panel_is_a_module_that_subscribes_to_the_store(panel: Path) -> None:
    """A panel imports no other panel (they share state through store.js only), exports
    its init, and takes the data it shows from the store, except the two fed elsewhere:
    health polls its own route and viser draws the 3D view from its own websocket."""
    deps = _imports()[_name(panel)]
    assert not [d for d in deps if d.startswith("panels/")], f"{panel.name} imports a panel"
    src = panel.read_text()
    assert re.search(r"^export (async )?function init\w+\(", src, re.MULTILINE), panel.name
    fed_elsewhere = {"health.js", "view3d.js"}
    assert ("subscribe(" in src) != (panel.name in fed_elsewhere), panel.name


def test_the_entry_renders_nothing_itself() -> None:
    """app.js starts the panels and publishes the stream; drawing belongs to a panel."""
    src = (JS / "app.js").read_text()
    for sink in ("textContent", "drawBars", ".draw(", "className", "classList"):
        assert sink not in src.replace('classList.toggle("active"', "").replace(
            'classList.toggle("hidden"', ""
        ), f"app.js draws ({sink}): move it into a panel"
    assert "publish(" in src
