"""A scenario's ``[simulation]`` as ``simulate``'s ``method`` and ``options``: ``dt`` is the
step of the scenario's own integrator (the exact switch step or RK2's step), and the study's
overrides merge with it by method."""

import pytest

from flexdamp.scenario import DT_OPTION, ScenarioError, dt_options, load_scenario
from flexdamp.simulate import make_options
from flexdamp.study import run_case
from flexdamp.study.cases import _sim_kwargs


def scenario(**simulation):
    return load_scenario(None, {"simulation": {k: {"value": v} for k, v in simulation.items()}})


def test_dt_maps_to_each_methods_step():
    assert DT_OPTION == {"exact": "switch_step", "rk2": "step"}
    assert dt_options("exact", 1e-3) == {"switch_step": 1e-3}
    assert dt_options("rk2", 5e-5) == {"step": 5e-5}
    assert dt_options("radau", None) == {} == dt_options("exact", None)
    with pytest.raises(ScenarioError, match=r"^dt: the radau integrator has no step"):
        dt_options("radau", 1e-3, field="dt")


def test_simulation_kwargs_are_simulates_keywords():
    kw = load_scenario().simulation_kwargs()
    assert kw == {"method": "exact", "options": {}, "t_max": 600.0, "energy_tol": 1e-4, "out_dt": 0.01}
    assert scenario(integrator="rk2", dt=5e-5).simulation_kwargs()["options"] == {"step": 5e-5}
    kw = scenario(dt=1e-3).simulation_kwargs()
    assert (kw["method"], kw["options"]) == ("exact", {"switch_step": 1e-3})
    assert make_options(kw["method"], kw["options"]).switch_step == 1e-3


def test_a_dt_for_radau_fails_on_load():
    with pytest.raises(ScenarioError, match=r"^simulation.dt: the radau integrator has no step"):
        scenario(integrator="radau", dt=1e-3)


def test_rk2_without_its_step_fails_on_load_naming_the_field():
    """RK2 has no default step (``RK2Options(step)``): a scenario choosing it without ``dt`` is refused on
    load, so no run (simulate, compare, study, a sweep's case) can fail on the missing option."""
    with pytest.raises(ScenarioError, match=r"^simulation\.dt: required by the rk2 integrator \(its fixed step\): "
                                            r"give a finite number > 0 s"):
        scenario(integrator="rk2")
    with pytest.raises(ValueError, match=r"options\.step: required"):  # what a run would have said
        make_options("rk2", scenario(integrator="exact").simulation_kwargs()["options"])
    assert scenario(integrator="rk2", dt=5e-5).simulation_kwargs()["options"] == {"step": 5e-5}
    for method in ("exact", "radau"):  # their steps are optional
        assert scenario(integrator=method).simulation_kwargs()["options"] == {}


def test_overrides_merge_by_method():
    rk2 = scenario(integrator="rk2", dt=5e-5)
    assert _sim_kwargs(rk2, {"method": None, "options": None})["options"] == {"step": 5e-5}
    assert _sim_kwargs(rk2, {"options": {"step": 1e-4}})["options"] == {"step": 1e-4}
    # another method does not inherit the scenario's step: it was RK2's, not a switch step
    kw = _sim_kwargs(rk2, {"method": "exact"})
    assert (kw["method"], kw["options"]) == ("exact", {})
    exact = scenario(dt=1e-3)
    assert _sim_kwargs(exact, {"options": {"levels": 12}})["options"] == {"switch_step": 1e-3, "levels": 12}
    assert _sim_kwargs(exact, {"V_max": float("inf"), "t_max": 2.0})["t_max"] == 2.0


def test_run_case_runs_the_scenarios_method_and_step():
    sc = scenario(integrator="rk2", dt=2e-5, t_max=0.02)
    res = run_case(sc, "proof_mass", initial="mode1")
    assert res.row["integrator"] == "rk2" and res.result.stats.step == 2e-5
    res = run_case(sc, "proof_mass", initial="mode1", method="exact", power_split=False)
    assert res.row["integrator"] == "exact" and res.result.stats.step != 2e-5  # adaptive


def test_a_users_dt_is_in_seconds():
    from flexdamp.scenario import ScenarioError, load_scenario

    sc = load_scenario(None, {"simulation": {"integrator": "rk2", "dt": 5e-5}})
    assert (sc.simulation.dt.value, sc.simulation.dt.unit, sc.simulation.dt.source) == (5e-5, "s", "user")
    with pytest.raises(ScenarioError, match=r"simulation.dt: unit must be 's' \(got 'ms'\)"):
        load_scenario(None, {"simulation": {"integrator": "rk2", "dt": {"value": 0.05, "unit": "ms"}}})
