"""The peak armature current of every run (``SimulationResult.peak_current``, the tables' ``peak_current``).

Truths used: the stall current ``V_max / R_a`` of a motor at rest with its voltage at the limit (the study's
starts are displacements at rest), Radau's accepted steps against the exact engine's steps (two methods),
and a finer output sampling that can only approach the exact engine's peak from below."""

import numpy as np
import pytest

from flexdamp.scenario import load_scenario
from flexdamp.study.cases import prepare, run_case


@pytest.fixture(scope="module")
def root_truss_all():
    sc = load_scenario()
    prep = prepare(sc, "planar_truss", None)
    runs = {m: run_case(sc, "planar_truss", None, "all", prepared=prep, t_max=0.2, method=m).result
            for m in ("exact", "radau")}
    fine = run_case(sc, "planar_truss", None, "all", prepared=prep, t_max=0.2, out_dt=1e-4).result
    return sc, runs, fine


@pytest.mark.slow
def test_a_link_driven_against_its_back_emf_draws_more_than_the_stall_current(root_truss_all):
    sc, runs, fine = root_truss_all
    stall = sc.motor_params.V_max.value / sc.motor_params.R_a.value
    exact = runs["exact"].peak_current
    assert exact > 1.5 * stall  # the root truss from 'all' (72 A against 43.5 A on the default scenario)
    assert runs["radau"].peak_current == pytest.approx(exact, rel=1e-4)
    sampled = float(np.abs(fine.current).max())
    assert sampled <= exact * (1 + 1e-9) and sampled > 0.97 * exact  # 0.1 ms samples, from below


def test_a_start_at_rest_draws_ohms_current_and_the_stall_current_at_the_limit():
    sc = load_scenario()
    stall = sc.motor_params.V_max.value / sc.motor_params.R_a.value
    res = run_case(sc, "proof_mass", None, "mode1", t_max=0.5).result
    V0 = res.V[0]
    assert np.max(np.abs(V0)) == sc.motor_params.V_max.value  # the tip unit saturated at t = 0
    # at rest no back-EMF: Ohm's law, i = V / R_a, the stall current where V is at the limit
    np.testing.assert_allclose(res.current[0], V0 / sc.motor_params.R_a.value, rtol=1e-12)
    assert res.peak_current >= stall * (1 - 1e-12)
    assert res.summary()["peak_current"] == res.peak_current
