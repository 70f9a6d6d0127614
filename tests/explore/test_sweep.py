"""Sweeps: local grid, equality with run_case, resume, failures, Dask."""

import json

import numpy as np
import pandas as pd
import pytest

from flexdamp.study import ScenarioError, load_scenario, run_case
from flexdamp.explore import sweep as sweep_mod
from flexdamp.explore.sweep import load_spec, run_sweep

SPEC = """
name = "tiny"
[defaults]
actuator = "proof_mass"
nodes = [1, 2]
"beam.n_elements" = 2
"simulation.t_max" = 0.3
[grid]
"motor.R_a" = [1.0, 2.3]
initial = ["mode1", "all"]
"""

INDICES = ["J", "J_P_net", "J_D", "J_R", "E0", "peak_voltage"]


def test_grid_runs_and_equals_run_case(tmp_path):
    spec = load_spec(text=SPEC)
    assert len(spec.cases) == 4 and len({c.case_id for c in spec.cases}) == 4
    res = run_sweep(spec, tmp_path / "out")
    t = res.table
    assert len(t) == 4 and (t["error"] == "").all()
    assert (tmp_path / "out" / "results.csv").exists() and (tmp_path / "out" / "results.parquet").exists()
    assert set(pd.read_parquet(tmp_path / "out" / "results.parquet")["case_id"]) == set(t["case_id"])
    for _, r in t.iterrows():
        sc = load_scenario(None, {"beam": {"n_elements": 2}, "simulation": {"t_max": 0.3},
                                  "motor": {"R_a": r["motor.R_a"]}, "study": {"cases": []}})
        direct = run_case(sc, "proof_mass", [1, 2], r["initial"]).row
        for k in INDICES:
            assert r[k] == pytest.approx(direct[k], rel=1e-12, abs=1e-12), k


def test_progress_once_per_case_with_its_parameter_values(tmp_path):
    spec = load_spec(text=SPEC)
    calls = []
    run_sweep(spec, tmp_path / "out", limit=3, progress=lambda *a: calls.append(a))
    assert [(done, total) for _, done, total in calls] == [(1, 4), (2, 4), (3, 4)]
    assert calls[0][0] == "R_a=1 initial=mode1"  # what varies, not the hash id; 1 for 1.0 (every digit kept)
    calls.clear()
    run_sweep(spec, tmp_path / "out", progress=lambda *a: calls.append(a))  # resumed: one case left
    assert calls == [("R_a=2.3 initial=all", 4, 4)]
    from flexdamp.explore.sweep_spec import _text

    assert _text(1.0000001) == "1.0000001" and _text(100.0) == "100" and _text([2, 3.5]) == "2,3.5"


def test_case_ids_are_stable():
    """A resumed sweep finds its cases by id in another process: the id is the documented digest of the
    case's parameters (SHA-1 of their sorted-key JSON, computed here), the same under any hash seed."""
    import hashlib
    import os
    import subprocess
    import sys

    cases = load_spec(text=SPEC).cases
    for c in cases:
        assert c.case_id == hashlib.sha1(json.dumps(c.params, sort_keys=True).encode()).hexdigest()[:12]
    code = ("from flexdamp.explore.sweep_spec import load_spec; "
            f"print(' '.join(c.case_id for c in load_spec(text={SPEC!r}).cases))")
    for seed in ("1", "2"):
        got = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                             env={**os.environ, "PYTHONHASHSEED": seed})
        assert got.returncode == 0, got.stderr
        assert got.stdout.split() == [c.case_id for c in cases]


def test_resume_does_not_redo_or_lose(tmp_path, monkeypatch):
    spec = load_spec(text=SPEC)
    calls = []
    real = sweep_mod.run_one

    def counting(raw, params):
        calls.append(json.dumps(params, sort_keys=True))
        return real(raw, params)

    monkeypatch.setattr(sweep_mod, "run_one", counting)
    first = run_sweep(spec, tmp_path / "out", limit=2)  # interrupted after 2 cases
    assert len(first.ran) == 2 and len(first.table) == 2
    assert len(pd.read_csv(tmp_path / "out" / "results.csv")) == 2
    before = {r["case_id"]: r for r in first.table.to_dict("records")}
    second = run_sweep(spec, tmp_path / "out")
    assert len(calls) == 4 and len(set(calls)) == 4  # each case evaluated exactly once
    assert sorted(second.skipped) == sorted(first.ran) and len(second.ran) == 2
    t = second.table.set_index("case_id")
    assert len(t) == 4
    for cid, r in before.items():  # the finished cases are kept as they were
        assert t.loc[cid, "J"] == r["J"]
    third = run_sweep(spec, tmp_path / "out")
    assert third.ran == [] and len(calls) == 4


def test_failing_case_is_recorded(tmp_path, monkeypatch):
    spec = load_spec(text=SPEC)
    real = sweep_mod.run_one

    def flaky(raw, params):
        if params["motor.R_a"] == 1.0 and params["initial"] == "all":
            params = {**params, "initial": "mode99"}  # fails inside the worker
        return real(raw, params)

    monkeypatch.setattr(sweep_mod, "run_one", flaky)
    res = run_sweep(spec, tmp_path / "out")
    assert len(res.table) == 4 and len(res.failed) == 1
    bad = res.table.set_index("case_id").loc[res.failed[0]]
    assert "mode 99" in bad["error"] and np.isnan(float(bad["J"]) if bad["J"] is not None else np.nan)


def test_spec_is_validated_before_running(tmp_path):
    with pytest.raises(ScenarioError, match=r"grid.motor.R_x: no scenario parameter 'motor.R_x'"):
        load_spec(text='[defaults]\nactuator = "proof_mass"\n[grid]\n"motor.R_x" = [1]\n')
    with pytest.raises(ScenarioError, match=r"motor.R_a"):
        load_spec(text='[defaults]\nactuator = "proof_mass"\n[grid]\n"motor.R_a" = [1, -2]\n')
    with pytest.raises(ScenarioError, match=r"^cases\[1\]: nodes: must be an integer in \[1, 4\].*, got 9$"):
        load_spec(text='[[cases]]\nactuator = "proof_mass"\nnodes=[2]\n[[cases]]\nactuator = "proof_mass"\nnodes = [9]\n')
    with pytest.raises(ScenarioError, match=r"^cases\[0\]: nodes: must be an integer in \[1, 6\]"):  # the case's beam
        load_spec(text='[[cases]]\nactuator = "proof_mass"\nnodes = [7]\n"beam.n_elements" = 6\n')
    assert len(load_spec(text='[[cases]]\nactuator = "proof_mass"\nnodes = [6]\n"beam.n_elements" = 6\n').cases) == 1
    with pytest.raises(ScenarioError, match="controller"):
        load_spec(text='[defaults]\nactuator = "proof_mass"\n[grid]\ncontroller = ["lqr", "pid"]\n')
    with pytest.raises(ScenarioError, match="bogus: unknown sweep key"):
        load_spec(text='bogus = 1\n[grid]\nactuator = ["proof_mass"]\n')


@pytest.mark.slow
def test_dask_local_cluster_equals_local(tmp_path):
    distributed = pytest.importorskip("dask.distributed")
    spec = load_spec(text=SPEC)
    local = run_sweep(spec, tmp_path / "local").table.set_index("case_id")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        remote = run_sweep(spec, tmp_path / "dask", scheduler=cluster.scheduler_address).table.set_index("case_id")
    assert sorted(remote.index) == sorted(local.index)
    for k in INDICES:
        np.testing.assert_allclose(remote.loc[local.index, k].astype(float), local[k].astype(float), rtol=1e-12)


def test_local_processes_equal_serial(tmp_path):
    spec = load_spec(text=SPEC)
    a = run_sweep(spec, tmp_path / "a").table.set_index("case_id")
    b = run_sweep(spec, tmp_path / "b", workers=2).table.set_index("case_id")
    for k in INDICES:
        np.testing.assert_allclose(b.loc[a.index, k].astype(float), a[k].astype(float), rtol=1e-12)


def test_the_command_lists_a_failed_case_by_its_parameters(tmp_path, monkeypatch, capsys):
    from flexdamp.cli import main

    (tmp_path / "s.toml").write_text(SPEC)
    real = sweep_mod.run_one

    def flaky(raw, params):
        if params["motor.R_a"] == 1.0 and params["initial"] == "all":
            params = {**params, "initial": "mode99"}
        return real(raw, params)

    monkeypatch.setattr(sweep_mod, "run_one", flaky)
    # a case that fails while running: the others are kept, the command says how many failed and exits 1
    assert main(["sweep", str(tmp_path / "s.toml"), "-o", str(tmp_path / "out"), "-q", "-j", "1"]) == 1
    out, err = capsys.readouterr()
    line = next(x for x in out.splitlines() if "mode 99" in x)
    assert "R_a=1" in line and "initial=all" in line, line  # what the case is, then its id
    assert err.count("\n") == 1 and err.startswith("error: 1 of 4 sweep case(s) failed at run time"), err
    t = pd.read_csv(tmp_path / "out" / "results.csv")
    assert len(t) == 4 and t["error"].notna().sum() == 1 and t["J"].notna().sum() == 3
    # a resume that skips the failed case still reports it: the table is not whole
    monkeypatch.setattr(sweep_mod, "run_one", lambda raw, params: pytest.fail("nothing is left to run"))
    assert main(["sweep", str(tmp_path / "s.toml"), "-o", str(tmp_path / "out"), "-q", "-j", "1"]) == 1
    assert capsys.readouterr().err.startswith("error: 1 of 4 sweep case(s) failed")
    monkeypatch.setattr(sweep_mod, "run_one", real)  # --retry-failed reruns it, unbroken: status 0
    assert main(["sweep", str(tmp_path / "s.toml"), "-o", str(tmp_path / "out"), "-q", "-j", "1",
                 "--retry-failed"]) == 0
    assert pd.read_csv(tmp_path / "out" / "results.csv")["J"].notna().sum() == 4


RK2_NO_STEP = """
[defaults]
actuator = "proof_mass"
nodes = [1, 2]
"beam.n_elements" = 2
"simulation.t_max" = 0.05
[grid]
"simulation.integrator" = ["rk2"]
"""


def test_a_sweep_case_without_its_integrators_step_is_refused_before_any_run(tmp_path, monkeypatch, capsys):
    from flexdamp.cli import main

    with pytest.raises(ScenarioError, match=r"^grid\[0\]: simulation\.dt: required by the rk2 integrator"):
        load_spec(text=RK2_NO_STEP)
    (tmp_path / "s.toml").write_text(RK2_NO_STEP)
    monkeypatch.setattr(sweep_mod, "run_all", lambda *a, **k: pytest.fail("ran before the cases were checked"))
    assert main(["sweep", str(tmp_path / "s.toml"), "-o", str(tmp_path / "out"), "-q"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("error: grid[0]: simulation.dt: "), err
    assert "Traceback" not in err and not (tmp_path / "out").exists()


def test_a_sweep_can_give_the_step_the_default_leaves_out(tmp_path):
    """``simulation.dt`` is not in the default scenario (it is optional) but a sweep may set it; each rk2 case
    then runs with that step, equal to run_case on the same scenario."""
    spec = load_spec(text=RK2_NO_STEP.replace('["rk2"]', '["rk2"]\n"simulation.dt" = [2e-5, 5e-5]'))
    res = run_sweep(spec, tmp_path / "out")
    t = res.table
    assert len(t) == 2 and (t["error"] == "").all() and (t["integrator"] == "rk2").all()
    for _, r in t.iterrows():
        sc = load_scenario(None, {"beam": {"n_elements": 2}, "study": {"cases": []},
                                  "simulation": {"t_max": 0.05, "integrator": "rk2", "dt": r["simulation.dt"]}})
        direct = run_case(sc, "proof_mass", [1, 2], "mode1")
        assert direct.result.stats.step == r["simulation.dt"]
        for k in INDICES:
            assert r[k] == pytest.approx(direct.row[k], rel=1e-12, abs=1e-12), k
    assert t["J"].iloc[0] != pytest.approx(t["J"].iloc[1], rel=1e-9)  # the step reached the runs


#: The README's "Every results table ... has the same leading columns in the same order", written out here.
README_LEADING = ["actuator", "nodes", "controller", "initial", "J", "J_P_net", "J_P_drawn", "J_P_abs", "J_D", "J_R",
                  "E0", "peak_voltage", "peak_current", "saturated_time", "time_to_1pct", "energy_audit", "riccati_residual",
                  "ended_by", "t_end", "integrator", "ended_with_tail", "notes"]


def test_the_readmes_column_contract_is_the_one_schema():
    """The README's list of every results table's leading columns is RESULT_COLUMNS, in order."""
    import re
    from pathlib import Path

    from flexdamp.study.cases import RESULT_COLUMNS

    text = " ".join((Path(__file__).parents[2] / "README.md").read_text(encoding="utf-8").split())
    listed = re.search(r"has the same leading columns in the same order: `([^`]+)`", text).group(1)
    assert [c.strip() for c in listed.split(",")] == list(RESULT_COLUMNS) == README_LEADING


def test_results_table_leads_with_the_columns_of_every_results_table_and_names_the_nodes_used(tmp_path):
    from flexdamp.cli import main

    spec = load_spec(text="""
[defaults]
"beam.n_elements" = 2
"simulation.t_max" = 0.05
[grid]
"motor.R_a" = [1.0, 2.3]
[[cases]]
actuator = "proof_mass"
nodes = [1, 2]
[[cases]]
actuator = "planar_truss"
[[cases]]
actuator = "planar_truss_proof_mass"
""")
    res = run_sweep(spec, tmp_path / "out")
    csv = pd.read_csv(tmp_path / "out" / "results.csv", dtype={"nodes": str})
    for t in (res.table, csv, pd.read_parquet(tmp_path / "out" / "results.parquet")):
        assert list(t.columns[: len(README_LEADING)]) == README_LEADING
        # then the case's scenario parameters (the [defaults] and the grid's) and its id
        n = len(README_LEADING)
        assert list(t.columns[n:n + 4]) == ["beam.n_elements", "simulation.t_max", "motor.R_a", "case_id"]
    # the nodes used: the case's own, else the class's place (the root bay at node 0, the tip truss at the
    # tip, node n_elements = 2), as compare.csv names them
    assert dict(zip(csv["actuator"], csv["nodes"])) == {"proof_mass": "1,2", "planar_truss": "0",
                                                         "planar_truss_proof_mass": "2"}
    # the same schema and values as compare.csv of the same scenario
    sc = tmp_path / "s.toml"
    sc.write_text('[beam]\nn_elements = 2\n[simulation]\nt_max = 0.05\n[motor]\nR_a = 1.0\n'
                  '[[study.cases]]\nactuator = "proof_mass"\nnodes = [1, 2]\n'
                  '[[study.cases]]\nactuator = "planar_truss"\n[[study.cases]]\nactuator = "planar_truss_proof_mass"\n')
    assert main(["compare", "-s", str(sc), "-i", "mode1", "-o", str(tmp_path / "cmp"), "-q", "-j", "1"]) == 0
    cmp = pd.read_csv(tmp_path / "cmp" / "compare.csv", dtype={"nodes": str})
    assert list(cmp.columns[: len(README_LEADING)]) == README_LEADING
    mine = csv[csv["motor.R_a"] == 1.0].set_index("actuator")
    for _, r in cmp.iterrows():
        assert mine.loc[r["actuator"], "nodes"] == r["nodes"]
        assert mine.loc[r["actuator"], "J"] == pytest.approx(r["J"], rel=1e-12)


def test_a_sweeps_columns_file_gives_a_swept_parameter_its_unit(tmp_path, capsys):
    from pathlib import Path

    from flexdamp.cli import main

    spec = Path(__file__).resolve().parents[2] / "examples" / "sweep_ra.toml"
    assert main(["sweep", str(spec), "-o", str(tmp_path / "out"), "-q", "-j", "1"]) == 0
    cols = pd.read_csv(tmp_path / "out" / "results_columns.csv", keep_default_na=False).set_index("column")
    assert cols.loc["motor.R_a", "unit"] == "Ohm"  # the scenario's own unit for it
    assert list(cols.index) == list(pd.read_csv(tmp_path / "out" / "results.csv").columns)
