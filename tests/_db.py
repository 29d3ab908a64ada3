"""Databases for the tests (not a test module): the PostgreSQL URL CI hands the suite, and a clean slate."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
import sqlalchemy

# a new version's registration as the store keeps it: the identity (same frame), a good fit
REGISTRATION = {"rotation_rad": 0.0, "rotation_deg": 0.0, "translation_m": [0.0, 0.0], "scale": 1.0,
                "same_frame": True, "grid_affine": [[1, 0, 0], [0, 1, 0]],
                "fit": {"score": 0.9, "overlap": 1.0, "walls": 10, "agreeing": 9}}


def postgres_url() -> str:
    """``REGIONMAP_TEST_POSTGRES_URL``; skips without it, except under CI, where that is a failure."""
    url = os.environ.get("REGIONMAP_TEST_POSTGRES_URL")
    if url:
        return url
    if os.environ.get("CI"):
        pytest.fail(
            "REGIONMAP_TEST_POSTGRES_URL is not set under CI: .ci/extras.sh should have started PostgreSQL"
        )
    pytest.skip('REGIONMAP_TEST_POSTGRES_URL is not set (run: eval "$(bash .ci/extras.sh)")')


def empty_database(url: str) -> str:
    """Drop every table of the database at ``url`` (ours and Alembic's version table); the URL."""
    engine = sqlalchemy.create_engine(url)
    try:
        tables = sqlalchemy.MetaData()
        tables.reflect(engine)
        tables.drop_all(engine)
    finally:
        engine.dispose()
    return url


def store_url(kind: str, tmp_path: Path, *, name: str = "store.db") -> str:
    """A fresh store's URL for the ``sqlite`` or ``postgresql`` run of a test: a SQLite file in
    ``tmp_path``, or CI's PostgreSQL emptied (a clean schema per test; skipped without it)."""
    if kind == "sqlite":
        return f"sqlite:///{tmp_path / name}"
    return empty_database(postgres_url())
