"""Shared test set-up: every test gets its own workspace, never the user's."""

import os

import pytest

os.environ.setdefault("OMP_NUM_THREADS", "1")
# Ray reads this when imported; without it, it binds to the machine's address
os.environ["RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"] = "0"


@pytest.fixture(autouse=True)
def _isolated_workspace(tmp_path, monkeypatch):
    monkeypatch.setenv("SCOUT_WORKSPACE", str(tmp_path / "workspace.sqlite"))
    monkeypatch.delenv("XDG_DATA_HOME", raising=False)
