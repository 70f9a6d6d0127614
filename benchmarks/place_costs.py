"""Where one placement's time goes in ``flexdamp place``: ``python benchmarks/place_costs.py [-e 20] [-n 30]``.

``place`` evaluates every candidate placement by the same steps (``PlacementProblem.evaluate``):
assemble the plant, design the LQR (the sorted real Schur form of the 2n-square Hamiltonian,
``control.design_fast``), the modal initial state, the exact unsaturated indices (one Lyapunov
solve, ``metrics.fast_indices``) and the closed-loop damping labels (one eigendecomposition and an
assignment, ``metrics.modal_damping``). Each step is timed alone (CPU seconds, BLAS on one thread,
the same placements, steps in alternation, minimum over ``--rounds``), beside the bare LAPACK calls
that bound it, so the floor of a whole search is visible: ``placements x (CARE + ...) / workers``.
"""

from __future__ import annotations

import argparse
import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")  # before numpy is imported

import dataclasses  # noqa: E402
import itertools  # noqa: E402
import math  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402
import scipy.linalg as sla  # noqa: E402

from flexdamp.control import ControlSettings, design_fast, get_controller  # noqa: E402
from flexdamp.metrics import fast_indices, modal_damping  # noqa: E402
from flexdamp.plant import assemble  # noqa: E402
from flexdamp.plant.initial import modal_initial_state  # noqa: E402
from flexdamp.scenario import load_scenario  # noqa: E402
from flexdamp.structure import Beam  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("-e", "--elements", type=int, default=20, help="beam elements (the README example: 20)")
    ap.add_argument("-a", "--actuator", default="proof_mass")
    ap.add_argument("-n", "--placements", type=int, default=30, help="placements timed per round")
    ap.add_argument("--rounds", type=int, default=3)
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
        "indices (fast_indices)": lambda i: fast_indices(plants[i], designs[i].K, x0s[i], 1e4 * np.eye(n), np.eye(m)),
        "damping labels (modal_damping)": lambda i: modal_damping(plants[i], designs[i].K, open_loop=False),
        "  LAPACK: sorted Schur, 2n": lambda i: sla.schur(hams[i], output="real", sort="lhp"),
        "  LAPACK: eig, 2n": lambda i: np.linalg.eig(hams[i]),
        "  LAPACK: eig, n": lambda i: np.linalg.eig(acls[i]),
    }
    for f in steps.values():
        f(0)  # first calls import and warm up
    best = {k: math.inf for k in steps}
    for _ in range(a.rounds):
        for name, f in steps.items():
            t0 = time.process_time()
            for i in range(len(picks)):
                f(i)
            best[name] = min(best[name], (time.process_time() - t0) / len(picks))
    total = sum(v for k, v in best.items() if not k.startswith(" "))
    print(f"{a.actuator} x{count} on a {a.elements}-element beam: {n} states, {len(combos)} placements; "
          f"CPU ms per placement (min of {a.rounds} rounds of {len(picks)})")
    for name, v in best.items():
        share = "" if name.startswith(" ") else f"  {100 * v / total:4.1f} %"
        print(f"{name:34s} {1e3 * v:7.2f}{share}")
    print(f"{'sum of the steps':34s} {1e3 * total:7.2f}   -> the whole search >= {len(combos) * total / 2:.1f} s "
          f"on 2 workers")


if __name__ == "__main__":
    main()
