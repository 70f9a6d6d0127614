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
