"""Fixtures for the app's tests."""

from __future__ import annotations

from pathlib import Path

import pytest

from bgtui.io.maps import MapDocument
from tui_helpers import PAPER_MAP, paper_doc


@pytest.fixture
def paper() -> MapDocument:
    return paper_doc()


@pytest.fixture
def paper_copy(tmp_path: Path) -> str:
    """The paper map copied into a temporary folder, so saves and exports land there."""
    target = tmp_path / "paper_fig2.map"
    target.write_text(Path(PAPER_MAP).read_text())
    return str(target)


@pytest.fixture(autouse=True)
def config_home(tmp_path: Path, monkeypatch) -> Path:
    """Each test gets its own config folder: the remembered theme and queries never leak
    between tests, nor into the user's own ~/.config."""
    home = tmp_path / "config-home"
    monkeypatch.setenv("XDG_CONFIG_HOME", str(home))
    return home / "bgtui"
