"""The API's description against a real server: every error answer documented as the problem
document it is, every operation with a response model or media types, the case format's JSON
Schema in it, the docs served from this server alone; and the Prometheus metrics."""

import re

from prometheus_client.parser import text_string_to_metric_families

import cases
from tests.servers import QUICK

PROBLEM = {"application/problem+json": {"schema": {"$ref": "#/components/schemas/ProblemDetails"}}}


def test_the_openapi_document_tells_the_truth(shared_server):
    api = shared_server.client
    doc = api.get("/openapi.json").json()
    schemas = doc["components"]["schemas"]
    assert "HTTPValidationError" not in schemas and "ValidationError" not in schemas
    # the case format's schema is the document's, and an inline case refers to it
    assert schemas["Case"]["properties"].keys() == cases.Case.model_json_schema()["properties"].keys()
    assert {"$ref": "#/components/schemas/Case"} in schemas["RunRequest"]["properties"]["case"]["anyOf"]
    assert "#/$defs/" not in str(doc)  # every reference resolves within the document
    refs = set(re.findall(r"#/components/schemas/([A-Za-z0-9_.-]+)", str(doc)))
    assert refs <= set(schemas), refs - set(schemas)

    operations = [(path, method, op) for path, ops in doc["paths"].items() for method, op in ops.items()]
    assert len(operations) >= 25
    for path, method, op in operations:
        where = f"{method.upper()} {path}"
        assert "500" in op["responses"], where
        if op.get("parameters") or op.get("requestBody"):
            assert "422" in op["responses"], where
        for status, answer in op["responses"].items():
            if int(status) >= 400:
                assert answer["content"] == PROBLEM, where
        ok = [answer for status, answer in op["responses"].items() if status.startswith("2")]
        assert ok and all("content" in a or a["description"] == "deleted" for a in ok), where
        for answer in ok:
            for media, content in answer.get("content", {}).items():
                if media == "application/json":  # a model, not a bare object
                    assert content["schema"].get("$ref") or content["schema"].get("type") in ("array", "object"), where

    # what the document says of an error is what the server sends
    missing = api.get("/runs/" + "0" * 32)
    assert missing.status_code == 404 and missing.headers["content-type"] == "application/problem+json"
    assert set(missing.json()) >= set(schemas["ProblemDetails"]["required"])


def test_the_docs_work_offline(shared_server):
    api = shared_server.client
    page = api.get("/docs")
    assert page.status_code == 200
    urls = re.findall(r"""(?:src|href)=["']([^"']+)""", page.text) + re.findall(r"url: *'([^']+)'", page.text)
    assert urls and all(u.startswith("/") for u in urls), urls  # nothing from another host
    for url in urls:
        assert api.get(url).status_code == 200, url
    bundle = api.get("/docs/assets/swagger-ui-bundle.js")
    assert len(bundle.content) > 500_000 and "SwaggerUIBundle" in bundle.text[:2_000_000]


def test_metrics(shared_server):
    api = shared_server.client
    assert shared_server.wait(api.post("/runs", json=QUICK).json()["id"])["status"] == "successful"
    api.get("/runs/" + "0" * 32)  # one 4xx for the request metrics
    text = api.get("/metrics")
    assert text.status_code == 200 and text.headers["content-type"].startswith("text/plain")
    families = {f.name: f for f in text_string_to_metric_families(text.text)}
    counts = api.get("/health").json()["jobs"]
    runs = {s.labels["status"]: s.value for s in families["axisph_runs"].samples}
    assert runs == {k: float(v) for k, v in counts.items()}
    durations = {(s.name, s.labels["status"], s.labels.get("le")): s.value
                 for s in families["axisph_run_duration_seconds"].samples}
    finished = durations["axisph_run_duration_seconds_count", "successful", None]
    assert finished >= 1 and finished == durations["axisph_run_duration_seconds_bucket", "successful", "+Inf"]
    assert durations["axisph_run_duration_seconds_bucket", "successful", "60.0"] >= 1  # a tier run is quick
    requests = {(s.labels["handler"], s.labels["status"]): s.value for s in families["http_requests"].samples
                if s.name == "http_requests_total"}
    assert requests[("/runs", "2xx")] >= 1 and requests[("/runs/{run_id}", "4xx")] >= 1
