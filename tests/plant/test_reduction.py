"""Modal reduction: exact with every mode kept, the locked frequencies preserved when truncated."""

import numpy as np
import pytest

from flexdamp.actuators import DCMotor, PlanarTruss, ProofMass, ReactionWheel
from flexdamp.control import lqr
from flexdamp.explore.reduction import index_changes
from flexdamp.plant import Plant, assemble, reduce_modes
from flexdamp.simulate import modal_initial_state, simulate
from flexdamp.structure import Beam

MOTOR = DCMotor(0.4237, 0.4237, 2.3)


def _proof_masses(n_elements=4, nodes=(2, 3, 4)):
    return assemble(Beam(20.16, 1.339e7, 34.3, n_elements), [ProofMass(k, MOTOR) for k in nodes])


@pytest.mark.parametrize(
    "plant",
    [
        _proof_masses(),
        assemble(Beam(20.16, 1.339e7, 34.3, 4), [ReactionWheel(k, MOTOR) for k in (2, 3, 4)]),
        assemble(Beam(20.16, 1.339e7, 34.3, 4), [PlanarTruss(MOTOR)]),
    ],
    ids=["proof_mass", "reaction_wheel", "planar_truss"],
)
def test_all_modes_kept_reproduces_the_indices(plant):
    reduced = reduce_modes(plant, len(plant.beam_coordinates))
    assert isinstance(reduced, Plant) and reduced.n_states == plant.n_states
    x0 = modal_initial_state(plant, "all")
    exact = index_changes(plant, reduced, x0, saturated=False)
    # a change of coordinates: equal up to round-off times the conditioning of the
    # Riccati/Lyapunov equations (the reaction wheel's slow wheel mode makes J_D's ~1e7: with
    # Riccati residuals of 1e-11, J_D may move by 1e-4; measured 3e-6 under numpy 2.4 / SciPy 1.17)
    for name, row in exact.items():
        assert abs(row["relative_change"]) < 1e-5, (name, row)
    # saturated runs: round-off moves the located switch instants a little (see benchmarks/RESULTS.md)
    sat = index_changes(plant, reduced, x0, saturated=True)
    for name, row in sat.items():
        assert abs(row["relative_change"]) < 1e-5, (name, row)


def test_reduced_locked_frequencies_are_the_first_full_ones():
    plant = _proof_masses(20, (10, 15, 20))
    full = plant.locked_modes().omega
    for n in (1, 5, 12):
        reduced = reduce_modes(plant, n)
        # independent of the package's own modal solver: eigenvalues of the reduced locked system
        b = reduced.beam_coordinates
        lam = np.sort(np.linalg.eigvals(np.linalg.solve(reduced.M[np.ix_(b, b)], reduced.K[np.ix_(b, b)])).real)
        # round-off of a projection is relative to the stiffest mode
        np.testing.assert_allclose(lam, full[:n] ** 2, rtol=1e-12, atol=1e-13 * full[-1] ** 2)
        np.testing.assert_allclose(reduced.M[np.ix_(b, b)], np.eye(n), atol=1e-12)


def test_truncated_model_keeps_low_closed_loop_frequencies_and_solves():
    plant = _proof_masses(10, (5, 8, 10))
    reduced = reduce_modes(plant, 10)
    assert reduced.n_states == 2 * (10 + 3)
    assert reduced.coordinates[:2] == ("beam.mode1", "beam.mode2")
    assert reduced.coordinates[10:] == tuple(plant.coordinates[i] for i in plant.actuator_coordinates)
    # the free (actuators moving) low frequencies barely change
    w_full = np.sort(plant.modes().omega)[3:8]  # past the proof masses' rigid-body modes
    w_red = np.sort(reduced.modes().omega)[3:8]
    np.testing.assert_allclose(w_red, w_full, rtol=1e-3)
    x0 = modal_initial_state(plant, 1)
    changes = index_changes(plant, reduced, x0, saturated=False)
    for row in changes.values():
        assert np.isfinite(row["reduced"]) and abs(row["relative_change"]) < 0.05
    # the reduced model runs through the engine unchanged
    design = lqr(reduced.A, reduced.B, reduced.weight(1e4), 1.0)
    result = simulate(reduced, design, reduced.reduce_state(x0), power_split=False)
    assert result.tail_added and np.isfinite(result.indices.J_D)


def test_state_maps_round_trip():
    plant = _proof_masses()
    reduced = reduce_modes(plant, 5)
    x0 = modal_initial_state(plant, 2)
    xr = reduced.reduce_state(x0)
    np.testing.assert_allclose(reduced.expand_state(xr), x0, atol=1e-12 * np.abs(x0).max())
    np.testing.assert_allclose(reduced.tip_row @ xr[: reduced.n_q], plant.tip_row @ x0[: plant.n_q], rtol=1e-12)


@pytest.mark.parametrize("bad", [0, 9, 2.5, True])
def test_bad_mode_count(bad):
    with pytest.raises((ValueError, TypeError), match="n_modes"):
        reduce_modes(_proof_masses(), bad)


# ---- reduce_below: the truss's modes below a cut-off (structure.truss_modal_cutoff) ------------------
def _truss_plant(kind="proof_mass", bays=6):
    from flexdamp.scenario import ScenarioBuilder, load_scenario

    sc = load_scenario(overrides={"structure": {"model": "truss", "truss_bays": bays}})
    return sc, ScenarioBuilder(sc).plant(kind)


def test_reduce_below_keeps_the_modes_below_the_cutoff_and_the_full_models_initial_state():
    from flexdamp.plant import modes_below, reduce_below

    _, plant = _truss_plant()
    f = plant.locked_modes().omega / (2 * np.pi)
    cut = 0.5 * (f[4] + f[5])
    assert modes_below(plant, cut) == 5
    reduced = reduce_below(plant, cut)
    assert reduced.n_modes == 5 and reduced.n_q == 5 + len(plant.actuator_coordinates)
    np.testing.assert_array_equal(reduced.locked_families(), plant.locked_families()[:5])
    # the reduced model's mode-1 state is the full model's, expanded (same energy, same shape)
    for spec in ("1", "1,3,5"):
        x_red = reduced.expand_state(modal_initial_state(reduced, spec, energy=20.0))
        np.testing.assert_allclose(x_red, modal_initial_state(plant, spec, energy=20.0), atol=1e-12)
    # the state weight is the full model's Q I seen through the basis: J weighs the same state the same
    x = np.random.default_rng(1).normal(size=reduced.n_states)
    full_x = reduced.expand_state(x)
    assert np.isclose(x @ reduced.state_weight(1e4) @ x, 1e4 * full_x @ full_x, rtol=1e-12)
    with pytest.raises(ValueError, match="cutoff_hz"):
        modes_below(plant, 0.0)


@pytest.mark.parametrize("kind", ["proof_mass", "reaction_wheel", "planar_truss"])
def test_indices_of_the_reduced_truss_converge_to_the_full_models(kind):
    """Against the unreduced model (a second model, its own LQR design with the same physical weights):
    the unsaturated indices from 20 J in each of the first four modes move less as the cut-off rises,
    and are the full model's to round-off with every mode kept."""
    from flexdamp.plant import reduce_below

    _, plant = _truss_plant(kind)
    x0 = modal_initial_state(plant, "1,2,3,4", energy=20.0)
    f = plant.locked_modes().omega / (2 * np.pi)
    errors = []
    for cut in (1.01 * f[3], 1.01 * f[7], 1.01 * f[-1]):
        reduced = reduce_below(plant, cut)
        Q = plant.state_weight(1e4)
        ch = index_changes(plant, reduced, x0, Q=Q, R=1.0, saturated=False)
        errors.append(max(abs(ch[k]["relative_change"]) for k in ("J", "J_D", "J_R")))
    assert errors[2] < 1e-6, errors  # every mode kept: a change of coordinates
    assert errors[1] < errors[0] and errors[1] < 0.05, errors
