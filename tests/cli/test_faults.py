"""Fault tests (issue 14): killed sweeps leave no process behind and resume exactly; damaged
state is reported and recomputed; concurrent sweeps are locked out; a full disk loses nothing."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

import flexdamp
from flexdamp.cli import main

SRC = str(Path(flexdamp.__file__).resolve().parents[1])
# six cases of a few tenths of a second each: long enough to kill the sweep in the middle
SPEC = ('[defaults]\nactuator = "proof_mass"\nnodes = [1, 2]\n"beam.n_elements" = 2\ninitial = "all"\n'
        '"simulation.t_max" = 3.0\n[grid]\n"motor.R_a" = [1.0, 1.5, 2.0, 2.5, 3.0, 3.5]\n')
VOLATILE = ["case_seconds", "host", "wall_time"]


def _env():
    env = dict(os.environ, PYTHONPATH=SRC + os.pathsep + os.environ.get("PYTHONPATH", ""))
    env.pop("FLEXDAMP_DEBUG", None)
    return env


def processes_mentioning(text: str) -> list[int]:
    """Live (not zombie) processes whose command line contains ``text`` (from /proc: no psutil)."""
    found = []
    for d in Path("/proc").iterdir():
        if not d.name.isdigit():
            continue
        try:
            cmd = (d / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
            state = (d / "stat").read_text().rsplit(")", 1)[1].split()[0]
        except OSError:
            continue
        if text in cmd and state != "Z":
            found.append(int(d.name))
    return found


def children(pid: int) -> list[int]:
    out = []
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                if int((d / "stat").read_text().rsplit(")", 1)[1].split()[1]) == pid:
                    out.append(int(d.name))
            except (OSError, IndexError, ValueError):
                pass
    return out


def _rows(folder: Path) -> pd.DataFrame:
    df = pd.read_csv(folder / "results.csv")
    return df.drop(columns=[c for c in VOLATILE if c in df]).sort_values("case_id").reset_index(drop=True)


def _wait(cond, timeout: float, step: float = 0.05) -> bool:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if cond():
            return True
        time.sleep(step)
    return cond()


def _stop_midway(args: list[str], sig: int, midway) -> tuple[subprocess.Popen, list[int], bytes]:
    """Run ``flexdamp args`` on 2 processes, send ``sig`` once its workers run and ``midway()`` holds;
    the process, its workers and its stderr (``communicate`` returns: no orphan holds the pipes open)."""
    p = subprocess.Popen([sys.executable, "-m", "flexdamp", *args, "-j", "2", "-q"],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=_env())
    try:
        assert _wait(lambda: len(children(p.pid)) >= 2, 60), "no workers started"
        workers = children(p.pid)
        assert _wait(lambda: midway() or p.poll() is not None, 120)
        assert p.poll() is None, "the command ended before it could be stopped"
        p.send_signal(sig)
        _, err = p.communicate(timeout=30)
    finally:
        if p.poll() is None:
            p.kill()
    return p, workers, err


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The spec and an uninterrupted run of it."""
    root = tmp_path_factory.mktemp("ref")
    spec = root / "kill.toml"
    spec.write_text(SPEC)
    assert main(["sweep", str(spec), "-o", str(root / "ref"), "-q"]) == 0
    return spec, _rows(root / "ref")


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs /proc")
@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGTERM], ids=["SIGKILL", "SIGTERM"])
def test_killed_sweep_leaves_no_worker_and_resumes_exactly(tmp_path, reference, sig):
    spec, ref = reference
    out = tmp_path / f"killed-{sig.name}"
    # kill in the middle: after the first case, before the last
    p, workers, err = _stop_midway(["sweep", str(spec), "-o", str(out)], sig,
                                   lambda: any((out / "parts").glob("*.json")))
    assert _wait(lambda: not processes_mentioning(str(out)), 10), processes_mentioning(str(out))
    assert not [w for w in workers if Path(f"/proc/{w}").exists() and processes_mentioning(str(out))]
    if sig == signal.SIGTERM:
        assert p.returncode == 143 and err.decode().strip() == "error: terminated"
    done = len(list((out / "parts").glob("*.json")))
    assert 1 <= done < len(ref)
    assert main(["sweep", str(spec), "-o", str(out), "-q"]) == 0
    pd.testing.assert_frame_equal(_rows(out), ref)


def test_workers_die_with_their_parent():
    """The worker initializer's guard, without a pool: a process whose parent dies ends at once."""
    code = ("import os, sys, time\n"
            "from flexdamp.explore import pool\n"
            "pid = os.fork()\n"
            "if pid == 0:\n"
            "    pool._worker_init(os.getppid())\n"
            "    time.sleep(30)\n"
            "    os._exit(0)\n"
            "print(pid, flush=True)\n"
            "time.sleep(30)\n")
    p = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, env=_env())
    child = int(p.stdout.readline())
    time.sleep(0.3)
    p.kill()
    p.wait()
    gone = lambda: (not Path(f"/proc/{child}").exists()  # noqa: E731
                    or Path(f"/proc/{child}/stat").read_text().rsplit(")", 1)[1].split()[0] == "Z")
    assert _wait(gone, 5)


def test_ctrl_c_says_interrupted(monkeypatch, capsys, small_toml):
    """Item 8: typer turned KeyboardInterrupt into a silent exit 130."""
    import flexdamp.study as study_mod

    def interrupted(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr(study_mod, "run_case", interrupted)
    rc = main(["simulate", "-a", "proof_mass", "-s", str(small_toml)])
    err = capsys.readouterr().err
    assert rc == 130 and err.strip().splitlines() == ["error: interrupted"]


@pytest.mark.slow
def test_sigint_of_a_process_says_interrupted(tmp_path):
    out = tmp_path / "sw"
    spec = tmp_path / "s.toml"
    spec.write_text(SPEC)
    p = subprocess.Popen([sys.executable, "-m", "flexdamp", "sweep", str(spec), "-j", "2", "-q", "-o", str(out)],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=_env())
    assert _wait(lambda: len(children(p.pid)) >= 2, 60)
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=30)
    assert (p.returncode, err.decode().strip()) == (130, "error: interrupted")
    assert _wait(lambda: not processes_mentioning(str(out)), 10)


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs /proc")
@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGTERM], ids=["SIGKILL", "SIGTERM"])
def test_stopped_compare_leaves_no_worker_and_says_one_line(tmp_path, sig):
    # compare and study run on study.parallel's pool: its workers die with the command, quietly
    sc = tmp_path / "slow.toml"
    sc.write_text('[motor]\nV_max = { value = 5.0, unit = "V", source = "assumed" }\n')  # saturates for long
    out = tmp_path / "stopped"
    start = time.monotonic()
    p, workers, err = _stop_midway(["compare", "-s", str(sc), "-o", str(out)], sig,
                                   lambda: time.monotonic() - start > 1.0)  # inside the runs
    gone = lambda w: (not Path(f"/proc/{w}").exists()  # noqa: E731
                      or Path(f"/proc/{w}/stat").read_text().rsplit(")", 1)[1].split()[0] == "Z")
    assert _wait(lambda: all(gone(w) for w in workers), 10), [w for w in workers if not gone(w)]
    if sig == signal.SIGTERM:
        assert p.returncode == 143 and err.decode().strip() == "error: terminated", err.decode()[-500:]
