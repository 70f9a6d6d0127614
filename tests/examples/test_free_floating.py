"""``examples/free_floating.toml`` (``beam.boundary = "free"``, three ``[[study.cases]]``) through every
command that runs a scenario's cases: each runs on the example's own three cases and its free beam."""

import json
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from flexdamp.cli import main

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "free_floating.toml"
#: The example's cases, as the file lists them, and the nodes each uses (the tip truss: the tip, node 4).
CASES = {"proof_mass": "0,2,4", "reaction_wheel": "0,2,4", "planar_truss_proof_mass": "4"}


def run(capsys, *args):
    rc = main([str(a) for a in args])
    out, err = capsys.readouterr()
    assert rc == 0 and "error" not in err, err
    return out


def test_modes_are_the_free_free_beams(capsys, tmp_path):
    """The bare beam's frequencies are the free-free Euler-Bernoulli beam's (beta L = 4.7300, 7.8532, 10.9956),
    not the cantilever's (1.8751, ...), and the rigid-body motions are left out, not shown as 0 Hz."""
    run(capsys, "modes", "-s", EXAMPLE, "-o", tmp_path, "--plot-modes", "1")
    f = pd.read_csv(tmp_path / "natural_frequencies.csv")
    configs = list(dict.fromkeys(f["configuration"]))
    assert configs == ["bare beam"] + [f"{k}{'@' + n if k != 'planar_truss_proof_mass' else ''} {w}"
                                       for k, n in CASES.items() for w in ("locked", "free")]
    assert (f["natural_frequency_hz"] > 0.1).all()  # no rigid-body (0 Hz) mode listed
    L, EI, rho = 20.16, 1.339e7, 34.3  # default.toml's beam, which the example keeps
    analytic = np.array([4.7300408, 7.8532046, 10.9956078]) ** 2 / (2 * np.pi * L**2) * np.sqrt(EI / rho)
    bare = f[f["configuration"] == "bare beam"]["natural_frequency_hz"].to_numpy()
    for got, exact, rtol in zip(bare, analytic, (2e-3, 1e-2, 2e-2)):  # 4 Hermite elements, consistent mass:
        assert exact <= got <= exact * (1 + rtol)  # Rayleigh-Ritz bounds from above
    # an actuator given on the command line, at the root node a clamped beam would refuse
    out = run(capsys, "modes", "-s", EXAMPLE, "-a", "proof_mass", "-n", "0,2,4")
    assert "proof mass at 0,2,4" in " ".join(out.split())


def test_compare_runs_the_examples_three_cases(capsys, tmp_path):
    run(capsys, "compare", "-s", EXAMPLE, "-i", "mode1", "-c", "lqr", "-j", "1", "-q", "-o", tmp_path)
    df = pd.read_csv(tmp_path / "compare.csv", dtype={"nodes": str})
    assert dict(zip(df["actuator"], df["nodes"])) == CASES and len(df) == 3
    # the initial condition is the scenario's single-mode strain energy (100 J), and the runs close the
    # energy balance E0 - E + J_P_net - J_R to round-off
    np.testing.assert_allclose(df["E0"], 100.0, rtol=1e-9)
    assert (df["energy_audit"].abs() < 1e-8).all() and (df["ended_by"] == "energy_tolerance").all()


def test_frequency_runs_the_examples_three_cases(capsys, tmp_path):
    out = run(capsys, "frequency", "-s", EXAMPLE, "-c", "lqr", "-q", "-o", tmp_path)
    assert "the rigid-body motion a load gives the whole beam is left out" in " ".join(out.split())
    df = pd.read_csv(tmp_path / "frequency.csv", dtype={"nodes": str})
    assert list(dict.fromkeys(df["actuator"])) == list(CASES) and set(df["loop"]) == {"open", "closed"}
    assert np.isfinite(df["magnitude"]).all()


def test_simulate_proof_mass_from_every_mode(capsys):
    """The example's own command line: all 8 flexible modes, 20 J each (E(0) = 160 J), to the energy tolerance with
    a closed energy audit (momentum conservation of the deflated free beam: tests/explore/test_beyond.py)."""
    out = run(capsys, "simulate", "-s", EXAMPLE, "-a", "proof_mass", "-i", "all", "-q")
    assert re.search(r"E\(0\)\W+160\W+J", out), out
    assert re.search(r"run ended by\W+energy_tolerance", out), out
    audit = float(re.search(r"energy audit \S+\W+(\S+)", out).group(1))
    assert abs(audit) < 1e-8


@pytest.mark.slow
def test_study_runs_the_examples_three_cases(capsys, tmp_path):
    run(capsys, "study", "-s", EXAMPLE, "--no-sensitivity", "--no-figures", "-q", "-j", "2", "-o", tmp_path)
    res = json.loads((tmp_path / "results.json").read_text())
    rows = res["table"]
    assert {(r["actuator"], r["nodes"]) for r in rows} == set(CASES.items())
    assert len(rows) == len(CASES) * 4 * 2  # the four initial conditions under both controllers
    assert all(abs(r["energy_audit"]) < 1e-8 for r in rows)
