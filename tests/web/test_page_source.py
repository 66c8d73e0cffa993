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
