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


def test_the_exact_tails_current_is_bounded_and_said_when_it_could_pass_the_peak():
    """An unlimited loop cut at 1 ms gets its exact tail at once; the root truss from mode 2 draws 23 A at
    t = 0 and about 38 A at 0.08 s, inside that tail: the run says the peak is the stepped part's only and
    gives a bound, which the tail's currents (matrix exponential, 1 ms grid over 3 s) stay below. Run to
    the energy tolerance, the tail's currents stay below the peak and nothing is said."""
    import re

    import scipy.linalg as sla

    sc = load_scenario()
    plant, design = prepare(sc, "planar_truss", None)
    res = run_case(sc, "planar_truss", None, "mode2", prepared=(plant, design), V_max=float("inf"), t_max=1e-3).result
    note = next(n for n in res.notes if "bounded by" in n)
    bound = float(re.search(r"bounded by ([0-9.e+]+) A", note).group(1))
    n = plant.n_states
    G = plant.current_matrix
    Gx = G[:, :n] - G[:, n:] @ design.K
    step = sla.expm((plant.A - plant.B @ design.K) * 1e-3)
    x, tail_peak = res.x[-1].copy(), 0.0
    for _ in range(3000):
        tail_peak = max(tail_peak, float(np.abs(Gx @ x).max()))
        x = step @ x
    assert res.peak_current < tail_peak <= bound * (1 + 1e-9)  # the stepped peak is not the run's; the bound holds
    full = run_case(sc, "planar_truss", None, "mode2", prepared=(plant, design)).result
    assert not any("bounded by" in n for n in full.notes)
    x, later = full.x[-1].copy(), 0.0
    for _ in range(3000):
        later = max(later, float(np.abs(Gx @ x).max()))
        x = step @ x
    assert later < full.peak_current



@pytest.mark.parametrize("delay, hardware", [(False, None), (True, None), (True, {"current_limit": 1e6})])
def test_a_sampled_loops_tail_current_is_bounded_and_said_as_the_continuous_ones(delay, hardware):
    """A 1 kHz sampled loop (with and without its one-sample delay; with an amplifier's current limit never
    reached: the hold-by-hold engine's own tail), unlimited in voltage and cut at 1 ms, from a start
    whose currents vanish (mode 2's state less its part along the current rows): its own exact tail (the
    sample map's) gets a bound too, which the tail's currents at the next 3,000 samples (stepped here by the
    zero-order hold's matrix exponential) stay below, and a note while it is above the peak."""
    import re

    import scipy.linalg as sla

    from flexdamp.plant.initial import modal_initial_state
    from flexdamp.simulate import simulate

    sc = load_scenario()
    plant, design = prepare(sc, "proof_mass", None)
    n, m = plant.n_states, plant.n_motors
    G = plant.current_matrix
    Gx = G[:, :n] - G[:, n:] @ design.K
    x0 = modal_initial_state(plant, "mode2")
    x0 = x0 - np.linalg.pinv(Gx) @ (Gx @ x0)  # no current at t = 0
    res = simulate(plant, design, x0, V_max=float("inf"), t_max=1e-3, sample_rate=1000.0, delay=delay,
                   hardware=hardware)
    assert res.tail_added and (hardware is None) == (res.integrator == "sampled")
    note = next(n for n in res.notes if "bounded by" in n)
    bound = float(re.search(r"bounded by ([0-9.e+]+) A", note).group(1))
    E = sla.expm(np.block([[plant.A, plant.B], [np.zeros((m, n + m))]]) * 1e-3)
    Phi, Gam = E[:n, :n], E[:n, n:]
    x, V, tail_peak = res.x[-1].copy(), res.V[-1].copy(), 0.0
    for _ in range(3000):
        tail_peak = max(tail_peak, float(np.abs(G @ np.concatenate([x, V])).max()))
        x_next = Phi @ x + Gam @ V
        V, x = -design.K @ (x if delay else x_next), x_next
    assert res.peak_current < tail_peak <= bound * (1 + 1e-9)

def test_the_tail_bound_holds_on_a_compensated_loop(monkeypatch):
    """Under LQG the loop is augmented (plant and estimator states): the bound the tally takes for the tail's
    currents is above their largest value by the matrix exponential of that loop (1 ms grid over 3 s)."""
    import scipy.linalg as sla

    from flexdamp.simulate import tally

    seen = {}
    bound_of = tally.Tally._bound_tail_current

    def spy(self, x_end, t_end, engine_peak):
        seen.update(loop=self.loop, x=np.array(x_end))
        return bound_of(self, x_end, t_end, engine_peak)

    monkeypatch.setattr(tally.Tally, "_bound_tail_current", spy)
    sc = load_scenario()
    res = run_case(sc, "proof_mass", None, "mode1", controller="lqg", V_max=float("inf"), t_max=1e-3).result
    loop = seen["loop"]
    n = loop.Acl.shape[0]
    assert n > sc.beam_params.n_elements.value * 4 + 6  # the estimator's states are in the loop
    G = np.asarray(loop.current_matrix, float)
    Gx = G[:, :n] - G[:, n:] @ loop.K
    bound = float(np.max(loop.row_bound(Gx, seen["x"][:n])))
    step, x, true = sla.expm(loop.Acl * 1e-3), seen["x"][:n].copy(), 0.0
    for _ in range(3000):
        true = max(true, float(np.abs(Gx @ x).max()))
        x = step @ x
    assert true <= bound * (1 + 1e-9)
    assert res.tail_added and (true <= res.peak_current or any("bounded by" in n for n in res.notes))


@pytest.mark.slow
def test_a_radau_hand_over_says_the_whole_runs_tail_once():
    # the exact engine Radau hands over to keeps quiet on the tail: the whole run's note has the run's end time
    from flexdamp.simulate import Hardware

    sc = load_scenario()
    res = run_case(sc, "proof_mass", None, "mode1", method="radau", hardware=Hardware(current_limit=10.0),
                   t_max=0.45).result
    assert res.handover_time is not None and res.peak_current == pytest.approx(10.0, rel=1e-3)
    assert not any("bounded by" in n for n in res.notes)
    split = [n for n in res.notes if n.startswith("J_P_drawn and J_P_abs")]
    assert len(split) == 1 and f"from t = {res.t_end:.4g} s" in split[0]
