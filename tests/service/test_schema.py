"""Property-based requests over the OpenAPI schema (Schemathesis) against a real server, over one
keep-alive session: no response is a server error, every error is a problem document, and no
request meets a reset connection. First single requests to every operation (valid and invalid
by the schema), then stateful sequences that follow the schema's links (a listed or submitted
run's id into its status, events, cancel, series and plots)."""

import time
from collections import Counter

import requests
import schemathesis
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from schemathesis import GenerationMode

from tests.servers import QUICK

SINGLE = 700  # single requests
SEQUENCES, STEPS = 60, 6  # stateful: at most SEQUENCES x STEPS more
MINIMUM = 1000


def test_fuzz_no_server_error_no_reset(shared_server):
    server = shared_server
    for _ in range(3):  # finished runs for the links to lead to
        assert server.wait(server.client.post("/runs", json=QUICK).json()["id"])["status"] == "successful"
    schema = schemathesis.openapi.from_url(f"{server.url}/openapi.json")
    # Only the document's own links: the links schemathesis would infer (from Location headers and
    # from the response fields' names) tie an example's choices to the runs earlier examples left in
    # the server (deleted or not, finished or not), which hypothesis then reports as flaky data.
    schema.config.phases.stateful.inference.algorithms = []
    session = requests.Session()
    statuses, failures, resets, seen = Counter(), [], [], set()
    start = time.monotonic()

    def call(case):
        try:
            response = case.call(session=session, timeout=30)
        except requests.ConnectionError as exc:
            resets.append(f"{case.method} {case.formatted_path}: {exc}")
            raise
        seen.add((case.method.upper(), case.path))
        statuses[response.status_code] += 1
        if response.status_code >= 500:
            failures.append(f"{case.method} {case.formatted_path}: {response.status_code} {response.text[:300]}")
        media = {k.lower(): v for k, v in response.headers.items()}.get("content-type", [""])[0]
        if 400 <= response.status_code < 500 and not media.startswith("application/problem+json"):
            failures.append(f"{case.method} {case.formatted_path}: {response.status_code} as {media!r}")
        return response

    requests_one = st.one_of(schema.as_strategy(GenerationMode.POSITIVE), schema.as_strategy(GenerationMode.NEGATIVE))

    @given(case=requests_one)
    @settings(max_examples=SINGLE, deadline=None, suppress_health_check=list(HealthCheck), database=None)
    def single(case):
        call(case)

    single()
    singles = sum(statuses.values())

    class Sequences(schema.as_state_machine()):
        def call(self, case, **kwargs):
            return call(case)

        def validate_response(self, response, case, **kwargs):
            pass  # what is checked is checked in call()

    Sequences.run(settings=settings(max_examples=SEQUENCES, stateful_step_count=STEPS, deadline=None,
                                    suppress_health_check=list(HealthCheck), database=None))
    # a random run can leave an operation out (GET /conformance once in 1113 requests): each one
    # left out is then called on its own, so that every operation is fuzzed in every run
    for method, path in sorted({(op.ok().method.upper(), op.ok().path) for op in schema.get_all_operations()} - seen):
        @given(case=schema[path][method].as_strategy())
        @settings(max_examples=10, deadline=None, suppress_health_check=list(HealthCheck), database=None)
        def missed(case):
            call(case)

        missed()
    elapsed = time.monotonic() - start
    total = sum(statuses.values())
    print(f"fuzz: {total} requests ({singles} single, {total - singles} in sequences) in {elapsed:.0f} s, "
          f"statuses {dict(sorted(statuses.items()))}, {len(failures)} failures, {len(resets)} resets")
    assert not failures, failures[:5]
    assert not resets
    assert total >= MINIMUM, total
    operations = {(r.ok().method.upper(), r.ok().path) for r in schema.get_all_operations()}
    assert operations <= seen, operations - seen
    assert statuses[200] + statuses[201] + statuses[202] > 50  # not only refusals
