"""Shared fixtures: a small, fast scenario (2 elements, 0.5 s runs)."""

from pathlib import Path

import pytest

SMALL = """
[beam]
n_elements = 2
[simulation]
t_max = 0.5
out_dt = 0.05
[study]
initials = ["mode1", "all"]
[[study.cases]]
actuator = "proof_mass"
nodes = [1, 2]
[[study.cases]]
actuator = "reaction_wheel"
nodes = [1, 2]
[[study.cases]]
actuator = "planar_truss"
[[study.cases]]
actuator = "planar_truss_proof_mass"
"""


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
