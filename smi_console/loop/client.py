"""A small client of the console's HTTP API (the routes the page uses), on the standard
library: the simulated person of :mod:`~smi_console.loop.simulate` acts only through it."""

from __future__ import annotations

import json
import time
import urllib.error
import urllib.request
from typing import Any

from smi_console.errors import SmiError


class ConsoleAPIError(SmiError, RuntimeError):
    """A console route answered with an error (the message has its status and detail)."""


class ConsoleClient:
    """JSON over HTTP to a running console.

    Args:
        url: the console's base address (``http://127.0.0.1:PORT``).
        token: the access token, when the console has one.
        timeout_s: per request.
    """

    def __init__(self, url: str, token: str | None = None, timeout_s: float = 30.0) -> None:
        self.url = url.rstrip("/")
        self.token = token
        self.timeout_s = timeout_s

    def request(self, method: str, path: str, body: dict[str, Any] | None = None) -> Any:
        """``method path`` with a JSON body; the decoded answer.

        Raises:
            ConsoleAPIError: an HTTP error status, or no answer.
        """
        data = None if body is None else json.dumps(body).encode()
        req = urllib.request.Request(self.url + path, data=data, method=method)
        req.add_header("Content-Type", "application/json")
        if self.token:
            req.add_header("Authorization", f"Bearer {self.token}")
        try:
            with urllib.request.urlopen(req, timeout=self.timeout_s) as r:
                raw = r.read()
        except urllib.error.HTTPError as exc:
            detail = exc.read().decode(errors="replace")[:300]
            raise ConsoleAPIError(f"{method} {path}: HTTP {exc.code}: {detail}") from exc
        except (urllib.error.URLError, OSError) as exc:
            raise ConsoleAPIError(f"{method} {path}: no answer from {self.url} ({exc})") from exc
        return json.loads(raw) if raw else None

    def get(self, path: str) -> Any:
        return self.request("GET", path)

    def post(self, path: str, body: dict[str, Any] | None = None) -> Any:
        return self.request("POST", path, body or {})

    def wait(
        self, path: str, done: Any, *, timeout_s: float, every_s: float = 0.2, what: str = ""
    ) -> Any:
        """GET ``path`` until ``done(answer)`` holds; the last answer.

        Raises:
            ConsoleAPIError: ``timeout_s`` passed first.
        """
        deadline = time.monotonic() + timeout_s
        while True:
            answer = self.get(path)
            if done(answer):
                return answer
            if time.monotonic() > deadline:
                raise ConsoleAPIError(
                    f"GET {path}: {what or 'the condition'} did not hold within {timeout_s:.0f} s"
                )
            time.sleep(every_s)
