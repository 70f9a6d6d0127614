"""The study's record of its simulation settings (results.json ``simulation``) keeps the
scenario's names: ``integrator`` and ``dt`` (the method's step option)."""

from flexdamp.simulate import ExactOptions, RK2Options
from flexdamp.study.results import _settings_record

COMMON = {"t_max": 600.0, "energy_tol": 1e-4, "out_dt": 0.01}


def test_default_exact_record_is_the_scenarios():
    assert _settings_record({"method": "exact", "options": {}, **COMMON}, 20.0) == {
        "integrator": "exact", **COMMON, "t_record": 20.0, "series_dt": 1e-3}


def test_the_figures_series_interval_is_recorded_and_never_coarser_than_out_dt():
    # the figures' runs sample every SERIES_DT, or out_dt when that is finer; no series, no interval
    assert _settings_record({"method": "exact", "options": {}, **dict(COMMON, out_dt=2e-4)}, 20.0)["series_dt"] == 2e-4
    assert "series_dt" not in _settings_record({"method": "exact", "options": {}, **COMMON}, 0.0)


def test_the_step_option_is_recorded_as_dt():
    rec = _settings_record({"method": "rk2", "options": RK2Options(1e-4), **COMMON}, 20.0)
    assert rec == {"integrator": "rk2", "dt": 1e-4, **COMMON, "t_record": 20.0, "series_dt": 1e-3}
    rec = _settings_record({"method": "exact", "options": {"switch_step": 1e-3, "levels": 12}, **COMMON}, 1.0)
    assert rec == {"integrator": "exact", "dt": 1e-3, "levels": 12, **COMMON, "t_record": 1.0, "series_dt": 1e-3}


def test_other_options_under_their_own_names():
    rec = _settings_record({"method": "exact", "options": ExactOptions(cache_mb=512), **COMMON}, 1.0)
    assert rec == {"integrator": "exact", "levels": 16, "cache_mb": 512.0, **COMMON, "t_record": 1.0,
                   "series_dt": 1e-3}
    rec = _settings_record({"method": "radau", "options": {"rtol": 1e-8}, **COMMON}, 1.0)
    assert rec == {"integrator": "radau", "rtol": 1e-8, **COMMON, "t_record": 1.0, "series_dt": 1e-3}
