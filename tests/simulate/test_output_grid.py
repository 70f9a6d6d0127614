"""Issue 14 item 3: the indices do not depend on the output grid, and a run ends where it is told."""

import numpy as np
import pytest
from support import study_proof_masses

from flexdamp.simulate import simulate

INDICES = ("J", "J_P_net", "J_P_drawn", "J_P_abs", "J_D", "J_R")


@pytest.fixture(scope="module")
def case():
    return study_proof_masses()


@pytest.fixture(scope="module")
def reference(case):
    p, d, x0 = case
    return simulate(p, d, x0, out_dt=0.01)


@pytest.mark.slow
@pytest.mark.parametrize("out_dt", [0.1, 1.0, 10.0, 100.0, 1e6])
def test_indices_do_not_depend_on_the_output_interval(case, reference, out_dt):
    p, d, x0 = case
    run = simulate(p, d, x0, out_dt=out_dt)
    ref = reference.indices.as_dict()
    got = run.indices.as_dict()
    for k in INDICES:
        assert got[k] == pytest.approx(ref[k], rel=1e-9), (k, got[k], ref[k])
    assert run.indices.J_P_drawn > 0
    assert run.t_end == pytest.approx(reference.t_end, rel=1e-3)
    # the series is on the asked grid (and its last sample at the end)
    on_grid = run.t[:-1] / out_dt
    assert np.allclose(on_grid, np.round(on_grid), atol=1e-9)


@pytest.mark.parametrize("t_max, out_dt", [(1e-9, 0.01), (0.37, 0.1), (0.5, 0.3), (0.05, 10.0), (2.0, 0.01)])
def test_a_run_ends_where_it_is_told(case, t_max, out_dt):
    p, d, x0 = case
    run = simulate(p, d, x0, t_max=t_max, out_dt=out_dt)
    assert run.ended_by == "time_limit"
    assert run.t_end <= t_max * (1 + 1e-12)
    assert run.t_end == pytest.approx(t_max, rel=1e-6)
    assert run.t[-1] == run.t_end


def test_aliased_modes_are_those_sampled_fewer_than_four_times_a_period(case):
    """Against the sampling rule itself, one mode at a time: a start in mode k aliases exactly when
    dt > 1 / (4 f_k), and the suggested interval gives at least 8 samples a period of every mode."""
    from flexdamp.plant import modal_initial_state
    from flexdamp.simulate import SAMPLES_PER_PERIOD, aliased_modes

    p, _, _ = case
    f = p.locked_modes().frequencies_hz
    for k in (1, 3, 6):
        x0 = modal_initial_state(p, f"mode{k}")
        limit = 1.0 / (SAMPLES_PER_PERIOD * f[k - 1])
        assert aliased_modes(p, x0, 0.99 * limit) == ([], [], None)
        modes, hz, finer = aliased_modes(p, x0, 1.01 * limit)
        assert modes == [k] and hz == pytest.approx([f[k - 1]])
        assert finer * f[k - 1] <= 1 / (2 * SAMPLES_PER_PERIOD) and aliased_modes(p, x0, finer)[0] == []
    assert aliased_modes(p, np.zeros(p.n_states), 1.0) == ([], [], None)  # at rest: nothing to alias


def test_the_study_figures_sampling_resolves_every_mode_of_its_starts():
    """SERIES_DT (the study's figure series) against the rule, for every actuator and start it draws."""
    from flexdamp.plant import modal_initial_state
    from flexdamp.scenario import ScenarioBuilder, load_scenario
    from flexdamp.simulate import aliased_modes
    from flexdamp.study.results import SERIES_DT

    sc = load_scenario(None)
    build = ScenarioBuilder(sc)
    for case in sc.cases():
        p = build.plant(case.actuator, case.nodes)
        for start in sc.study.initials:
            x0 = modal_initial_state(p, start, energy=sc.initial_energy(start))
            assert aliased_modes(p, x0, SERIES_DT)[0] == [], (case.actuator, start)


@pytest.mark.parametrize("bad, message", [(np.nan, "must be finite"), (0.0, "holds no energy")])
def test_an_initial_state_without_a_meaning_is_said_so(case, bad, message):
    p, d, x0 = case
    with pytest.raises(ValueError, match=f"^initial: the initial state {message}"):
        simulate(p, d, np.full_like(x0, bad))
