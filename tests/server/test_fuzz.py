"""The API fuzzed from its own OpenAPI schema (schemathesis): no answer is a server error,
and every answer has a declared status and the declared body: the errors' and, since
every route declares its typed answer (smi_console/server/schemas), the 200 bodies too.

Valid requests (positive) and invalid ones (negative: wrong types, missing or extra
fields, out-of-range values) for every operation. Bounded: a few dozen requests per
operation, so the run takes well under a minute. It guards what a schema-valid client
can send; the malformed bodies schemathesis does not produce (a JSON body under another
content type, NaN) have their own tests in test_app.py.
"""

from __future__ import annotations

import pytest

schemathesis = pytest.importorskip("schemathesis")
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis.errors import Unsatisfiable  # noqa: E402
from schemathesis import GenerationMode  # noqa: E402
from schemathesis.checks import (  # noqa: E402
    response_schema_conformance,
    status_code_conformance,
)

from smi_console.server import ConsoleState  # noqa: E402
from smi_console.server.app import create_app  # noqa: E402

HOST = {"host": "127.0.0.1:8000"}  # a loopback Host: the console's Host guard lets it in
EXAMPLES = 15  # per operation and mode
# Operations that answer 200 to any valid request on this console: their 200 bodies must
# have been checked against the declared answer models (others may only give 4xx here).
CHECKED_200 = {
    "GET /api/status",
    "GET /api/meta",
    "GET /api/layout",
    "POST /api/inject/stop",
    "POST /api/poke",
    "POST /api/estop",
    "POST /api/estop/release",
    "POST /api/teleop",
    "POST /api/base-lock",
    "POST /api/reset",
    "GET /api/record",
    "GET /api/counts",
    "GET /api/suggestions",
    "GET /api/models",
}


def test_generated_requests_get_no_server_error_and_declared_answers(
    console_state: ConsoleState,
) -> None:
    """On the console of tests/server/conftest.py: idle loop, empty store, no trainer."""
    schema = schemathesis.openapi.from_asgi(
        "/openapi.json", create_app(console_state), headers=HOST
    )
    failures: list[str] = []
    checked_200: set[str] = set()  # operations whose 200 bodies matched their declared model
    operations = [r.ok() for r in schema.get_all_operations()]
    assert len(operations) > 20, "the schema lists the console's routes"
    for op, mode in [(op, m) for op in operations for m in GenerationMode]:

        @given(case=op.as_strategy(mode))
        @settings(max_examples=EXAMPLES, deadline=None, suppress_health_check=list(HealthCheck))
        def run(case) -> None:
            response = case.call(headers=HOST)
            code = response.status_code
            where = f"{op.method.upper()} {op.path}: {code}"
            # 503 is the console saying a part is off here (no trainer in this console)
            if code >= 500 and not (code == 503 and "not available" in response.text):
                failures.append(f"{where} {response.text[:120]}")
            try:  # a declared status, and a body of the declared shape
                case.validate_response(
                    response, checks=[status_code_conformance, response_schema_conformance]
                )
            except Exception as exc:  # schemathesis raises a group of failures
                failures.append(f"{where} {' '.join(str(exc).split())[:200]}")
            else:
                if code == 200:
                    checked_200.add(f"{op.method.upper()} {op.path}")

        try:
            run()
        except Unsatisfiable:  # nothing to break in it (a negative of no parameters)
            assert mode is GenerationMode.NEGATIVE
    assert not failures, "\n".join(failures[:10])
    assert CHECKED_200 <= checked_200, f"no 200 body checked for {CHECKED_200 - checked_200}"
