"""JSON-lines logs (service/logs.py) from a real ``regionmap serve``: access and error lines, request ids."""

from __future__ import annotations

import json
import logging
from pathlib import Path

import httpx
import pytest
from _server import ROOT, ServerProcess

from service.logs import JsonFormatter, log_config, request_id

SAMPLES = ROOT / "sample_maps"


def test_json_formatter_writes_one_object_per_record() -> None:
    record = logging.LogRecord("regionmap.access", logging.INFO, __file__, 1, "GET %s %d", ("/x", 200), None)
    record.status = 200
    token = request_id.set("req-1")
    try:
        line = JsonFormatter().format(record)
    finally:
        request_id.reset(token)
    doc = json.loads(line)
    assert "\n" not in line
    assert doc["message"] == "GET /x 200" and doc["request_id"] == "req-1" and doc["status"] == 200
    assert doc["level"] == "info" and doc["logger"] == "regionmap.access"


def test_text_format_keeps_uvicorns_logging() -> None:
    assert log_config("text", "info") is None
    assert log_config("json", "info") is not None


@pytest.mark.e2e
def test_access_and_error_lines_are_json_with_the_request_id(tmp_path: Path) -> None:
    log = tmp_path / "server.log"
    # a time limit no segmentation meets: the worker is killed and replaced, which logs a warning
    srv = ServerProcess(f"sqlite:///{tmp_path / 'm.db'}", log, log_level="info",
                        REGIONMAP_LOG_FORMAT="json", REGIONMAP_REQUEST_TIMEOUT_S="0.01")
    try:
        srv.start()
        ok = httpx.get(f"{srv.url}/v1/maps/7", headers={"X-Request-ID": "lookup-7"}, timeout=30)
        assert ok.status_code == 404 and ok.headers["x-request-id"] == "lookup-7"
        files = {"yaml": ("office_1000.yaml", (SAMPLES / "office_1000.yaml").read_bytes()),
                 "image": ("office_1000.pgm", (SAMPLES / "office_1000.pgm").read_bytes())}
        slow = httpx.post(f"{srv.url}/v1/segment", files=files, headers={"X-Request-ID": "slow-1"},
                          timeout=60)
        assert slow.status_code == 503 and slow.headers["x-request-id"] == "slow-1"
    finally:
        srv.stop()
    lines = [json.loads(line) for line in log.read_text().splitlines() if line.strip()]  # every line is JSON
    access = {d["request_id"]: d for d in lines if d["logger"] == "regionmap.access"}
    assert access["lookup-7"]["status"] == 404 and access["lookup-7"]["route"] == "/v1/maps/{map_id}"
    assert access["slow-1"]["status"] == 503 and access["slow-1"]["duration_ms"] > 0
    warnings = [d for d in lines if d["level"] == "warning" and d.get("request_id") == "slow-1"]
    assert any("replacing worker" in d["message"] for d in warnings), lines
    assert not any(d["logger"] == "uvicorn.access" for d in lines)
