"""The HTTP routes, one module per resource; :func:`install_routes` adds them all to an app."""

from __future__ import annotations

from fastapi import FastAPI

from . import compute, health, maps, navigation, regions, versions
from .page import install_page

__all__ = ["install_routes"]


def install_routes(app: FastAPI) -> None:
    """The /v1 routes, the health probes and the labelling page at ``/``."""
    for module in (compute, maps, regions, versions, navigation, health):
        app.include_router(module.router)
    install_page(app)
