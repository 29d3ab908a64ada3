"""Every ``curl`` and ``regionmap segment|render`` example of the README, run as written (live server).

The examples are taken from the README's ``sh`` blocks (a line ending in ``\\`` continues on the
next), run by bash from a folder that holds the repository's ``sample_maps/`` (as from the
repository root, without leaving the output files there), with two substitutions only: the
server's address for ``http://127.0.0.1:8000``, and this checkout's CLI for ``regionmap``.
curl runs with ``--fail-with-body``, so a non-2xx answer is a failure, as is a non-zero exit.
"""

from __future__ import annotations

import os
import re
import shlex
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest
from _server import ROOT, ServerProcess

README = (ROOT / "README.md").read_text()
README_URL = "http://127.0.0.1:8000"
RUNNABLE = re.compile(r"^(curl |regionmap (segment|render) )")


def readme_examples(text: str) -> list[str]:
    """The runnable commands of the ``sh`` blocks of ``text``, continuation lines joined."""
    commands = []
    for block in re.findall(r"```sh\n(.*?)```", text, flags=re.S):
        for command in re.sub(r"\\\n\s*", "", block).splitlines():
            command = command.strip()
            if RUNNABLE.match(command):
                commands.append(command)
    return commands


EXAMPLES = readme_examples(README)


def test_the_readme_has_the_examples_it_promises() -> None:
    # a change to the README's layout that hides the examples from this test must not pass quietly
    curls = [c for c in EXAMPLES if c.startswith("curl ")]
    cli = [c for c in EXAMPLES if c.startswith("regionmap ")]
    assert len(curls) >= 6 and len(cli) >= 4, EXAMPLES
    assert any("sample_maps/floorplan.json" in c for c in curls)
    assert any("sample_maps/floorplan.json" in c for c in cli)


@pytest.fixture(scope="module")
def server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[ServerProcess]:
    tmp = tmp_path_factory.mktemp("readme-server")
    proc = ServerProcess(f"sqlite:///{tmp / 'maps.db'}", tmp / "server.log")
    try:
        yield proc.start()
    finally:
        proc.stop()


@pytest.fixture
def workdir(tmp_path: Path) -> Path:
    (tmp_path / "sample_maps").symlink_to(ROOT / "sample_maps")
    return tmp_path


def _as_run(command: str, base_url: str) -> str:
    command = command.replace(README_URL, base_url)
    if command.startswith("curl "):
        return "curl --fail-with-body -sS " + command[len("curl "):]
    cli = f"{shlex.quote(sys.executable)} -m service.cli"
    return cli + command[len("regionmap"):]


@pytest.mark.parametrize("command", EXAMPLES)
def test_readme_example_runs_as_written(command: str, server: ServerProcess, workdir: Path) -> None:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    done = subprocess.run(["bash", "-o", "pipefail", "-c", _as_run(command, server.url)], cwd=workdir,
                          env=env, capture_output=True, timeout=300, check=False)
    assert done.returncode == 0, (command, done.stdout[-2000:], done.stderr[-2000:])
    written = [p for p in workdir.iterdir() if p.name != "sample_maps"]
    if command.startswith("curl ") and not written:
        assert done.stdout, command  # an answer, printed
    for path in written:
        assert path.stat().st_size > 0, (command, path.name)
