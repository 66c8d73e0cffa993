"""The page's scripts, read as source: no store- or user-provided string is parsed as HTML."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from smi_console.paths import web_dir

SCRIPTS = sorted((Path(web_dir()) / "js").glob("*.js"))
HTML_SINKS = re.compile(r"\.(innerHTML|outerHTML)\s*[+]?=|insertAdjacentHTML|document\.write")


def test_the_page_has_scripts_to_check() -> None:
    assert {p.name for p in SCRIPTS} >= {"app.js", "data.js", "train.js", "api.js", "dom.js"}


@pytest.mark.parametrize("script", SCRIPTS, ids=lambda p: p.name)
def test_no_script_writes_strings_as_html(script: Path) -> None:
    hits = [
        f"{script.name}:{n}: {line.strip()}"
        for n, line in enumerate(script.read_text().splitlines(), 1)
        if HTML_SINKS.search(line)
    ]
    assert not hits, "build DOM nodes with dom.js el() instead:\n" + "\n".join(hits)


IMPORT = re.compile(r"""^\s*import\s+(?:[^'"]*\s+from\s+)?["']\./([\w.-]+)["']""", re.MULTILINE)


def _imports() -> dict[str, set[str]]:
    return {p.name: set(IMPORT.findall(p.read_text())) for p in SCRIPTS}


def test_the_page_s_modules_form_no_import_circle() -> None:
    """Panels import the shared state (store.js), never the page's entry (app.js)."""
    graph = _imports()
    assert graph["app.js"] >= {"store.js", "data.js", "train.js", "health.js"}  # it parses
    for name, deps in graph.items():
        assert deps <= set(graph), f"{name} imports a module that is not there: {deps}"

    def visit(node: str, path: tuple[str, ...]) -> None:
        for dep in graph[node]:
            assert dep not in path, "import circle: " + " -> ".join((*path, node, dep))
            visit(dep, (*path, node))

    for name in graph:
        visit(name, ())
    assert not any("app.js" in deps for deps in graph.values())
