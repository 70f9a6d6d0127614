"""Shared fixtures: a small, fast scenario (2 elements, 0.5 s runs)."""

from pathlib import Path

import pytest
from support import SMALL

@pytest.fixture
def small_toml(tmp_path: Path) -> Path:
    path = tmp_path / "small.toml"
    path.write_text(SMALL)
    return path


@pytest.fixture
def write_toml(tmp_path: Path):
    def write(text: str, name: str = "user.toml") -> Path:
        path = tmp_path / name
        path.write_text(text)
        return path

    return write
