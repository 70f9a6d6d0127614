"""Shared fixtures: a small, fast scenario (2 elements, 0.5 s runs)."""

import json
from pathlib import Path

import pytest

def scenario_text(t_max: float, initials: list[str]) -> str:
    """A 2-element scenario with all four actuators (fast runs)."""
    return f"""
[beam]
n_elements = 2
[simulation]
t_max = {t_max}
out_dt = 0.05
[study]
initials = {json.dumps(initials)}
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


SMALL = scenario_text(0.5, ["mode1", "all"])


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
