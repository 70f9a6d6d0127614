"""Issue 14 items 4, 6 and 7: outputs checked before any work, written atomically, stale files
removed, sweep state that survives damage, a lock, incremental tables, a dying worker."""

import errno
import fcntl
import json
import os
from pathlib import Path

import pandas as pd
import pytest

from flexdamp import outputs
from flexdamp.cli import main
from flexdamp.explore import pool
from flexdamp.explore.sweep_store import SweepStore

SWEEP = ('[defaults]\nactuator = "proof_mass"\nnodes = [1, 2]\n"beam.n_elements" = 2\n'
         '"simulation.t_max" = 0.2\n[grid]\n"motor.R_a" = [1.0, 2.0, 3.0]\n')


def one_error(capsys, rc, field):
    err = capsys.readouterr().err
    assert rc == 2 and "Traceback" not in err, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"error: {field}:"), err
    return lines[0]


@pytest.fixture
def no_work(monkeypatch):
    """Any computation fails the test: the output check must come first."""
    import importlib
    import pkgutil

    import flexdamp
    # every module imported first: one imported while the patches stand (``from .cases import
    # prepare``) would keep the patched function after the test (a later study then 'computed
    # before the output was checked' when this file ran alone)
    for info in pkgutil.walk_packages(flexdamp.__path__, "flexdamp."):
        if not info.name.endswith("__main__"):  # python -m flexdamp: it runs the command line
            importlib.import_module(info.name)
    import flexdamp.explore.placement as placement
    import flexdamp.explore.sweep as sweep
    import flexdamp.study as study
    import flexdamp.study.cases as cases
    import flexdamp.study.results as results

    def work(*a, **k):
        raise AssertionError("computed before the output was checked")

    for mod, name in ((results, "run_study"), (results, "plan_study"), (study, "run_case"), (cases, "compare"), (placement, "place"),
                      (sweep, "run_all"), (cases, "prepare")):
        monkeypatch.setattr(mod, name, work)


@pytest.mark.parametrize("kind", ["file", "under-file", "unreachable"])
@pytest.mark.parametrize("command", [
    ["study", "--no-sensitivity"], ["place", "-a", "planar_truss", "-q"], ["compare", "-q"],
    ["simulate", "-a", "proof_mass"], ["modes"], ["params"], ["sweep", "SPEC", "-q"], ["rates", "-q"],
])
def test_bad_output_folder_fails_before_any_work(tmp_path, capsys, no_work, command, kind):
    afile = tmp_path / "afile"
    afile.write_text("not a folder")
    out = {"file": afile, "under-file": afile / "sub", "unreachable": Path("/proc/flexdamp-nowhere/out")}[kind]
    spec = tmp_path / "s.toml"
    spec.write_text(SWEEP)
    args = [str(spec) if a == "SPEC" else a for a in command]
    rc = main(args + ["-o", str(out)])
    one_error(capsys, rc, "out")
    assert afile.read_text() == "not a folder"


@pytest.mark.parametrize("target", ["dir", "under-file"])
def test_export_bad_output_file_fails_before_work(tmp_path, capsys, no_work, target):
    afile = tmp_path / "afile"
    afile.write_text("x")
    (tmp_path / "d.json").mkdir()
    out = tmp_path / "d.json" if target == "dir" else afile / "p.json"
    one_error(capsys, main(["export", "-a", "proof_mass", "--out", str(out)]), "out")


def test_export_extension_must_match_format(tmp_path, capsys):
    line = one_error(capsys, main(["export", "-a", "proof_mass", "-f", "json", "--out", str(tmp_path / "x.mat")]),
                     "out")
    assert ".json" in line and not (tmp_path / "x.mat").exists()


def _enospc(*a, **k):
    raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))


def test_atomic_writer_keeps_the_old_file_on_a_full_disk(tmp_path, monkeypatch):
    f = tmp_path / "results.json"
    outputs.write_text(f, "complete old file")
    monkeypatch.setattr(Path, "write_text", _enospc)
    with pytest.raises(outputs.OutputError, match=r"^out: cannot write .*results.json \(No space left on device\)"):
        outputs.write_text(f, "new")
    assert f.read_text(encoding="utf-8") == "complete old file"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["results.json"]  # no temporary left behind


def test_study_on_a_full_disk_keeps_what_was_written(small_toml, tmp_path, capsys, monkeypatch):
    out = tmp_path / "st"
    out.mkdir()
    (out / "results.json").write_text("earlier complete results")
    import flexdamp.study.report as report

    def full_at_results(path, text, field="out"):  # the disk fills up at results.json
        with outputs.atomic_path(path, field) as tmp:
            if Path(path).name == "results.json":
                _enospc()
            tmp.write_text(text, encoding="utf-8")
        return Path(path)

    monkeypatch.setattr(report, "write_text", full_at_results)
    rc = main(["study", "-s", str(small_toml), "-o", str(out), "-q", "--no-sensitivity", "--no-figures",
               "--controllers", "lqr"])
    line = one_error(capsys, rc, "out")
    assert "No space left on device" in line
    assert (out / "results.json").read_text() == "earlier complete results"
    assert len(pd.read_csv(out / "table1.csv")) > 0  # written before, kept
    assert not [p for p in out.iterdir() if ".tmp" in p.name]


@pytest.mark.slow
def test_study_rerun_removes_the_earlier_runs_files(small_toml, tmp_path, capsys):
    out = tmp_path / "st"
    base = ["study", "-s", str(small_toml), "-o", str(out), "-q", "--no-sensitivity", "--controllers", "lqr"]
    assert main(base) == 0
    pngs = sorted(p.name for p in out.glob("*.png"))
    assert pngs
    first = {p.name for p in out.iterdir()}
    (out / "mine.txt").write_text("the user's own")
    capsys.readouterr()
    assert main(base + ["--no-figures"]) == 0
    gone = first - {p.name for p in out.iterdir()}  # the figures (frequency.csv, a table, stays)
    assert set(pngs) <= gone
    said = [line for line in capsys.readouterr().out.splitlines() if line.startswith("removed")]
    assert len(said) == 1 and f"removed {len(gone)} file(s)" in said[0]
    assert not list(out.glob("*.png")) and (out / "mine.txt").exists() and (out / "frequency.csv").exists()
    html = (out / "report.html").read_text()
    assert all(name not in html for name in pngs)


def test_a_legacy_folder_lists_its_stale_files(tmp_path):
    from flexdamp.study.report import remove_stale

    (tmp_path / "fig11_proof_mass.png").write_bytes(b"old")
    (tmp_path / "notes.txt").write_text("mine")
    f = outputs.write_text(tmp_path / "results.json", "{}")
    removed, listed = remove_stale(tmp_path, {"results.json": f})
    assert removed == [] and listed == ["fig11_proof_mass.png"]
    assert (tmp_path / ".flexdamp-files").read_text() == "results.json\n"
    removed, _ = remove_stale(tmp_path, {})
    assert removed == ["results.json"] and not f.exists()


# ---- sweep state (item 7) ---------------------------------------------------------------

@pytest.fixture
def swept(tmp_path):
    spec = tmp_path / "s.toml"
    spec.write_text(SWEEP)
    out = tmp_path / "sw"
    assert main(["sweep", str(spec), "-o", str(out), "-q"]) == 0
    return spec, out, pd.read_csv(out / "results.csv")


def _same_rows(a, b):
    drop = ["case_seconds", "host", "wall_time"]
    pd.testing.assert_frame_equal(a.drop(columns=drop), b.drop(columns=drop))


@pytest.mark.parametrize("damage", ["", "{not json", "[1, 2]"])
def test_damaged_manifest_is_reported_and_recomputed(swept, capsys, damage):
    spec, out, ref = swept
    (out / "sweep.json").write_text(damage)
    capsys.readouterr()
    assert main(["sweep", str(spec), "-o", str(out), "-q"]) == 0
    o, err = capsys.readouterr()
    assert err == "" and "ran 3 case(s)" in o
    assert len([line for line in o.splitlines() if "sweep.json" in line and "damaged" in line]) == 1
    _same_rows(pd.read_csv(out / "results.csv"), ref)
    assert json.loads((out / "sweep.json").read_text())["n_cases"] == 3


@pytest.mark.parametrize("damage", ["", "{}", "[1, 2]", '{"case_id": "someone-else"}', "\xff\xfe"])
def test_damaged_part_is_reported_and_recomputed(swept, capsys, damage):
    spec, out, ref = swept
    part = sorted((out / "parts").glob("*.json"))[0]
    part.write_bytes(damage.encode("latin-1"))
    capsys.readouterr()
    assert main(["sweep", str(spec), "-o", str(out), "-q"]) == 0
    o, err = capsys.readouterr()
    assert err == "" and "ran 1 case(s)" in o and "2 already done" in o
    assert len([line for line in o.splitlines() if part.name in line and "damaged" in line]) == 1
    _same_rows(pd.read_csv(out / "results.csv"), ref)


def test_second_sweep_into_a_folder_is_locked_out(tmp_path, capsys):
    spec = tmp_path / "s.toml"
    spec.write_text(SWEEP)
    out = tmp_path / "sw"
    out.mkdir()
    with open(out / ".lock", "a+") as fh:  # a first sweep holding the folder
        fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        line = one_error(capsys, main(["sweep", str(spec), "-o", str(out), "-q"]), "out")
    assert "another sweep is writing to" in line
    assert not list((out / "parts").glob("*.json"))
    assert main(["sweep", str(spec), "-o", str(out), "-q"]) == 0  # released: runs


def test_tables_are_written_as_parts_arrive(tmp_path, monkeypatch):
    from flexdamp.explore.sweep import load_spec, run_sweep

    monkeypatch.setattr(SweepStore, "TABLE_EVERY_S", 0.0)
    seen = []

    def progress(what, done, total):
        seen.append(len(pd.read_csv(tmp_path / "sw" / "results.csv")))

    run_sweep(load_spec(text=SWEEP), tmp_path / "sw", progress=progress)
    assert seen == [1, 2, 3]


def _die(shared, arg):
    if arg == 1:
        os._exit(3)
    return arg


def test_a_dying_local_worker_is_one_clear_error():
    with pytest.raises(pool.PoolError, match=r"^workers: a worker process died while running"):
        list(pool.run_all(_die, None, [(f"j{i}", i) for i in range(3)], workers=2))


@pytest.mark.parametrize("address", ["inproc://x", "localhost", "tcp://", "tcp://host:port", "http://h:1"])
def test_scheduler_address_is_checked(tmp_path, capsys, address):
    spec = tmp_path / "s.toml"
    spec.write_text(SWEEP)
    one_error(capsys, main(["sweep", str(spec), "--scheduler", address, "-o", str(tmp_path / "o")]), "scheduler")


def test_scheduler_help_says_it_must_be_trusted(capsys):
    main(["sweep", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "trust" in text and "pickle" in text


def _die_on_dask(shared, arg):
    if arg == 1:
        os._exit(3)
    return arg


@pytest.mark.slow
def test_a_dying_dask_worker_is_one_clear_error_and_keeps_the_finished():
    distributed = pytest.importorskip("dask.distributed")
    import dask

    with dask.config.set({"distributed.scheduler.allowed-failures": 0}), \
            distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                                     dashboard_address=None) as cluster, distributed.Client(cluster) as client:
        got = []
        # the dying job's worker takes the other job with it, or not: either is one clear error
        dead = r"^scheduler: job-[01] did not finish on Dask \((KilledWorker|FutureCancelledError)"
        with pytest.raises(pool.PoolError, match=dead):
            for name, res in pool.run_all(_die_on_dask, None, [("job-0", 0), ("job-1", 1)], client=client):
                got.append(name)
    assert got in ([], ["job-0"])


def test_a_failed_sensitivity_run_keeps_the_cases(small_toml, tmp_path, capsys, monkeypatch):
    """The sensitivity's runs share the cases' pool: one failing loses neither the cases' results nor a traceback-free error."""
    import flexdamp.study.sensitivity as sensitivity

    def broken(*a, **k):
        raise ValueError("sensitivity run broke")

    monkeypatch.setattr(sensitivity, "run_case", broken)  # inherited by the forked workers
    out = tmp_path / "st"
    rc = main(["study", "-s", str(small_toml), "-o", str(out), "-q", "--no-figures", "--controllers", "lqr", "-j", "2"])
    assert rc != 0
    assert "sensitivity run broke" in capsys.readouterr().err
    assert len(pd.read_csv(out / "table1.csv")) > 0  # the cases were written
    assert not (out / "sensitivity.csv").exists()


@pytest.mark.parametrize("flag", ["--t-final", "--t-max"])
def test_export_script_span_under_either_time_limit_name(tmp_path, capsys, flag):
    # the time limit has one name across commands (--t-max) and export keeps its own (--t-final)
    out = tmp_path / "minimast_pm.m"
    assert main(["export", "-a", "proof_mass", "-i", "mode1", flag, "0.25", "--out", str(out)]) == 0
    text = capsys.readouterr()
    assert "simulates mode1 to 0.25 s" in text.out and "shadows" not in text.err
    assert "0.25" in out.read_text()


def test_export_script_named_like_an_octave_function_is_warned_of(tmp_path, capsys):
    # `octave-cli run.m` warns that run.m shadows a core library function (eig.m would break the script)
    assert main(["export", "-a", "proof_mass", "-i", "mode1", "--t-final", "0.05", "--out", str(tmp_path / "run.m")]) == 0
    err = capsys.readouterr().err
    assert "warning: out: run.m shadows Octave's function run" in " ".join(err.split())
    assert (tmp_path / "run.m").exists()


def test_late_bad_input_leaves_no_empty_folder(tmp_path, capsys):
    # the initial condition is checked after the output folder (it needs the model): the folders
    # the check created go again, a folder that was there stays
    out = tmp_path / "new" / "deeper"
    one_error(capsys, main(["simulate", "-a", "proof_mass", "-i", "mode9", "-o", str(out)]), "initial")
    assert not (tmp_path / "new").exists()
    kept = tmp_path / "kept"
    kept.mkdir()
    one_error(capsys, main(["simulate", "-a", "proof_mass", "-i", "mode9", "-o", str(kept)]), "initial")
    assert kept.is_dir()


def test_tidy_on_failure_keeps_what_holds_anything_and_every_folder_on_success(tmp_path):
    with pytest.raises(RuntimeError), outputs.tidy_on_failure():
        outputs.check_out_dir(tmp_path / "a")
        outputs.check_out_dir(tmp_path / "a" / "b" / "c")  # inside one this block created
        outputs.check_out_dir(tmp_path / "d")
        outputs.write_text(tmp_path / "d" / "result.csv", "x\n")  # a result: kept, with its folder
        raise RuntimeError("stopped")
    assert not (tmp_path / "a").exists()
    assert (tmp_path / "d" / "result.csv").read_text() == "x\n"
    with outputs.tidy_on_failure():
        outputs.check_out_dir(tmp_path / "e" / "f")
    assert (tmp_path / "e" / "f").is_dir()
    outputs.check_out_dir(tmp_path / "g")  # outside a block: nothing is tracked, nothing removed
    assert (tmp_path / "g").is_dir()


def test_tidy_judges_a_folder_by_where_it_is_not_how_it_is_written(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "keepme").mkdir()
    # 'ghost/../keepme' makes 'ghost' (the path passes through it) and is 'keepme', which was there
    one_error(capsys, main(["simulate", "-a", "proof_mass", "-i", "mode9", "-o", "ghost/../keepme"]), "initial")
    assert (tmp_path / "keepme").is_dir() and not (tmp_path / "ghost").exists()
    # a name too long: one line on the field, and the folder made before it failed goes again
    one_error(capsys, main(["simulate", "-a", "proof_mass", "-o", "newdir/" + "x" * 300]), "out")
    assert not (tmp_path / "newdir").exists()


def test_the_parquet_hint_is_a_note_on_stderr_with_its_brackets(swept, capsys, monkeypatch, tmp_path):
    # sweep and place say the same, in the same place: a note, not a result
    def no_pyarrow(self, *args, **kwargs):  # what pandas raises without it (pandas itself still imports)
        raise ImportError("Unable to find a usable engine; tried using: 'pyarrow'")

    monkeypatch.setattr(pd.DataFrame, "to_parquet", no_pyarrow)
    spec, out, _ = swept
    capsys.readouterr()
    assert main(["sweep", str(spec), "-o", str(out), "-q"]) == 0
    o, err = capsys.readouterr()
    assert "pyarrow" not in o and "pip install 'flexdamp[parquet]'" in err
    assert main(["place", "-a", "proof_mass", "-e", "4", "-q", "-o", str(tmp_path / "pl")]) == 0
    o, err = capsys.readouterr()
    assert "pyarrow" not in o and "pip install 'flexdamp[parquet]'" in err
