"""The load and fault script, shortened: its report has the figures and its verdict holds."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from service import loadtest


@pytest.mark.e2e
def test_short_run_passes(tmp_path: Path) -> None:
    out = tmp_path / "report.json"
    code = loadtest.main(["--duration", "4", "--clients", "4", "--benchmark-dir", str(tmp_path / "none"),
                          "--heavy-side", "2500", "--timeout-s", "1", "--slow-period-s", "0.1",
                          "--json", str(out)])
    report = json.loads(out.read_text())
    assert code == 0, report["failed"]
    load = report["load"]["summary"]
    assert load["requests_ok"] > 0 and load["errors"] == 0
    assert {"p50", "p95", "p99"} <= set(load["latency_ms"])
    assert load["healthz"]["failures"] == 0
    assert report["quiet_faults"]["disconnect_mid_upload"]["max_busy_while_uploading"] == 0
    assert report["quiet_faults"]["slow_upload"]["status"] == 200
    assert report["time_limit"]["status"] == 503 and report["time_limit"]["next_requests"] == [200, 200]
    assert report["server_log"]["error_lines"] == 0, report["server_log"]


def test_payloads_are_the_samples_without_a_benchmark_folder(tmp_path: Path) -> None:
    payloads = loadtest.load_payloads(tmp_path / "missing")
    assert [p.name for p in payloads] == [f"sample/{n}" for n in loadtest.SAMPLE_NAMES]
    assert all(p.content_type.startswith("multipart/form-data; boundary=") for p in payloads)
