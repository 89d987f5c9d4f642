"""The one error path, against real servers: every bad input the service was found to take or to
answer with a 500 now gets a 4xx problem naming the field in the request's own terms; an
exception no handler answers is an opaque 500 (its id in the log, with the traceback) after which
the connection still serves."""

import json
import logging
import socket
import threading

import httpx
import pytest
import uvicorn

from service.app import create_app
from service.checks import assess
from service.cursors import encode_cursor
from service.settings import Settings
from tests.servers import QUICK, wait_for

PROBLEM = "application/problem+json"


def exchange(sock: socket.socket, path: str) -> tuple[int, bytes]:
    """One HTTP/1.1 request on an open keep-alive connection: (status, body)."""
    sock.sendall(f"GET {path} HTTP/1.1\r\nHost: test\r\n\r\n".encode())
    data = b""
    while b"\r\n\r\n" not in data:
        data += sock.recv(65536)
    head, _, body = data.partition(b"\r\n\r\n")
    length = int(next(line.split(b":")[1] for line in head.split(b"\r\n") if line.lower().startswith(b"content-length")))
    while len(body) < length:
        chunk = sock.recv(65536)
        assert chunk, "the server closed the connection"
        body += chunk
    return int(head.split()[1]), body


def test_unhandled_exception_is_an_opaque_500_and_the_connection_serves_on(tmp_path, caplog):
    app = create_app(Settings(data=tmp_path / "data"), estimator=assess)

    @app.get("/boom")
    def boom():
        raise RuntimeError(f"cannot open {tmp_path}/secret/path")

    server = uvicorn.Server(uvicorn.Config(app, host="127.0.0.1", port=0, log_level="warning"))
    thread = threading.Thread(target=server.run, daemon=True)
    thread.start()
    wait_for(lambda: server.started, timeout=30, what="uvicorn did not start")
    port = server.servers[0].sockets[0].getsockname()[1]
    try:
        with caplog.at_level(logging.ERROR, logger="axisph.api"), socket.create_connection(("127.0.0.1", port)) as sock:
            status, body = exchange(sock, "/boom")
            assert status == 500
            problem = json.loads(body)
            assert problem["type"].endswith("/internal-error") and len(problem["error_id"]) == 16
            assert str(tmp_path) not in body.decode() and "RuntimeError" not in body.decode()
            assert exchange(sock, "/health")[0] == 200  # the same connection, still open
        logged = [r for r in caplog.records if problem["error_id"] in r.getMessage()]
        assert logged and logged[0].exc_info and "secret/path" in str(logged[0].exc_info[1])
    finally:
        server.should_exit = True
        thread.join(10)


def _post(api, body: str, content_type: str = "application/json"):
    return api.post("/runs", content=body, headers={"content-type": content_type})


def _set(**overrides) -> dict:
    return {"case": "shock-tnt-8.3kg", "set": overrides}


# Each input that the service took, or answered with a 500, when it was tried as a new user would:
# (the request, the status, the problem type, the field named first).
BAD_POSTS = [
    ("dx 1e-300", json.dumps(_set(**{"resolution.dx": 1e-300})), 422, "too-large", "set.resolution.dx"),
    ("dx 5e-324: a count past the floats", json.dumps(_set(**{"resolution.dx": 5e-324})), 422, "too-large",
     "set.resolution.dx"),
    ("dx 5: no particle in the charge", json.dumps(_set(**{"resolution.dx": 5})), 422, "invalid-case", "set.resolution.dx"),
    ("a million-digit integer string", json.dumps(_set(**{"charges.0.mass": "1" * 10**6})), 422, "invalid-case",
     "set.charges.0.mass"),
    ("a lone surrogate as case", '{"case": "\\ud800"}', 422, "invalid-request", "case"),
    ("a lone surrogate in a gauge name", json.dumps(_set(**{"gauges.0.name": "\ud800", "model": "empirical"})),
     422, "invalid-case", "set.gauges.0.name"),
    ("true as a mass", json.dumps(_set(**{"charges.0.mass": True, "model": "empirical"})), 422, "invalid-case",
     "set.charges.0.mass"),
    ("Infinity as a snapshot time", '{"case": "shock-tnt-8.3kg", "set": {"model": "empirical", '
     '"output.snapshot_times": [Infinity]}}', 422, "invalid-case", "set.output.snapshot_times.0"),
    ("200 000 snapshot times", json.dumps(_set(**{"model": "empirical", "output.snapshot_times": [0.0] * 200_000}),
                                          separators=(",", ":")), 422, "too-large", "set.output.snapshot_times"),
    ("a snapshot after t_end", json.dumps(_set(**{"model": "empirical", "output.snapshot_times": [0.5]})), 422,
     "invalid-case", "set.output.snapshot_times.0"),
    ("NaN as a mass", '{"case": "shock-tnt-8.3kg", "set": {"charges.0.mass": NaN}}', 422, "invalid-case",
     "set.charges.0.mass"),
    ("a tier of 10**13 rows", json.dumps(_set(**{"model": "empirical", "time.t_end": 10, "output.gauge_dt": 1e-12})),
     422, "too-large", "set.output.gauge_dt"),
    ("a denormal diagnostics interval (its row count overflowed to inf in the estimate)",
     json.dumps(_set(**{"resolution.particles_per_radius": 3, "output.diagnostics_dt": 5e-324})), 422, "too-large",
     "set.output.diagnostics_dt"),
    ("a tier of 2 s at 1 us", json.dumps(_set(**{"model": "empirical", "time.t_end": 2})), 422, "too-large",
     "set.time.t_end"),
    ("3.9 M particles, days of wall time", json.dumps(_set(**{"resolution.particles_per_radius": 200,
                                                              "domain.size": "auto"})),
     422, "too-large", "set.resolution.particles_per_radius"),
    ("a gauge inside a 1e5 kg charge", json.dumps(_set(**{"charges.0.mass": 1e5, "resolution.particles_per_radius": 5})),
     422, "invalid-case", "case.gauges.0"),
    ("a denormal bubble radius (its spacing underflowed to 0 in the estimate)",
     json.dumps({"case": "bubble-single", "set": {"bubbles.0.radius": 5e-324}}), 422, "invalid-case",
     "set.bubbles.0.radius"),
    ("a denormal charge mass (its radius underflowed to 0)", json.dumps(_set(**{"charges.0.mass": 5e-324})), 422,
     "invalid-case", "set.charges.0.mass"),
    ("a viscosity floor above the viscosity",
     json.dumps({"case": "bubble-single", "set": {"numerics.alpha_switch": True, "numerics.alpha_min": 0.5}}), 422,
     "invalid-case", "set.numerics.alpha_min"),
    ("malformed JSON", '{"case": "shock-tnt-8.3kg", "set": {', 422, "invalid-request", "body"),
    ("an unknown key", json.dumps({"case": "shock-tnt-8.3kg", "sett": {}}), 422, "invalid-request", "sett"),
    ("a 1 MB case name", json.dumps({"case": "x" * 10**6}), 422, "invalid-request", "case"),
]


@pytest.mark.parametrize("what, body, status, kind, field", BAD_POSTS, ids=[b[0] for b in BAD_POSTS])
def test_bad_submission(shared_server, what, body, status, kind, field):
    api = shared_server.client
    before = sum(api.get("/health").json()["jobs"].values())
    answer = _post(api, body)
    assert answer.status_code == status, answer.text
    assert answer.headers["content-type"].startswith(PROBLEM)
    problem = answer.json()
    assert problem["type"].endswith(f"/{kind}"), problem
    assert problem["errors"][0]["field"] == field, problem["errors"]
    assert len(answer.content) < 2000, "the input came back"  # nothing echoed beyond 200 characters
    assert str(shared_server.data) not in answer.text and "Traceback" not in answer.text
    assert sum(api.get("/health").json()["jobs"].values()) == before  # nothing queued


def test_wrong_content_type_and_oversized_body(shared_server):
    api = shared_server.client
    plain = _post(api, json.dumps(QUICK), "text/plain")
    assert plain.status_code == 415 and plain.json()["type"].endswith("/unsupported-media-type"), plain.text
    big = _post(api, json.dumps({"case": "shock-tnt-8.3kg", "set": {"description": "x" * 2**21}}))
    assert big.status_code == 413 and big.json()["type"].endswith("/body-too-large"), big.text
    assert api.get("/health").status_code == 200  # the same client, its connection still good


def test_bad_queries(shared_server):
    api = shared_server.client
    run_id = api.post("/runs", json=QUICK).json()["id"]
    shared_server.wait(run_id)
    for params, field in (({"t0": "nan"}, "t0"), ({"t1": "nan"}, "t1"), ({"t0": "inf"}, "t0"),
                          ({"name": ["R1m", "R1m"]}, "name"), ({"name": "☃ gauge, \"1 m\""}, "name")):
        answer = api.get(f"/runs/{run_id}/gauges", params=params)
        assert answer.status_code == 422, (params, answer.text)
        assert answer.json()["errors"][0]["field"] == field
    cursor = api.get("/runs", params={"cursor": encode_cursor(10**40)})
    assert cursor.status_code == 400 and cursor.json()["type"].endswith("/bad-cursor")


def test_a_client_that_keeps_its_connection_meets_no_reset(shared_server):
    """Every bad input above on one keep-alive connection: no transport error between them."""
    with httpx.Client(base_url=shared_server.url, timeout=60, limits=httpx.Limits(max_connections=1)) as api:
        for _, body, status, _, _ in BAD_POSTS:
            assert _post(api, body).status_code == status
            assert api.get("/health").status_code == 200
