"""The exact engine against a second exact method: each saturation region solved in closed form.

:mod:`modal_reference` writes every region's flow as a polynomial (the Jordan block of the
eigenvalue 0: the constant input and the saturated motors' ramping angles) plus exponentials
of the other modes, integrates every quadratic index in closed form and finds each switch as
the root of that expression. It shares no propagator, integral, switch check, Taylor piece or
power split with the default engine; both must give the same indices on the study's runs
that switch most.
"""

from __future__ import annotations

import numpy as np
import pytest

import flexdamp.simulate.methods as methods
from flexdamp.scenario import load_scenario
from flexdamp.study.cases import prepare, run_case
from modal_reference import ModalRegion, _psi, run_modal


def _both(monkeypatch, kind: str, controller: str, initial: str, power_split: bool):
    sc = load_scenario(None)
    case = next(c for c in sc.cases() if c.actuator == kind)
    prep = prepare(sc, kind, case.nodes, controller=controller)
    ours = run_case(sc, kind, case.nodes, initial, prepared=prep, controller=controller, power_split=power_split)
    monkeypatch.setattr(methods, "run_exact", lambda loop, x0, *, h, levels, store_bytes, **kw: run_modal(loop, x0, **kw))
    modal = run_case(sc, kind, case.nodes, initial, prepared=prep, controller=controller, power_split=power_split)
    return ours.result, modal.result


def _rel(a: float, b: float) -> float:
    return abs(a - b) / max(abs(a), abs(b))


def test_psi_is_the_integral_of_a_power_times_an_exponential():
    """``int_0^T s^p e^{lam s} ds`` against Simpson's rule on a fine grid, across the series
    (|lam T| < 1) and the recursion."""
    lam = np.array([-3e4 + 0j, -3 + 800j, 1e-9j, 0j, -0.5 + 2j])
    for T in (1e-6, 1e-3, 0.05):
        got = _psi(lam, np.array([T]), 4)[0]
        s = np.linspace(0.0, T, 200001)
        w = np.full(s.size, 2.0)
        w[1::2], w[0], w[-1] = 4.0, 1.0, 1.0
        for p in range(4):
            f = s[:, None] ** p * np.exp(np.outer(s, lam))
            want = (w[:, None] * f).sum(axis=0) * (s[1] - s[0]) / 3
            np.testing.assert_allclose(got[p], want, rtol=1e-7, atol=1e-30)


def test_a_saturated_region_is_exact_in_closed_form():
    """A region's closed-form state against SciPy's matrix exponential: the wheel's fully
    saturated region, where the angles ramp (a Jordan chain of the eigenvalue 0)."""
    from scipy.linalg import expm

    from flexdamp.simulate.exact.regions import RegionCache

    sc = load_scenario(None)
    case = next(c for c in sc.cases() if c.actuator == "reaction_wheel")
    plant, design = prepare(sc, "reaction_wheel", case.nodes, controller="energy_lqr")
    m = plant.n_motors
    forms = {"J": np.eye(plant.n_states + m)}
    cache = RegionCache(plant.A, plant.B, design.K, np.full(m, 100.0), forms, plant.current_matrix, 1e-3, 1)
    region = cache[(1,) * m]
    mr = ModalRegion(region)
    assert mr.k > 1  # the constant and the free angles: a Jordan block, not one eigenvalue
    z0 = np.append(np.random.default_rng(1).normal(size=plant.n_states), 1.0)
    a, b = mr.coords(z0)
    for s in (1e-4, 0.02, 0.5):
        want = expm(region.Ahat * s) @ z0
        got = mr.states(a, b, np.array([s]))[0]
        assert np.max(np.abs(got - want)) <= 1e-10 * np.max(np.abs(want))


@pytest.mark.slow
def test_the_wheels_energy_lqr_mode3_run_matches_the_closed_form_solution(monkeypatch):
    """340 switches (indices only): J, J_P_net, J_D and J_R within 1e-9 (measured: 7e-12), the
    same switches within 1e-7 s."""
    ours, modal = _both(monkeypatch, "reaction_wheel", "energy_lqr", "mode3", power_split=False)
    assert ours.n_switches == modal.n_switches > 300
    for k in ("J", "J_P_net", "J_D", "J_R"):
        assert _rel(getattr(ours.indices, k), getattr(modal.indices, k)) < 1e-9, k
    np.testing.assert_allclose(ours.switch_times, modal.switch_times, rtol=0, atol=1e-7)


@pytest.mark.slow
def test_the_proof_mass_power_split_matches_the_closed_form_solution(monkeypatch):
    """With the drawn/returned split (energy LQR, mode 1, 132 switches): the closed form splits
    each motor's power exactly at the roots of its voltage and current; the default engine
    from quintic interpolants of each step. J, J_P_net, J_D, J_R within 1e-9 (measured: 2e-11),
    J_P_drawn within 2e-6 (measured: 3.5e-7)."""
    ours, modal = _both(monkeypatch, "proof_mass", "energy_lqr", "mode1", power_split=True)
    assert ours.n_switches == modal.n_switches > 100
    for k in ("J", "J_P_net", "J_D", "J_R"):
        assert _rel(getattr(ours.indices, k), getattr(modal.indices, k)) < 1e-9, k
    assert _rel(ours.indices.J_P_drawn, modal.indices.J_P_drawn) < 2e-6
