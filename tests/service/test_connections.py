"""Connections: the header timeout, the connection bound and the rate-limited accept errors.

The server test starts ``regionmap serve`` with a low file-descriptor limit
(``ulimit -n`` in its shell) and opens more half-open connections (request headers
never finished) than it has descriptors: /healthz must keep answering and the log
must stay short.
"""

from __future__ import annotations

import logging
import os
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from service.connections import ACCEPT_ERROR, RateLimitFilter

ROOT = Path(__file__).resolve().parents[2]
FD_LIMIT = 256
HALF_OPEN = 600  # more than the server has descriptors


def _record(msg: str) -> logging.LogRecord:
    return logging.LogRecord("asyncio", logging.ERROR, __file__, 1, msg, None, None)


def test_rate_limit_filter_passes_one_per_interval_and_counts_the_rest() -> None:
    f = RateLimitFilter(ACCEPT_ERROR, interval_s=3600)
    first = _record(ACCEPT_ERROR)
    assert f.filter(first)
    assert not any(f.filter(_record(ACCEPT_ERROR)) for _ in range(1000))
    assert f.filter(_record("something else"))  # other records pass
    f._last -= 7200  # an interval later
    later = _record(ACCEPT_ERROR)
    assert f.filter(later)
    assert "1000 more like it" in str(later.msg)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@pytest.fixture
def server(tmp_path: Path) -> Iterator[tuple[int, Path]]:
    port = _free_port()
    log = tmp_path / "server.log"
    env = {k: v for k, v in os.environ.items() if not k.startswith("REGIONMAP_")}
    env.update(REGIONMAP_WORKERS="1", REGIONMAP_HEADER_TIMEOUT_S="2", REGIONMAP_MAX_CONNECTIONS="64",
               REGIONMAP_DATABASE_URL=f"sqlite:///{tmp_path / 'c.db'}")
    cmd = (f"ulimit -n {FD_LIMIT}; exec {sys.executable} -m service.cli serve --host 127.0.0.1 "
           f"--port {port} --log-level warning")
    with open(log, "wb") as out:
        proc = subprocess.Popen(["bash", "-c", cmd], cwd=ROOT, env=env, stdout=out, stderr=subprocess.STDOUT)
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline:
            assert proc.poll() is None, log.read_text()
            if _healthz(port, timeout_s=2.0) == 200:
                break
            time.sleep(0.2)
        yield port, log
    finally:
        proc.terminate()
        try:
            proc.wait(15)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(5)


def _healthz(port: int, *, timeout_s: float) -> int:
    try:
        with socket.create_connection(("127.0.0.1", port), timeout=timeout_s) as s:
            s.sendall(b"GET /healthz HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n")
            data = b""
            while b"\r\n" not in data:
                piece = s.recv(4096)
                if not piece:
                    break
                data += piece
        return int(data.split(b" ", 2)[1]) if data.startswith(b"HTTP/1.1 ") else 0
    except OSError:
        return 0


def test_half_open_connections_do_not_take_the_server_down(server: tuple[int, Path]) -> None:
    port, log = server
    held: list[socket.socket] = []
    try:
        for _ in range(HALF_OPEN):
            try:
                s = socket.create_connection(("127.0.0.1", port), timeout=2)
                s.sendall(b"GET /healthz HTTP/1.1\r\nHost: 127.0.0.1\r\n")  # never the blank line
                held.append(s)
            except OSError:
                pass
        answers = []
        for _ in range(20):
            answers.append(_healthz(port, timeout_s=5.0))
            time.sleep(0.1)
        assert answers.count(200) >= 18, answers
        # a connection that never finishes its headers is closed after the header timeout
        probe = socket.create_connection(("127.0.0.1", port), timeout=10)
        probe.sendall(b"GET / HTTP/1.1\r\n")
        t0 = time.monotonic()
        assert probe.recv(100) == b""
        assert time.monotonic() - t0 < 8
        probe.close()
    finally:
        for s in held:
            s.close()
    lines = log.read_text(errors="replace").splitlines()
    assert sum(ACCEPT_ERROR in line for line in lines) <= 5, lines[-20:]
    assert len(lines) < 200, lines[-20:]
