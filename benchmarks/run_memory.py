"""One saturated run for the memory measurement (run in a fresh process by ``run.py``)."""

from __future__ import annotations

import json
import time
import tracemalloc

from flexdamp.actuators import DCMotor, ProofMass
from flexdamp.control import lqr
from flexdamp.plant import assemble, reduce_modes
from flexdamp.simulate import modal_initial_state, simulate
from flexdamp.structure import Beam


def run(n_elements: int, t_max: float, reduce_to: int | None) -> str:
    """Peak memory (MB) of a run of ``t_max`` s, recording the series (``t_record = t_max``)."""
    nodes = (n_elements // 2, round(0.75 * n_elements), n_elements)
    plant = assemble(Beam(20.16, 1.339e7, 34.3, n_elements), [ProofMass(k, DCMotor(0.4237, 0.4237, 2.3)) for k in nodes])
    x0 = modal_initial_state(plant, ",".join(str(k) for k in range(1, 9)))
    label = f"{plant.n_states} states"
    Q = 1e4
    if reduce_to:
        red = reduce_modes(plant, reduce_to)
        x0, Q, plant = red.reduce_state(x0), red.weight(1e4), red
        label += f", reduced to {plant.n_states}"
    design = lqr(plant.A, plant.B, Q, 1.0)
    simulate(plant, design, x0, t_max=1e-3)  # loads the compiled kernels, as imports do, before the count
    tracemalloc.start()
    t0 = time.perf_counter()
    res = simulate(plant, design, x0, t_max=t_max, t_record=t_max)
    seconds = time.perf_counter() - t0
    peak = tracemalloc.get_traced_memory()[1] / 2**20
    tracemalloc.stop()
    return json.dumps({
        "run": f"{label}, {t_max:g} s recorded", "seconds": round(seconds, 2), "samples": len(res.t),
        # (ru_maxrss is no use here: Linux keeps the parent's high-water mark across exec)
        "tracemalloc_peak_MB": round(peak, 1),
        "ended_by": res.ended_by,
        "store_MB": res.stats.store_MB,
        "rebuilt": float(res.stats.rebuilt),
    })
