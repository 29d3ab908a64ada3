"""End to end: ``regionmap serve`` in its own process on a free loopback port, spoken to over HTTP.

Every sample map goes in as a curl user would send it (multipart YAML + PGM); the
answers are checked as GeoJSON. Also: /healthz keeps answering while a 25-megapixel map
is segmented, a body over the limit is refused while it is still streaming in, and the
server stops cleanly on SIGTERM.
"""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import httpx
import numpy as np
import pytest
from _server import ServerProcess, alive, descendants, free_port

pytestmark = pytest.mark.e2e

SAMPLES = Path(__file__).resolve().parents[2] / "sample_maps"
NAMES = ["floorplan", "floorplan_clutter", "extreme", "island", "office_1000"]
MAX_BODY = 48 << 20


@pytest.fixture(scope="module")
def server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[ServerProcess]:
    d = tmp_path_factory.mktemp("e2e")
    srv = ServerProcess(f"sqlite:///{d / 'maps.db'}", d / "server.log",
                        REGIONMAP_MAX_BODY_BYTES=str(MAX_BODY), REGIONMAP_WORKERS="2")
    try:
        yield srv.start()
    finally:
        srv.stop()  # the server, its workers and their resource tracker


def post_sample(url: str, name: str, query: str = "", **kw: Any) -> httpx.Response:
    files = {"yaml": (f"{name}.yaml", (SAMPLES / f"{name}.yaml").read_bytes(), "application/yaml"),
             "image": (f"{name}.pgm", (SAMPLES / f"{name}.pgm").read_bytes(), "image/x-portable-graymap")}
    return httpx.post(f"{url}/v1/segment{query}", files=files, timeout=60, **kw)


@pytest.mark.parametrize("name", NAMES)
def test_each_sample_map_gives_regions(server: ServerProcess, name: str) -> None:
    r = post_sample(server.url, name)
    assert r.status_code == 200, r.text
    assert r.headers["content-type"] == "application/geo+json"
    fc = r.json()
    assert fc["type"] == "FeatureCollection"
    found = [f for f in fc["features"] if f["properties"]["kind"] == "region"]
    assert found, f"{name}: no regions"
    assert len(found) == fc["regionmap"]["n_regions"]
    for f in found:
        assert f["type"] == "Feature"
        assert f["geometry"]["type"] in ("Polygon", "MultiPolygon")
        assert f["properties"]["area_m2"] > 0
        assert isinstance(f["properties"]["id"], int)
        x0, y0, x1, y1 = f["bbox"]
        assert x0 < x1 and y0 < y1
    if name == "island":
        assert len(found) >= 2, "two separate free areas cannot be one region"


def test_methods_over_http(server: ServerProcess) -> None:
    body = httpx.get(f"{server.url}/v1/methods", timeout=10).json()
    assert body["limits"]["max_body_bytes"] == MAX_BODY
    assert httpx.get(f"{server.url}/docs", timeout=10).status_code == 200


def _office_tiled(n: int) -> bytes:
    raw = (SAMPLES / "office_1000.pgm").read_bytes()
    tile = np.frombuffer(raw[-1000 * 1000:], np.uint8).reshape(1000, 1000)
    return f"P5\n{1000 * n} {1000 * n}\n255\n".encode() + np.tile(tile, (n, n)).tobytes()


def test_health_answers_while_a_large_map_is_segmented(server: ServerProcess) -> None:
    big = _office_tiled(5)  # 5000 x 5000 cells, seconds of work
    result: dict[str, Any] = {}

    def post() -> None:
        result["r"] = httpx.post(f"{server.url}/v1/segment", content=big, timeout=120,
                                 headers={"content-type": "image/x-portable-graymap"})

    worker = threading.Thread(target=post)
    worker.start()
    time.sleep(0.5)
    answers = 0
    busy_seen = False
    while worker.is_alive():
        r = httpx.get(f"{server.url}/healthz", timeout=5)
        assert r.status_code == 200
        answers += 1
        busy_seen = busy_seen or httpx.get(f"{server.url}/readyz", timeout=5).json()["busy"] > 0
        time.sleep(0.05)
    worker.join()
    assert result["r"].status_code == 200, result["r"].text
    assert busy_seen, "the large map finished before health was probed; make it larger"
    # the event loop is not blocked by the work: health answers again and again while the worker
    # computes (how fast it answers is the load script's figure, not a test's)
    assert answers >= 3, f"/healthz answered only {answers} times during the work"


def read_answer(s: socket.socket, answer: bytes = b"") -> bytes:
    """Read an HTTP/1.1 answer (head and Content-Length body) from ``s``."""
    s.settimeout(5)
    while b"\r\n\r\n" not in answer or len(answer.split(b"\r\n\r\n", 1)[1]) < _length(answer):
        part = s.recv(65536)
        if not part:
            break
        answer += part
    return answer


def _length(answer: bytes) -> int:
    for line in answer.split(b"\r\n\r\n", 1)[0].split(b"\r\n")[1:]:
        key, _, value = line.partition(b":")
        if key.strip().lower() == b"content-length":
            return int(value)
    return 0


def test_body_over_the_limit_is_refused_while_streaming(server: ServerProcess) -> None:
    with socket.create_connection(("127.0.0.1", server.port), timeout=10) as s:
        s.sendall(b"POST /v1/segment HTTP/1.1\r\nHost: 127.0.0.1\r\n"
                  b"Content-Type: image/x-portable-graymap\r\nTransfer-Encoding: chunked\r\n\r\n")
        chunk = bytes(1 << 20)
        sent = 0
        answer = b""
        s.settimeout(0.05)
        while sent < 4 * MAX_BODY and b"\r\n\r\n" not in answer:
            try:
                s.sendall(b"%x\r\n" % len(chunk) + chunk + b"\r\n")
                sent += len(chunk)
            except OSError:  # the server may close the connection once it has answered
                pass
            try:
                answer += s.recv(65536)
            except TimeoutError:
                pass
            except OSError:
                break
        answer = read_answer(s, answer)
    assert answer.startswith(b"HTTP/1.1 413"), answer[:200]
    assert sent < 2 * MAX_BODY, f"the answer came only after {sent} bytes"
    body = answer.split(b"\r\n\r\n", 1)[1]
    if body:
        assert b"body_too_large" in body


def test_too_long_content_length_is_refused_before_the_body(server: ServerProcess) -> None:
    with socket.create_connection(("127.0.0.1", server.port), timeout=10) as s:
        s.sendall(b"POST /v1/segment HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: image/png\r\n"
                  b"Content-Length: %d\r\n\r\n" % (MAX_BODY + 1))
        answer = read_answer(s)
    assert answer.startswith(b"HTTP/1.1 413")
    assert json.loads(answer.split(b"\r\n\r\n", 1)[1])["type"] == "body_too_large"


def test_stops_cleanly_on_sigterm(tmp_path: Path) -> None:
    port = free_port()
    env = {**os.environ, "REGIONMAP_WORKERS": "1", "REGIONMAP_DATABASE_URL": f"sqlite:///{tmp_path / 'm.db'}"}
    proc = subprocess.Popen([sys.executable, "-m", "service.cli", "serve", "--port", str(port)],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, env=env)
    try:
        deadline = time.monotonic() + 60
        while True:
            try:
                if httpx.get(f"http://127.0.0.1:{port}/readyz", timeout=1).status_code == 200:
                    break
            except httpx.TransportError:
                pass
            assert time.monotonic() < deadline and proc.poll() is None
            time.sleep(0.1)
        proc.send_signal(signal.SIGTERM)
        out, _ = proc.communicate(timeout=20)
        # uvicorn shuts down gracefully, then re-raises the signal it caught: -SIGTERM is a clean stop
        assert proc.returncode in (0, -signal.SIGTERM), out.decode(errors="replace")
        assert b"Application shutdown complete" in out and b"Traceback" not in out
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(10)


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads the process tree from Linux /proc")
def test_workers_exit_when_the_server_is_killed(tmp_path: Path) -> None:
    srv = ServerProcess(f"sqlite:///{tmp_path / 'm.db'}", tmp_path / "server.log", REGIONMAP_WORKERS="2")
    try:
        srv.start()
        assert srv.proc is not None
        below = descendants(srv.proc.pid)
        assert len(below) >= 3, below  # two workers and multiprocessing's resource tracker
        srv.kill_server()  # SIGKILL: no shutdown code runs in the server
        deadline = time.monotonic() + 15
        while alive(below) and time.monotonic() < deadline:
            time.sleep(0.1)
        assert not alive(below), f"still running after the server was killed: {sorted(alive(below))}"
    finally:
        srv.stop()
