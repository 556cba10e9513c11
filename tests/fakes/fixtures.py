"""Pytest fixtures the model-backend tests share (import them into a test module to use them)."""

from __future__ import annotations

import pytest


@pytest.fixture(autouse=True)
def loopback_without_proxy(monkeypatch):
    """Keep a proxy configured on the machine (HTTP_PROXY, ...) from intercepting loopback requests."""
    for name in ("NO_PROXY", "no_proxy"):
        monkeypatch.setenv(name, "127.0.0.1,localhost")
