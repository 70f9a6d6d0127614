"""The damping table's bending ratio: how much a labelled eigenvector bends the beam, against its mode.

Truths used: the bare beam's locked modes (exactly 1: their strain energy is omega^2 times their modal mass),
a motion in the stiffness's null space (exactly 0: no strain), and the root truss's closed-loop mode-1 label,
which the ratio calls rigid where, independently, the eigenvector's own strain energy is a vanishing share
of its kinetic energy (a rigid motion), while every label of the inertial actuators bends like its mode."""

import numpy as np
import pytest

from flexdamp.metrics import bending_ratio, modal_damping
from flexdamp.plant import assemble
from flexdamp.scenario import load_scenario
from flexdamp.structure import Beam
from flexdamp.study.cases import prepare


def test_the_bare_beams_modes_bend_as_themselves():
    plant = assemble(Beam(20.16, 1.339e7, 34.3, 6), [])
    shapes = plant.locked_modes().shapes
    k = np.arange(shapes.shape[1])
    np.testing.assert_allclose(bending_ratio(plant, shapes, k), 1.0, rtol=1e-9)


@pytest.fixture(scope="module")
def default():
    sc = load_scenario()
    return {c.actuator: prepare(sc, c.actuator, c.nodes) for c in sc.cases()}


def test_a_motion_the_stiffness_does_not_hold_does_not_bend(default):
    plant, _ = default["planar_truss"]
    w, U = np.linalg.eigh(plant.K)
    free = U[:, np.abs(w) <= 1e-9 * np.abs(w).max()]
    assert free.shape[1] == 3  # the root plate's three positions, the beam carried rigidly
    moving = np.nonzero(np.abs(plant.nodal_map @ free).max(axis=0) > 1e-6)[0]  # those that move the beam
    assert moving.size and np.all(bending_ratio(plant, free[:, moving], np.zeros(moving.size)) < 1e-12)


def test_the_root_truss_mode1_label_is_a_rigid_motion_and_the_inertial_labels_bend(default):
    for kind, (plant, design) in default.items():
        table = modal_damping(plant, design.K)
        A = plant.A - plant.B @ design.K
        lam, vec = np.linalg.eig(A)
        for row in table.itertuples():
            q = vec[: plant.n_q, np.argmin(np.abs(lam - row.eigenvalue))]
            # independent of the labels' mass weighting: the eigenvector's strain over its kinetic energy
            strain = (q.conj() @ plant.K @ q).real
            kinetic = abs(row.eigenvalue) ** 2 * (q.conj() @ plant.M @ q).real
            if kind == "planar_truss" and row.mode == 1:
                assert row.bending_ratio < 1e-3 and strain < 1e-3 * kinetic
            elif kind != "planar_truss":
                assert row.bending_ratio > 0.5, (kind, row.mode)
        if kind != "planar_truss":  # the open loop's labels (motors shorted) bend too
            assert (table["bending_ratio_open"] > 0.5).all(), kind
