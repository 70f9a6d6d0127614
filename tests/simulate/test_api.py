"""``simulate(plant, controller, x0, method, options)``: the method registry, the option objects
(validation, dicts, wrong options), and a plain gain matrix as the controller; physics against
Lyapunov equations solved here and ``flexdamp.metrics.lyapunov_indices``."""

import dataclasses

import numpy as np
import pytest
import scipy.linalg as sla

from flexdamp.actuators import DCMotor, ProofMass
from flexdamp.control import lqr
from flexdamp.metrics import lyapunov_indices
from flexdamp.plant import assemble
from flexdamp.simulate import (
    INTEGRATORS, METHODS, ExactOptions, Method, RadauOptions, RK2Options, make_options, methods,
    modal_initial_state, simulate,
)
from flexdamp.structure import Beam

pytestmark = pytest.mark.filterwarnings("ignore::RuntimeWarning")  # inf - inf in the region check when V_max = inf

MOTOR = DCMotor(0.4237, 0.4237, 2.3)
INDEX_KEYS = (("J", "J"), ("J_P_net", "J_P"), ("J_D", "J_D"), ("J_R", "J_R"))


def tiny():
    p = assemble(Beam(20.16, 1.339e7, 34.3, 1), [ProofMass(1, MOTOR)])
    return p, lqr(p.A, p.B), modal_initial_state(p, 1)


def saturating():
    p = assemble(Beam(20.16, 1.339e7, 34.3, 2), [ProofMass(2, MOTOR)])
    return p, lqr(p.A, p.B), modal_initial_state(p, "all", energy=100.0)


def one_line_error(match, fn, *args, **kwargs):
    with pytest.raises(ValueError) as info:
        fn(*args, **kwargs)
    msg = str(info.value)
    assert msg.startswith(match), msg
    assert "\n" not in msg, msg
    return msg


# ---- the registry ------------------------------------------------------------------


def test_integrators_are_the_registered_methods():
    assert INTEGRATORS == tuple(METHODS) == ("exact", "rk2", "radau")
    assert [METHODS[m].options for m in INTEGRATORS] == [ExactOptions, RK2Options, RadauOptions]
    assert METHODS["exact"].fields == ("switch_step", "levels", "cache_mb")
    assert METHODS["rk2"].fields == ("step",)
    assert METHODS["radau"].fields == ("rtol", "handover")


def _step(p, d, T):
    """A step dividing ``T``, well inside RK2's stability limit ``2 / |lambda|``."""
    lam = max(np.abs(np.linalg.eigvals(p.A - p.B @ d.K)).max(), np.abs(np.linalg.eigvals(p.A)).max())
    return T / np.ceil(T / (0.02 / lam))  # the copper loss of the first transient wants |lambda| h ~ 0.02


@pytest.mark.parametrize("method", INTEGRATORS)
def test_each_registered_method_runs_and_matches_lyapunov(method):
    """Unsaturated: 0.01 s by the method, then the exact remainder; the totals are the
    closed-loop Lyapunov indices whatever integrated the first stretch."""
    p, d, x0 = tiny()
    T = 0.01
    options = {"rk2": {"step": _step(p, d, T)}, "radau": {"rtol": 1e-10}}.get(method)
    r = simulate(p, d, x0, method, options, V_max=np.inf, t_max=T)
    assert r.integrator == method
    assert r.ended_by == "time_limit" and r.tail_added and r.t_end == pytest.approx(T)
    ly = lyapunov_indices(p, d.K, x0, d.Q, d.R)
    for attr, key in INDEX_KEYS:
        assert getattr(r.indices, attr) == pytest.approx(ly[key], rel=1e-9 if method == "exact" else 1e-6), key
    assert abs(r.energy_audit) < 1e-7
    if method == "rk2":
        assert r.stats.step == options["step"]
    if method == "radau":
        assert r.stats.rtol == 1e-10


def test_unknown_method_is_a_one_line_error():
    p, d, x0 = tiny()
    one_line_error("method: must be one of exact, rk2, radau, got 'euler'", simulate, p, d, x0, "euler")
    one_line_error("method: must be one of", simulate, p, d, x0, None)


def test_an_option_the_method_does_not_have_is_named():
    p, d, x0 = tiny()
    msg = one_line_error("options.dt:", simulate, p, d, x0, "exact", {"dt": 1e-3})
    assert msg == "options.dt: not an option of method 'exact'; its options: switch_step, levels, cache_mb"
    one_line_error("options.rtol: not an option of method 'rk2'; its options: step",
                   simulate, p, d, x0, "rk2", {"step": 1e-5, "rtol": 1e-8})
    one_line_error("options.step: required by method 'rk2'", simulate, p, d, x0, "rk2")
    one_line_error("options.step: required by method 'rk2'", simulate, p, d, x0, "rk2", {})
    msg = one_line_error("options: RK2Options is for method 'rk2', not 'exact'",
                         simulate, p, d, x0, "exact", RK2Options(step=1e-5))
    assert "ExactOptions" in msg
    one_line_error("options: expected RadauOptions or a dict", simulate, p, d, x0, "radau", 1e-8)


def test_a_new_method_is_a_registry_entry(monkeypatch):
    """simulate dispatches through the registry: no special case for a new integrator."""

    @dataclasses.dataclass(frozen=True)
    class FakeOptions:
        scale: float = 1.0

    calls = []

    def run_fake(loop, x0, options, **settings):
        calls.append((loop, x0, options, settings))
        return "result"

    monkeypatch.setattr(methods, "METHODS", {**METHODS, "fake": Method("fake", FakeOptions, run_fake)})
    p, d, x0 = tiny()
    assert simulate(p, d.K, x0, "fake", {"scale": 2.0}, t_max=3.0, out_dt=0.5) == "result"
    loop, x, options, settings = calls[0]
    assert options == FakeOptions(2.0)
    assert settings == dict(t_max=3.0, energy_tol=1e-6, t_record=0.0, out_dt=0.5, power_split=True)
    np.testing.assert_array_equal(loop.K, d.K)
    one_line_error("options.step: not an option of method 'fake'; its options: scale",
                   simulate, p, d, x0, "fake", {"step": 1.0})


# ---- option objects ------------------------------------------------------------------


@pytest.mark.parametrize("cls, kwargs, match", [
    (ExactOptions, {"switch_step": 0.0}, "options.switch_step: must be None (adaptive) or a finite number > 0 s"),
    (ExactOptions, {"switch_step": -1e-3}, "options.switch_step: must be None"),
    (ExactOptions, {"switch_step": float("inf")}, "options.switch_step: must be None"),
    (ExactOptions, {"switch_step": "1e-3"}, "options.switch_step: must be None"),
    (ExactOptions, {"levels": 0}, "options.levels: must be an integer from 1 to 40"),
    (ExactOptions, {"levels": 41}, "options.levels: must be an integer from 1 to 40"),
    (ExactOptions, {"levels": 8.0}, "options.levels: must be an integer"),
    (ExactOptions, {"levels": True}, "options.levels: must be an integer"),
    (ExactOptions, {"cache_mb": 0.0}, "options.cache_mb: must be a finite number > 0 MiB"),
    (ExactOptions, {"cache_mb": float("nan")}, "options.cache_mb: must be a finite number > 0 MiB"),
    (RK2Options, {"step": 0.0}, "options.step: must be a finite number > 0 s"),
    (RK2Options, {"step": None}, "options.step: must be a finite number > 0 s"),
    (RadauOptions, {"rtol": 0.0}, "options.rtol: must be a number in [2.22e-14, 1)"),
    (RadauOptions, {"rtol": 1.0}, "options.rtol: must be a number in [2.22e-14, 1)"),
    (RadauOptions, {"rtol": 1e-20}, "options.rtol: must be a number in [2.22e-14, 1) (SciPy raises"),
])
def test_options_are_validated_on_construction(cls, kwargs, match):
    one_line_error(match, cls, **kwargs)


def test_options_are_frozen_and_normalised():
    o = ExactOptions(switch_step=1, levels=np.int64(8), cache_mb=512)
    assert (o.switch_step, o.levels, o.cache_mb) == (1.0, 8, 512.0)
    assert type(o.switch_step) is float and type(o.levels) is int and type(o.cache_mb) is float
    assert ExactOptions() == ExactOptions(None, 16, 128.0)
    assert RK2Options(np.float32(2.5e-5)).step == pytest.approx(2.5e-5) and RadauOptions().rtol == 1e-10
    with pytest.raises(dataclasses.FrozenInstanceError):
        o.levels = 4
    with pytest.raises(TypeError):
        RK2Options()  # the step has no default


def test_dict_options_equal_the_option_object():
    p, d, x0 = saturating()
    h = 0.01 / 16  # the engine aligns the base step to out_dt / 2^k
    as_dict = simulate(p, d, x0, "exact", {"switch_step": h, "levels": 12}, t_max=0.3)
    as_object = simulate(p, d, x0, "exact", ExactOptions(switch_step=h, levels=12), t_max=0.3)
    assert as_dict.saturated_time_any > 0
    assert as_dict.indices == as_object.indices
    assert as_dict.stats.step == h and make_options("exact", {"levels": 12}) == ExactOptions(levels=12)
    np.testing.assert_array_equal(as_dict.x, as_object.x)
    default = simulate(p, d, x0, t_max=0.3)
    assert simulate(p, d, x0, "exact", {}, t_max=0.3).indices == default.indices
    assert simulate(p, d, x0, options=ExactOptions(), t_max=0.3).indices == default.indices


# ---- the controller ------------------------------------------------------------------


def test_gain_matrix_gives_the_designs_indices_when_saturated():
    """Same K, same J weights: the same run (S only proves the invariant set, here by the modal bound too)."""
    p, d, x0 = saturating()
    design = simulate(p, d, x0)
    gain = simulate(p, d.K, x0, J_weights=(d.Q, d.R))
    assert design.saturated_time_any > 0.05
    assert gain.ended_by == design.ended_by and gain.tail_added == design.tail_added
    assert gain.saturated_time_any == pytest.approx(design.saturated_time_any, rel=1e-12)
    for attr in ("J", "J_P_net", "J_P_drawn", "J_P_abs", "J_D", "J_R"):
        assert getattr(gain.indices, attr) == pytest.approx(getattr(design.indices, attr), rel=1e-12), attr
    as_list = simulate(p, d.K.tolist(), x0, J_weights=(d.Q, d.R))
    assert as_list.indices.J_D == pytest.approx(design.indices.J_D, rel=1e-12)


def test_gain_matrix_defaults_to_zero_state_weight_and_unit_R():
    """Unsaturated, K alone: J = 1/2 int V'V dt = 1/2 x0' X x0 with Acl'X + X Acl = -K'K (solved here)."""
    p, d, x0 = tiny()
    r = simulate(p, d.K, x0, V_max=np.inf, energy_tol=1e-10, power_split=False)
    Acl = p.A - p.B @ d.K
    X = sla.solve_continuous_lyapunov(Acl.T, -d.K.T @ d.K)
    assert r.indices.J == pytest.approx(0.5 * x0 @ X @ x0, rel=1e-7)
    ly = lyapunov_indices(p, d.K, x0, np.zeros((p.n_states, p.n_states)), np.eye(p.n_motors))
    for attr, key in INDEX_KEYS:
        assert getattr(r.indices, attr) == pytest.approx(ly[key], rel=1e-7), key
    # J_D, J_P, J_R do not depend on the weights: the design's run gives the same
    by_design = simulate(p, d, x0, V_max=np.inf, energy_tol=1e-10, power_split=False)
    for attr in ("J_P_net", "J_D", "J_R"):
        assert getattr(r.indices, attr) == pytest.approx(getattr(by_design.indices, attr), rel=1e-9), attr


def test_gain_matrix_with_other_methods():
    p, d, x0 = tiny()
    ly = lyapunov_indices(p, d.K, x0, np.zeros((p.n_states, p.n_states)), np.eye(p.n_motors))
    r = simulate(p, d.K, x0, "radau", V_max=np.inf, t_max=0.05)
    assert r.indices.J == pytest.approx(ly["J"], rel=1e-7)


@pytest.mark.parametrize("K, match", [
    ("shape", "controller: a gain matrix K must have shape (n_motors, n_states)"),
    ("transposed", "controller: a gain matrix K must have shape"),
    ("nan", "controller: the gain matrix K must be finite"),
    ("text", "controller: expected an LQRDesign, a gain matrix K"),
])
def test_bad_gain_matrix(K, match):
    p, d, x0 = tiny()
    bad = {"shape": d.K[:, :-1], "transposed": d.K.T, "nan": np.full_like(d.K, np.nan), "text": "lqr"}[K]
    one_line_error(match, simulate, p, bad, x0)


def test_open_loop_still_runs():
    p, d, x0 = tiny()
    r = simulate(p, None, x0, t_max=0.1)
    assert r.peak_voltage.max() == 0.0 and r.indices.J_P_net == 0.0


def test_scalar_J_weights_are_times_identity_as_lqr_takes_them():
    # J of the unsaturated loop from its own Lyapunov equation: (1e4, 1.0) must weigh 1e4 I and I, not ones
    p, d, x0 = tiny()
    Acl = p.A - p.B @ d.K
    X = sla.solve_continuous_lyapunov(Acl.T, -(1e4 * np.eye(p.n_states) + d.K.T @ d.K))
    want = 0.5 * x0 @ X @ x0
    for weights in [(1e4, 1.0), (1e4 * np.ones(p.n_states), [1.0]), (1e4 * np.eye(p.n_states), np.eye(1))]:
        J = simulate(p, d.K, x0, V_max=np.inf, J_weights=weights).indices.J
        assert J == pytest.approx(want, rel=1e-9), weights


@pytest.mark.parametrize("weights, match", [
    ((-1.0, 1.0), "J_weights: Q: must be positive semidefinite"),
    ((np.eye(3), 1.0), "J_weights: Q: expected a scalar"),
    ((1e4,), "J_weights: expected a pair (Q, R), got tuple of 1"),
    ("1e4", "J_weights: expected a pair"),
    ((1e4, np.ones((2, 2))), "J_weights: R: expected a scalar"),
])
def test_bad_J_weights_are_one_line_errors(weights, match):
    p, d, x0 = tiny()
    one_line_error(match, simulate, p, d, x0, J_weights=weights)


@pytest.mark.parametrize("V_max, match", [([1.0, 2.0], "V_max: expected a number (V) or one per motor (1)"),
                                          (float("nan"), "V_max: must be > 0 V"), ("abc", "V_max: expected")])
def test_bad_V_max_is_a_one_line_error(V_max, match):
    p, d, x0 = tiny()
    one_line_error(match, simulate, p, d, x0, V_max=V_max)
