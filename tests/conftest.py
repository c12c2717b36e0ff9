"""Shared test settings."""

from __future__ import annotations

import pytest


@pytest.fixture(autouse=True)
def _private_design_cache(tmp_path_factory, monkeypatch):
    """``magfil design`` shares a point store (``$MAGFIL_CACHE``); tests never read the user's."""
    monkeypatch.setenv("MAGFIL_CACHE", str(tmp_path_factory.getbasetemp() / "magfil-cache"))
