"""flexdamp against what a user would otherwise write: ``python benchmarks/run.py [--quick]``.

Every workload runs flexdamp and its baselines in this one process, alternating,
``--reps`` times; the median wall time per call is reported (a call under 0.5 s
is repeated until one repetition lasts 0.5 s, as ``timeit`` does). Baselines integrate the
same matrices with the index integrands as extra (quadrature) states. A baseline
too slow for the whole decay runs a shorter span ``T`` (stated in the table); it
is then compared with flexdamp run on the same span, and the exact Lyapunov tail
from its final state is added when that state provably cannot saturate again
(otherwise both are truncated at ``T``). Nothing is extrapolated.

Writes ``benchmarks/results.json`` and ``benchmarks/RESULTS.md``; then (``--jobs N``, default 3,
0 to skip) the main jobs as whole processes, N runs each (``benchmarks/jobs.py``: ``JOBS.md``).
"""

from __future__ import annotations

import argparse
import os
import sys

_ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
_ap.add_argument("--quick", action="store_true", help="short spans, fewer repetitions")
_ap.add_argument("--reps", type=int, default=None, help="repetitions per timing (default 3, quick 2)")
_ap.add_argument("--jobs", type=int, default=3, help="runs of each main job as a whole process (benchmarks/jobs.py; 0: none)")
_ap.add_argument("--blas-threads", default="1", help="BLAS threads for both sides (default 1; 'default' to leave alone)")
ARGS = _ap.parse_args()
if ARGS.blas_threads != "default":  # before numpy is imported
    for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ[var] = ARGS.blas_threads

import json  # noqa: E402
import math  # noqa: E402
import platform  # noqa: E402
import statistics  # noqa: E402
import subprocess  # noqa: E402
import time  # noqa: E402
import warnings  # noqa: E402
from contextlib import contextmanager  # noqa: E402
from pathlib import Path  # noqa: E402

import control as ct  # noqa: E402
import numpy as np  # noqa: E402
import scipy  # noqa: E402
import scipy.linalg as sla  # noqa: E402
from scipy.integrate import solve_ivp  # noqa: E402

from flexdamp.actuators import DCMotor, ProofMass  # noqa: E402
from flexdamp.control import lqr  # noqa: E402
from flexdamp.metrics import closed_loop_gramians  # noqa: E402
from flexdamp.metrics import lyapunov_indices  # noqa: E402
from flexdamp.explore.reduction import index_changes  # noqa: E402
from flexdamp.plant import assemble, reduce_modes  # noqa: E402
from flexdamp.simulate import ClosedLoop, modal_initial_state, simulate  # noqa: E402
from flexdamp.structure import Beam  # noqa: E402
from flexdamp.study import load_scenario  # noqa: E402

HERE = Path(__file__).resolve().parent
REPS = ARGS.reps or (2 if ARGS.quick else 3)
MOTOR = DCMotor(0.4237, 0.4237, 2.3)
INDEX = ("J", "J_P", "J_D")


# ---- plants ------------------------------------------------------------------
def beam_with_proof_masses(n_elements: int, motor: DCMotor = MOTOR):
    nodes = (n_elements // 2, round(0.75 * n_elements), n_elements)
    return assemble(Beam(20.16, 1.339e7, 34.3, n_elements), [ProofMass(k, motor) for k in nodes])


def study_plants(R_a: float = MOTOR.R_a):
    """The four study plants of the default scenario, with armature resistance ``R_a`` (Ohm)."""
    sc = load_scenario(None, {"motor": {"R_a": R_a}})
    return {c.actuator.replace("_", " "): assemble(sc.beam(), sc.actuators(c.actuator, c.nodes)) for c in sc.cases()}


def eight_modes(plant):
    return modal_initial_state(plant, ",".join(str(k) for k in range(1, 9)))


@contextmanager
def numpy_only():
    """flexdamp with its optional compiled kernels (numba) off: the NumPy routines they replace."""
    from flexdamp.simulate.exact import kernels

    with kernels.numpy_only():
        yield


def kernels_label() -> str:
    from flexdamp.simulate.exact import kernels

    if not kernels.ENABLED:
        return "off (numba not installed)"
    import numba

    return f"numba {numba.__version__}"


# ---- timing ------------------------------------------------------------------
def alternate(fns: dict, reps: int = REPS, least: float = 0.5) -> tuple[dict, dict]:
    """Run each callable ``reps`` times, alternating; median seconds per call and last result
    of each. A call shorter than ``least`` seconds is repeated until the repetition lasts that
    long (as ``timeit`` does), so sub-second timings are not one noisy sample."""
    times = {k: [] for k in fns}
    out = {}
    for _ in range(reps):
        for k, f in fns.items():
            t0 = time.perf_counter()
            out[k] = f()
            calls, dt = 1, time.perf_counter() - t0
            while dt < least:
                out[k] = f()
                calls, dt = calls + 1, time.perf_counter() - t0
            times[k].append(dt / calls)
    return {k: statistics.median(v) for k, v in times.items()}, out


# ---- the indices of a trajectory (baselines) ----------------------------------
class Integrand:
    """Right-hand side of ``[x; J; J_P; J_D]`` for ``x' = A x + B clip(-K x)``."""

    def __init__(self, plant, K, Q, R):
        self.A, self.B, self.K, self.Q, self.R = plant.A, plant.B, K, Q, R
        self.vmax = plant.V_max
        self.S = plant.motor_speed_matrix
        self.KB, self.Ra = plant.K_B, plant.R_a
        self.WE = plant.energy_matrix
        self.n = plant.n_states

    def __call__(self, t, y):
        x = y[: self.n]
        V = np.clip(-self.K @ x, -self.vmax, self.vmax)
        i = (V - self.KB * (self.S @ x)) / self.Ra
        q = [0.5 * (x @ self.Q @ x + V @ self.R @ V), V @ i, x @ self.WE @ x]
        return np.concatenate([self.A @ x + self.B @ V, q])

    def jac(self, t, y):
        x = y[: self.n]
        cmd = -self.K @ x
        lin = (np.abs(cmd) <= self.vmax).astype(float)
        dV = -(lin[:, None] * self.K)
        V = np.clip(cmd, -self.vmax, self.vmax)
        i = (V - self.KB * (self.S @ x)) / self.Ra
        di = (dV - self.KB[:, None] * self.S) / self.Ra[:, None]
        J = np.zeros((y.size, y.size))
        J[: self.n, : self.n] = self.A + self.B @ dV
        J[self.n, : self.n] = x @ self.Q + V @ self.R @ dV
        J[self.n + 1, : self.n] = i @ dV + V @ di
        J[self.n + 2, : self.n] = 2 * self.WE @ x
        return J


def finish_baseline(loop: ClosedLoop, x_end, sums, T, ok=True):
    """Baseline indices over ``[0, T]``, plus the exact tail if ``x(T)`` can no longer saturate."""
    if not ok or not np.all(np.isfinite(sums)):
        return {"J": np.nan, "J_P": np.nan, "J_D": np.nan, "span": T, "tail": False}
    vals = dict(zip(INDEX, map(float, sums)))
    tail = bool(loop.in_invariant_set(x_end))
    if tail:
        rest = loop.tail(x_end)
        for k in INDEX:
            vals[k] += rest[k]
    return {**vals, "span": T, "tail": tail}


def run_control(plant, K, Q, R, x0, T, method=None):
    """python-control: the saturated loop as an ``nlsys`` with ``np.clip``, ``input_output_response``."""
    f = Integrand(plant, K, Q, R)
    n = plant.n_states
    sys_ = ct.nlsys(lambda t, x, u, params: f(t, x), None, inputs=0, states=n + 3, outputs=n + 3, name="loop")
    kw = {} if method is None else {"solve_ivp_method": method}
    y0 = np.concatenate([x0, np.zeros(3)])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            resp = ct.input_output_response(sys_, T=np.array([0.0, T]), U=0, X0=y0, **kw)
            y = resp.states[:, -1]
            ok = bool(resp.success) if hasattr(resp, "success") else True
        except Exception:  # noqa: BLE001 - a failed baseline is a result
            return {"J": np.nan, "J_P": np.nan, "J_D": np.nan, "span": T, "tail": False}
    return finish_baseline(ClosedLoop(plant, K, Q, R, S=None), y[:n], y[n:], T, ok)


def run_radau(plant, K, Q, R, x0, T, rtol=1e-8):
    """SciPy: ``solve_ivp(method="Radau")`` with the analytic Jacobian."""
    f = Integrand(plant, K, Q, R)
    n = plant.n_states
    y0 = np.concatenate([x0, np.zeros(3)])
    scale = np.concatenate([np.maximum(np.abs(x0), 1e-3 * np.abs(x0).max()), np.ones(3)])
    sol = solve_ivp(f, (0.0, T), y0, method="Radau", jac=f.jac, rtol=rtol, atol=rtol * scale, t_eval=[T])
    y = sol.y[:, -1]
    return finish_baseline(ClosedLoop(plant, K, Q, R), y[:n], y[n:], T, sol.success)


def fd_indices(res):
    i = res.indices
    return {"J": i.J, "J_P": i.J_P_net, "J_D": i.J_D, "span": res.t_end, "tail": res.tail_added,
            "energy_audit": res.energy_audit}


def rel(a, b):
    if a is None or b is None or not (np.isfinite(a) and np.isfinite(b)):
        return float("nan")
    return abs(a - b) / max(abs(b), 1e-300)


# ---- workloads ---------------------------------------------------------------
def workload_1(rows, T):
    """The 16 study cases, indices only, saturation on: assemble + LQR + simulate."""

    def flexdamp_all():
        out = {}
        for name, plant in study_plants().items():
            d = lqr(plant.A, plant.B, 1e4, 1.0)
            for ic in ("1", "2", "3", "all"):
                out[(name, ic)] = fd_indices(simulate(plant, d, modal_initial_state(plant, ic), power_split=False))
        return out

    designs = {name: (p, lqr(p.A, p.B, 1e4, 1.0)) for name, p in study_plants().items()}

    def scipy_all():
        out = {}
        for name, (plant, _) in designs.items():
            S = sla.solve_continuous_are(plant.A, plant.B, 1e4 * np.eye(plant.n_states), np.eye(plant.n_motors))
            K = plant.B.T @ S
            for ic in ("1", "2", "3", "all"):
                x0 = modal_initial_state(plant, ic)
                out[(name, ic)] = run_radau(plant, K, 1e4 * np.eye(plant.n_states), np.eye(plant.n_motors), x0, T)
        return out

    def flexdamp_span():
        out = {}
        for name, (plant, d) in designs.items():
            for ic in ("1", "2", "3", "all"):
                out[(name, ic)] = fd_indices(simulate(plant, d, modal_initial_state(plant, ic), power_split=False, t_max=T))
        return out

    t, res = alternate({"flexdamp": flexdamp_all, "flexdamp_span": flexdamp_span, "scipy": scipy_all})
    worst = max(rel(res["scipy"][k]["J_D"], res["flexdamp_span"][k]["J_D"]) for k in res["scipy"])
    rows.append(dict(workload="1: 16 study cases (indices only)", states=22, flexdamp_s=t["flexdamp"],
                     flexdamp_span_s=t["flexdamp_span"], baseline="SciPy CARE + Radau(jac) rtol 1e-8", span=f"{T:g} s",
                     baseline_s=t["scipy"], ratio=t["scipy"] / t["flexdamp_span"],
                     agreement=f"max J_D rel diff {worst:.1e} (same span)"))
    return res["flexdamp"]


def workload_2_4(rows, acc_rows, plant, label, spans, full_run=True, whole=()):
    """One saturated run (modes 1-8, 20 J each), flexdamp vs python-control and SciPy; accuracy vs a reference.

    ``spans`` gives each baseline its span (s, a multiple of the 0.01 s output interval, so
    flexdamp ends exactly there too); flexdamp is timed on the same span, alternating. The
    baselines named in ``whole`` also run the whole decay: up to the output time at or after
    flexdamp's own stop (where no motor can saturate again), both adding the exact tail."""
    Q, R = 1e4 * np.eye(plant.n_states), np.eye(plant.n_motors)
    d = lqr(plant.A, plant.B, Q, R)
    x0 = eight_modes(plant)
    K_ct = np.asarray(ct.lqr(plant.A, plant.B, Q, R)[0])
    baselines = {
        "control RK45 (default)": lambda T: run_control(plant, K_ct, Q, R, x0, T),
        "control LSODA": lambda T: run_control(plant, K_ct, Q, R, x0, T, "LSODA"),
        "SciPy Radau(jac)": lambda T: run_radau(plant, d.K, Q, R, x0, T),
    }
    loop = ClosedLoop(plant, d.K, Q, R, S=d.S)
    from flexdamp.simulate.exact.switch import default_step

    reps = 1 if plant.n_states > 100 and not ARGS.quick else REPS
    simulate(plant, d, x0, power_split=False, t_max=0.01)  # warm-up: compiled kernels load on first use
    refs = {}
    for name, run in baselines.items():
        T = spans[name]
        t, res = alternate({"flexdamp": lambda: fd_indices(simulate(plant, d, x0, power_split=False, t_max=T)),
                            name: lambda: run(T)}, reps=reps)
        if T not in refs:  # reference: exact with a fixed switch-detection step 8x finer than the worst case
            refs[T] = fd_indices(simulate(plant, d, x0, options={"switch_step": default_step(loop, 0.01) / 8},
                                        power_split=False, t_max=T))
            acc_rows.append(dict(workload=f"4: accuracy, {label}", method="flexdamp", span=f"{T:g} s",
                                 **{k: res["flexdamp"][k] for k in INDEX},
                                 **{f"{k}_rel_err": rel(res["flexdamp"][k], refs[T][k]) for k in INDEX},
                                 energy_audit=res["flexdamp"]["energy_audit"]))
        ref = refs[T]
        span_note = f"{T:g} s" + (" + exact tail" if res[name]["tail"] else " (truncated)")
        rows.append(dict(workload=f"2: one saturated run, {label}", states=plant.n_states, flexdamp_s=t["flexdamp"],
                         baseline=name, span=span_note, baseline_s=t[name], ratio=t[name] / t["flexdamp"],
                         agreement=f"J_D rel diff to reference {rel(res[name]['J_D'], ref['J_D']):.1e} "
                                   f"(flexdamp {rel(res['flexdamp']['J_D'], ref['J_D']):.1e})"))
        acc_rows.append(dict(workload=f"4: accuracy, {label}", method=name, span=span_note,
                             **{k: res[name][k] for k in INDEX},
                             **{f"{k}_rel_err": rel(res[name][k], ref[k]) for k in INDEX}))
    T = min(spans.values())
    if plant.n_states <= 30 and kernels_label().startswith("numba"):  # the same run without the compiled kernels
        def plain():
            with numpy_only():
                return fd_indices(simulate(plant, d, x0, power_split=False, t_max=T))
        name = "control RK45 (default)"
        t, res = alternate({"flexdamp": plain, name: lambda: baselines[name](T)}, reps=reps)
        rows.append(dict(workload=f"2: one saturated run, {label}, flexdamp without numba", states=plant.n_states,
                         flexdamp_s=t["flexdamp"], baseline=name, span=f"{T:g} s", baseline_s=t[name],
                         ratio=t[name] / t["flexdamp"],
                         agreement=f"J_D rel diff to reference {rel(res['flexdamp']['J_D'], refs[T]['J_D']):.1e} "
                                   "(flexdamp's NumPy routines)"))
    if plant.n_states <= 30:  # the reference checked by a second method
        r2 = run_radau(plant, d.K, Q, R, x0, T, rtol=1e-11)
        acc_rows.append(dict(workload=f"4: accuracy, {label}", method="reference check: Radau rtol 1e-11",
                             span=f"{T:g} s", **{k: r2[k] for k in INDEX},
                             **{f"{k}_rel_err": rel(r2[k], refs[T][k]) for k in INDEX}))
    if full_run:  # the whole decay, indices to infinity (no baseline span limit on flexdamp)
        tf, rf = alternate({"full": lambda: fd_indices(simulate(plant, d, x0, power_split=False))}, reps=reps)
        rows.append(dict(workload=f"2: flexdamp whole run, {label}", states=plant.n_states, flexdamp_s=tf["full"],
                         baseline="-", span=f"to infinity (stopped at {rf['full']['span']:.3g} s + tail)",
                         baseline_s=float("nan"), ratio=float("nan"), agreement=f"J_D = {rf['full']['J_D']:.6g} J s"))
        T = math.ceil(rf["full"]["span"] / 0.01 - 1e-9) * 0.01
        for name in whole:
            t, res = alternate({"flexdamp": lambda: fd_indices(simulate(plant, d, x0, power_split=False, t_max=T)),
                                name: lambda: baselines[name](T)}, reps=1)
            ref = fd_indices(simulate(plant, d, x0, options={"switch_step": default_step(loop, 0.01) / 8},
                                      power_split=False, t_max=T))
            span_note = f"whole run: {T:g} s" + (" + exact tail" if res[name]["tail"] else " (truncated)")
            rows.append(dict(workload=f"2: one saturated run, {label}", states=plant.n_states, flexdamp_s=t["flexdamp"],
                             baseline=name, span=span_note, baseline_s=t[name], ratio=t[name] / t["flexdamp"],
                             agreement=f"J_D rel diff to reference {rel(res[name]['J_D'], ref['J_D']):.1e} "
                                       f"(flexdamp {rel(res['flexdamp']['J_D'], ref['J_D']):.1e})"))
            for who in ("flexdamp", name):
                acc_rows.append(dict(workload=f"4: accuracy, {label}", method=who, span=span_note,
                                     **{k: res[who][k] for k in INDEX},
                                     **{f"{k}_rel_err": rel(res[who][k], ref[k]) for k in INDEX},
                                     **({"energy_audit": res[who]["energy_audit"]} if who == "flexdamp" else {})))


def workload_3(rows, sizes):
    """LQR + exact (Lyapunov) indices: flexdamp vs python-control lqr + SciPy Lyapunov per index."""
    from flexdamp.metrics import quadratic_forms

    for ne in sizes:
        plant = beam_with_proof_masses(ne)
        n = plant.n_states
        Q, R = 1e4 * np.eye(n), np.eye(plant.n_motors)
        x0 = modal_initial_state(plant, 1)

        def flexdamp():
            d = lqr(plant.A, plant.B, Q, R)
            return d.residual, lyapunov_indices(plant, d.K, x0, d.Q, d.R)

        def control():
            K, S, _ = ct.lqr(plant.A, plant.B, Q, R)
            K = np.asarray(K)
            Acl = plant.A - plant.B @ K
            L = np.vstack([np.eye(n), -K])
            forms = quadratic_forms(plant, Q, R)
            out = {k: float(x0 @ sla.solve_continuous_lyapunov(Acl.T, -(L.T @ forms[k] @ L)) @ x0) for k in ("J", "J_P", "J_D")}
            return riccati_residual(plant.A, plant.B, Q, R, np.asarray(S)), out

        reps = 1 if n > 300 else REPS
        t, res = alternate({"flexdamp": flexdamp, "control": control}, reps=reps)
        resid, idx = res["flexdamp"]
        # the Lyapunov equations' residuals (J_D and J_R forms) on flexdamp's gain, untimed
        d = lqr(plant.A, plant.B, Q, R)
        Acl, L, forms = plant.A - plant.B @ d.K, np.vstack([np.eye(n), -d.K]), quadratic_forms(plant, Q, R)
        X = closed_loop_gramians(plant, d.K, Q, R)
        lyap = {}
        for k in ("J_D", "J_R"):
            M = L.T @ forms[k] @ L
            Y = sla.solve_continuous_lyapunov(Acl.T, -M)
            lyap[k] = [float(np.linalg.norm(Acl.T @ P + P @ Acl + M) / np.linalg.norm(M)) for P in (X[k], Y)]
        rows.append(dict(workload="3: LQR + Lyapunov indices", states=n, flexdamp_s=t["flexdamp"],
                         baseline="control.lqr + SciPy Lyapunov per index", span="-", baseline_s=t["control"],
                         ratio=t["control"] / t["flexdamp"],
                         agreement=f"Riccati residual {resid:.1e} (control {res['control'][0]:.1e}); "
                         f"Lyapunov residual J_D {lyap['J_D'][0]:.1e} (SciPy {lyap['J_D'][1]:.1e}), "
                         f"J_R {lyap['J_R'][0]:.1e} (SciPy {lyap['J_R'][1]:.1e}); "
                         f"J_D rel diff {rel(res['control'][1]['J_D'], idx['J_D']):.1e}"))


def riccati_residual(A, B, Q, R, S):
    K = np.linalg.solve(R, B.T @ S)
    terms = [A.T @ S, S @ A, S @ B @ K, Q]
    return float(np.linalg.norm(terms[0] + terms[1] - terms[2] + terms[3]) / max(np.linalg.norm(x) for x in terms))


def low_resistance():
    """The study's plants with R_a = 0.1 Ohm: flexdamp's lqr vs python-control's default lqr."""
    out = []
    for name, plant in study_plants(R_a=0.1).items():
        Q, R = 1e4 * np.eye(plant.n_states), np.eye(plant.n_motors)
        row = {"plant": name, "fastest pole (1/s)": float(np.abs(np.linalg.eigvals(plant.A)).max())}
        try:
            d = lqr(plant.A, plant.B, Q, R)
            row["flexdamp"] = f"residual {d.residual:.1e}, margin {d.stability_margin:.3g} 1/s"
        except Exception as exc:  # noqa: BLE001
            row["flexdamp"] = f"failed: {exc}"
        try:
            K, S, E = ct.lqr(plant.A, plant.B, Q, R)
            res = riccati_residual(plant.A, plant.B, Q, R, np.asarray(S))
            row["python-control lqr"] = f"residual {res:.1e}, max Re(eig) {np.max(np.real(E)):.3g}"
        except Exception as exc:  # noqa: BLE001
            row["python-control lqr"] = f"failed: {type(exc).__name__}: {exc}"[:120]
        try:
            S = sla.solve_continuous_are(plant.A, plant.B, Q, R, balanced=False)
            row["SciPy CARE unbalanced"] = f"residual {riccati_residual(plant.A, plant.B, Q, R, S):.1e}"
        except Exception as exc:  # noqa: BLE001
            row["SciPy CARE unbalanced"] = f"failed: {type(exc).__name__}"[:120]
        out.append(row)
    return out


_MEMORY_CHILD = """
import resource, sys, time, tracemalloc
sys.path.insert(0, {here!r})
from run_memory import run
print(run({n_el}, {t_max}, {reduce}))
"""


def memory(n_elements, t_max, reduce_to=None):
    """Peak memory of one run in a fresh process (``ru_maxrss`` and ``tracemalloc``)."""
    code = _MEMORY_CHILD.format(here=str(HERE), n_el=n_elements, t_max=t_max, reduce=reduce_to)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=os.environ.copy(), timeout=3600)
    if out.returncode:
        return {"error": out.stderr[-500:]}
    return json.loads(out.stdout.strip().splitlines()[-1])


# ---- report -------------------------------------------------------------------
def machine():
    return {
        "platform": platform.platform(),
        "python": platform.python_version(),
        "cpu_count": os.cpu_count(),
        "load_average": os.getloadavg() if hasattr(os, "getloadavg") else None,
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "control": ct.__version__,
        "blas_threads": ARGS.blas_threads,
        "kernels": kernels_label(),
    }


def fmt(v, nd=3):
    if isinstance(v, float):
        if not np.isfinite(v):
            return "-"
        return f"{v:.{nd}g}"
    return str(v)


def table_md(rows, cols):
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    lines += ["| " + " | ".join(fmt(r.get(c, "")) for c in cols) + " |" for r in rows]
    return "\n".join(lines)


def print_table(title, rows, cols):
    try:
        from rich.console import Console
        from rich.table import Table

        t = Table(title=title)
        for c in cols:
            t.add_column(c)
        for r in rows:
            t.add_row(*(fmt(r.get(c, "")) for c in cols))
        Console(width=200).print(t)
    except ImportError:  # pragma: no cover
        print(title)
        print(table_md(rows, cols))


def main():
    t_start = time.perf_counter()
    rows, acc = [], []
    workload_1(rows, T=0.5 if ARGS.quick else 1.0)
    print("workload 1 done", file=sys.stderr)
    T = 0.5 if ARGS.quick else 2.0
    spans = dict.fromkeys(("control RK45 (default)", "control LSODA", "SciPy Radau(jac)"), T)
    workload_2_4(rows, acc, beam_with_proof_masses(4), "4-element beam, 3 proof masses", spans)
    print("workload 2 (22) done", file=sys.stderr)
    big = beam_with_proof_masses(50)
    # per baseline, the longest span it runs in well under a minute here
    spans = {"control RK45 (default)": 0.05, "control LSODA": 0.01, "SciPy Radau(jac)": 0.01} if ARGS.quick else \
        {"control RK45 (default)": 0.5, "control LSODA": 0.1, "SciPy Radau(jac)": 0.02}
    workload_2_4(rows, acc, big, "50-element beam, 3 proof masses", spans, full_run=not ARGS.quick,
                 whole=("control RK45 (default)",))
    print("workload 2 (206) done", file=sys.stderr)
    workload_3(rows, (4, 50) if ARGS.quick else (4, 50, 100))
    print("workload 3 done", file=sys.stderr)
    stiff = low_resistance()
    red = []
    plant = beam_with_proof_masses(50)
    x0 = modal_initial_state(plant, 1)
    for N in (10, 20, 40, 100):
        r = reduce_modes(plant, N)
        t0 = time.perf_counter()
        ch = index_changes(plant, r, x0, saturated=False)
        red.append({"model": f"50-element beam, {N} of 100 modes", "states": r.n_states, "seconds": time.perf_counter() - t0,
                    **{f"{k} change": v["relative_change"] for k, v in ch.items()}})
    mem = [memory(50, 1.0 if ARGS.quick else 10.0, 20), memory(50, 1.0 if ARGS.quick else 100.0, None)]

    cols = ["workload", "states", "flexdamp_s", "baseline", "span", "baseline_s", "ratio", "agreement"]
    acc_cols = ["workload", "method", "span"] + [f"{k}_rel_err" for k in INDEX] + list(INDEX) + ["energy_audit"]
    stiff_cols = list(stiff[0])
    red_cols = list(red[0])
    print_table("flexdamp vs baselines (median wall time, s)", rows, cols)
    print_table("accuracy against the reference (exact, fixed step 8x finer than the worst case)", acc, acc_cols)
    print_table("R_a = 0.1 Ohm", stiff, stiff_cols)
    print_table("modal reduction: change of the exact (unsaturated) indices, mode-1 start", red, red_cols)
    print(json.dumps(mem, indent=1))
    info = machine()
    data = {"quick": ARGS.quick, "reps": REPS, "machine": info, "rows": rows, "accuracy": acc, "low_resistance": stiff,
            "reduction": red, "memory": mem, "seconds": time.perf_counter() - t_start}
    (HERE / "results.json").write_text(json.dumps(data, indent=1, default=str))
    md = [
        f"# Benchmark results ({'quick' if ARGS.quick else 'full'})",
        "",
        "Produced by `python benchmarks/run.py" + (" --quick" if ARGS.quick else "") + "`; median of "
        f"{REPS} alternating repetitions in one process (a call under 0.5 s repeated until one repetition lasts "
        f"0.5 s; per-call time). Machine: `{info['platform']}`, {info['cpu_count']} CPUs, "
        f"load average {fmt(tuple(round(x, 2) for x in info['load_average']))}, Python {info['python']}, numpy {info['numpy']}, "
        f"scipy {info['scipy']}, control {info['control']}, BLAS threads {info['blas_threads']}, "
        f"compiled kernels: {info['kernels']}.",
        "",
        "`ratio` = baseline time / flexdamp time on the same span. A baseline span shorter than the whole decay is "
        "stated; flexdamp is then run on that span too, and both get the exact tail only if the state at the end "
        "provably cannot saturate again.",
        "",
        "## Speed",
        table_md(rows, cols),
        "",
        "## Accuracy (workload 4)",
        table_md(acc, acc_cols),
        "",
        "## Stiff motors, R_a = 0.1 Ohm",
        table_md(stiff, stiff_cols),
        "",
        "## Modal reduction",
        table_md(red, red_cols),
        "",
        "## Memory",
        "```",
        json.dumps(mem, indent=1),
        "```",
        "",
    ]
    (HERE / "RESULTS.md").write_text("\n".join(md))
    if ARGS.jobs > 0:  # whole processes: the BLAS threads the CLI sets itself, as a user runs them
        sys.path.insert(0, str(HERE))
        import jobs

        jobs.main(["-n", str(ARGS.jobs)])


if __name__ == "__main__":
    main()
