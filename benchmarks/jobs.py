"""Whole-process times of the main jobs, as a user runs them: ``python benchmarks/jobs.py [-n RUNS] [JOB ...]``.

Each job is run ``RUNS`` times (a fresh ``python -m flexdamp`` process each time, jobs in
alternation, so load drifts hit every job alike); min / median / max wall seconds and the
machine's load average go to ``benchmarks/JOBS.md``, with the machine's speed on the placement
search's kernel (a 172-square real Schur form, one thread): times taken on two machines compare
only through it.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

JOBS = {
    "--help": ["--help"],
    "params": ["params"],
    "modes": ["modes"],
    "modes -o (PNGs)": ["modes", "-o", "{tmp}/modes"],
    "compare": ["compare", "-q", "-o", "{tmp}/compare"],
    "place (README)": ["place", "-a", "proof_mass", "-k", "3", "-e", "20", "-j", "2", "-q", "-o", "{tmp}/place"],
    "study": ["study", "-q", "-o", "{tmp}/study"],
}


def schur_reference(runs: int = 30) -> float:
    """Median milliseconds of SciPy's real Schur form of a fixed 172-square matrix, one BLAS thread."""
    import numpy as np
    import scipy.linalg as sla
    from threadpoolctl import threadpool_limits

    a = np.random.default_rng(0).standard_normal((172, 172))
    ts = []
    with threadpool_limits(1):
        for _ in range(runs):
            t0 = time.perf_counter()
            sla.schur(a, sort="lhp")
            ts.append(time.perf_counter() - t0)
    return 1e3 * statistics.median(ts)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("-n", "--runs", type=int, default=3)
    ap.add_argument("jobs", nargs="*", default=list(JOBS))
    ap.add_argument("--out", type=Path, default=Path(__file__).with_name("JOBS.md"))
    a = ap.parse_args(argv)
    env = dict(os.environ, PYTHONPATH=str(Path(__file__).resolve().parents[1] / "src"))
    times: dict[str, list[float]] = {j: [] for j in a.jobs}
    loads = []
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(a.runs):
            for job in a.jobs:
                cmd = [sys.executable, "-m", "flexdamp", *[s.format(tmp=tmp) for s in JOBS[job]]]
                loads.append(os.getloadavg()[0])
                t0 = time.perf_counter()
                done = subprocess.run(cmd, env=env, capture_output=True, text=True)
                times[job].append(time.perf_counter() - t0)
                if done.returncode != 0:
                    print(f"{job}: exit {done.returncode}: {done.stderr.strip()[-300:]}", file=sys.stderr)
                    return 1
                print(f"{job}: {times[job][-1]:.2f} s", flush=True)
    ref = schur_reference()
    lines = ["# Whole-process times of the main jobs", "",
             f"`python benchmarks/jobs.py -n {a.runs}` on {os.cpu_count()} cores; load average (1 min) "
             f"during the runs {min(loads):.1f}-{max(loads):.1f}; this machine's sorted real Schur form of a "
             f"172-square matrix (one thread, the placement search's kernel): {ref:.2f} ms.", "",
             "| job | command | min (s) | median (s) | max (s) |", "|---|---|---|---|---|"]
    for job, ts in times.items():
        lines.append(f"| {job} | `flexdamp {' '.join(JOBS[job]).replace('{tmp}/', '')}` | {min(ts):.2f} | "
                     f"{statistics.median(ts):.2f} | {max(ts):.2f} |")
    a.out.write_text("\n".join(lines) + "\n", encoding="utf-8")
    print(f"wrote {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
