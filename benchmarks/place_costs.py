"""Where one placement's time goes in ``flexdamp place``: ``python benchmarks/place_costs.py [-e 20] [-n 30] [--baseline SRC]``.

``place`` evaluates every candidate placement by the same steps (``PlacementProblem.evaluate``):
assemble the plant, design the LQR (the sorted real Schur form of the 2n-square Hamiltonian, then
one real Schur form of the balanced closed loop for its eigenvalues, ``control.design_fast``), the
modal initial state, the exact unsaturated indices (a triangular Lyapunov solve on that same Schur
form, ``metrics.fast_indices``) and the closed-loop damping labels (eigenvectors by back
substitution in that Schur form and an assignment, ``metrics.closed_loop_zeta``). Each step is timed
alone (CPU seconds, BLAS on one thread, the same placements, steps in alternation, minimum over
``--rounds``), beside the bare LAPACK calls that bound it, so the floor of a whole search is
visible: ``placements x (CARE + ...) / workers``.

``--baseline SRC`` (e.g. ``/work/main/src``, another checkout's ``src``) also times that
checkout's whole ``PlacementProblem.evaluate`` in this process, in alternation with this one's,
and compares their rows (the largest relative difference of every index).
"""

from __future__ import annotations

import argparse
import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")  # before numpy is imported

import dataclasses  # noqa: E402
import importlib  # noqa: E402
import itertools  # noqa: E402
import math  # noqa: E402
import shutil  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
import scipy.linalg as sla  # noqa: E402

from flexdamp.control import ControlSettings, design_fast, get_controller  # noqa: E402
from flexdamp.metrics import closed_loop_zeta, fast_indices  # noqa: E402
from flexdamp.plant import assemble  # noqa: E402
from flexdamp.plant.initial import modal_initial_state  # noqa: E402
from flexdamp.scenario import load_scenario  # noqa: E402
from flexdamp.structure import Beam  # noqa: E402


def _problem(pkg, elements: int, actuator: str, count: int):
    """``pkg.explore.placement.PlacementProblem`` of the README example, built by ``pkg`` (a flexdamp package)."""
    placement = importlib.import_module(f"{pkg}.explore.placement")
    scenario = importlib.import_module(f"{pkg}.scenario")
    sc = scenario.load_scenario(None, {"study": {"cases": []}, "beam": {"n_elements": elements}})
    build = scenario.ScenarioBuilder(sc)
    factory = placement.ActuatorFactory(actuator, build.motor(), tuple(sorted(sc.actuator_values(actuator).items())))
    c = sc.control
    return placement.PlacementProblem(build.beam(), factory, count, tuple(range(1, elements + 1)), initial="all",
                                      Q=c.Q.value, R=c.R.value, boundary=build.boundary,
                                      energy=sc.initial_energy("all"))


def _baseline(src: Path, tmp: Path) -> str:
    """Import the flexdamp package under ``src`` as ``flexdamp_baseline`` (its imports are all relative)."""
    shutil.copytree(src / "flexdamp", tmp / "flexdamp_baseline")
    sys.path.insert(0, str(tmp))
    importlib.import_module("flexdamp_baseline")
    return "flexdamp_baseline"


def _timed(steps: dict, n: int, rounds: int) -> dict[str, float]:
    for f in steps.values():
        f(0)  # first calls import and warm up
    best = {k: math.inf for k in steps}
    for _ in range(rounds):
        for name, f in steps.items():
            t0 = time.process_time()
            for i in range(n):
                f(i)
            best[name] = min(best[name], (time.process_time() - t0) / n)
    return best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("-e", "--elements", type=int, default=20, help="beam elements (the README example: 20)")
    ap.add_argument("-a", "--actuator", default="proof_mass")
    ap.add_argument("-n", "--placements", type=int, default=30, help="placements timed per round")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--baseline", type=Path, default=None,
                    help="another checkout's src directory, timed and compared beside this one")
    a = ap.parse_args()
    sc = load_scenario()
    b = sc.beam()
    beam = Beam(b.length, b.EI, b.mass_per_length, a.elements)
    unit = sc.actuators(a.actuator, None)[0]
    count = len(sc.actuators(a.actuator, None))
    combos = list(itertools.combinations(range(1, a.elements + 1), count))
    picks = [combos[i] for i in np.linspace(0, len(combos) - 1, a.placements).astype(int)]
    ctrl, settings = get_controller("lqr"), ControlSettings(1e4, 1.0, 0.5, 1.0)
    plants = [assemble(beam, [dataclasses.replace(unit, node=k) for k in nd]) for nd in picks]
    n, m = plants[0].n_states, plants[0].n_motors
    designs = [ctrl.design(p, settings, solver=design_fast) for p in plants]
    x0s = [modal_initial_state(p, "all") for p in plants]
    hams = []
    for p in plants:
        H = np.block([[p.A, -p.B @ p.B.T], [-1e4 * np.eye(n), -p.A.T]])
        hams.append(sla.matrix_balance(H, permute=False, separate=True)[0])
    acls = [p.A - p.B @ d.K for p, d in zip(plants, designs)]
    steps = {
        "assemble": lambda i: assemble(beam, [dataclasses.replace(unit, node=k) for k in picks[i]]),
        "LQR design (design_fast)": lambda i: ctrl.design(plants[i], settings, solver=design_fast),
        "modal initial state": lambda i: modal_initial_state(plants[i], "all"),
        "indices (fast_indices)": lambda i: fast_indices(plants[i], designs[i].K, x0s[i], 1e4 * np.eye(n), np.eye(m),
                                                         schur=designs[i].closed_loop_schur),
        "damping labels (closed_loop_zeta)": lambda i: closed_loop_zeta(plants[i], designs[i].K,
                                                                        schur=designs[i].closed_loop_schur),
        "  LAPACK: sorted Schur, 2n": lambda i: sla.schur(hams[i], output="real", sort="lhp"),
        "  LAPACK: Schur, n": lambda i: sla.schur(acls[i], output="real"),
        "  LAPACK: eig, n": lambda i: np.linalg.eig(acls[i]),
        "  without the shared Schur: indices": lambda i: fast_indices(plants[i], designs[i].K, x0s[i],
                                                                       1e4 * np.eye(n), np.eye(m)),
        "  without the shared Schur: labels": lambda i: closed_loop_zeta(plants[i], designs[i].K),
    }
    best = _timed(steps, len(picks), a.rounds)
    total = sum(v for k, v in best.items() if not k.startswith(" "))
    print(f"{a.actuator} x{count} on a {a.elements}-element beam: {n} states, {len(combos)} placements; "
          f"CPU ms per placement (min of {a.rounds} rounds of {len(picks)})")
    for name, v in best.items():
        share = "" if name.startswith(" ") else f"  {100 * v / total:4.1f} %"
        print(f"{name:38s} {1e3 * v:7.2f}{share}")
    print(f"{'sum of the steps':38s} {1e3 * total:7.2f}   -> the whole search >= {len(combos) * total / 2:.1f} s "
          f"on 2 workers (the sorted 2n Schur alone: {len(combos) * best['  LAPACK: sorted Schur, 2n'] / 2:.1f} s)")
    if a.baseline is not None:
        with tempfile.TemporaryDirectory() as tmp:
            problems = {"this checkout": _problem("flexdamp", a.elements, a.actuator, count),
                        f"baseline {a.baseline}": _problem(_baseline(a.baseline.resolve(), Path(tmp)), a.elements,
                                                           a.actuator, count)}
            evals = {name: (lambda i, p=p: p.evaluate(picks[i])) for name, p in problems.items()}
            whole = _timed(evals, len(picks), a.rounds)
            rows = {name: [p.evaluate(nd) for nd in picks] for name, p in problems.items()}
        (mine, base) = whole.values()
        print(f"\nwhole PlacementProblem.evaluate, CPU ms per placement (min of {a.rounds} rounds, alternating):")
        for name, v in whole.items():
            print(f"  {name:50s} {1e3 * v:7.2f}")
        print(f"  ratio baseline / this checkout: {base / mine:.2f}")
        new, old = rows.values()
        keys = [k for k, v in new[0].items() if isinstance(v, float) and k != "seconds"]
        worst = {k: max(abs(x[k] - y[k]) / max(abs(y[k]), 1e-300) for x, y in zip(new, old)) for k in keys}
        print("  largest relative difference of the rows: " + ", ".join(f"{k} {v:.1e}" for k, v in worst.items()))


if __name__ == "__main__":
    main()
