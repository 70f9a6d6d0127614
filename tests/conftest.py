"""Shared fixtures: a small, fast scenario (2 elements, 0.5 s runs), a fifth actuator type."""

from dataclasses import dataclass
from pathlib import Path

import pytest
from support import SMALL, restored_registry

from flexdamp.actuators import ProofMass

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


@pytest.fixture
def fifth_type():
    """A fifth actuator type (a lighter proof mass), registered only while the test runs."""
    with restored_registry():
        @dataclass(frozen=True)
        class SoftProofMass(ProofMass):
            kind = "soft_proof_mass"
            secondary_mass: float = 3.0

        yield SoftProofMass


@pytest.fixture(autouse=True)
def _terminal_width_unset(monkeypatch):
    """The suite runs as the CI does, whatever the user's shell exports: without COLUMNS, the CLI's
    output off a terminal is 200 columns wide; a test that wants a terminal's width sets it."""
    monkeypatch.delenv("COLUMNS", raising=False)
