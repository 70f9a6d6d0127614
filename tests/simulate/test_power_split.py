"""The motors' drawn and returned energy (J_P_drawn, J_P_abs) do not depend on the exact engine's steps.

J, J_P_net and J_D are exact integrals whatever the steps; the split of each step's electrical
energy into drawn and returned is exact only where the power's sign changes are found. A long
step whose quintic interpolant (from its ends) kept its sign while the power changed it lost
drawn energy: on the default scenario's planar truss under the energy LQR, one 5 ms step of the
unsaturated loop lost 4.5e-3 J of 6.017 J (J_P_drawn 1.1e-3 low at the adaptive step, 2.6e-4
at a fixed 0.16 ms step, exact at 78 us and at 25 us; Radau at rtol 1e-9 gives 6.016633 J).
Runs of the same case at several base steps must now agree.
"""

import numpy as np
import pytest

from flexdamp.scenario import load_scenario
from flexdamp.simulate.options import ExactOptions
from flexdamp.study.cases import prepare, run_case


@pytest.mark.parametrize("kind, controller, initial", [("planar_truss", "energy_lqr", "all"),
                                                       ("planar_truss_proof_mass", "lqr", "mode3")])
def test_drawn_energy_is_the_same_at_every_base_step(kind, controller, initial):
    sc = load_scenario(None)
    case = next(c for c in sc.cases() if c.actuator == kind)
    prep = prepare(sc, kind, case.nodes, controller=controller)
    rows = [run_case(sc, kind, case.nodes, initial, prepared=prep, controller=controller,
                     **({} if h is None else {"options": ExactOptions(switch_step=h)})).row
            for h in (None, 7.8125e-5, 1.5625e-4)]
    for k in ("J_P_drawn", "J_P_abs"):
        got = np.array([r[k] for r in rows])
        np.testing.assert_allclose(got, got[1], rtol=1e-8, err_msg=k)  # was 1.1e-3 and 5.2e-3 apart
    for k in ("J", "J_P_net", "J_D"):  # exact whatever the steps, before and after
        np.testing.assert_allclose([r[k] for r in rows], rows[1][k], rtol=1e-9)


@pytest.mark.slow
def test_drawn_energy_against_radau():
    """The second method: SciPy's Radau at rtol 1e-6 (20 s), the split of its dense output. It
    gives J_P_drawn 6.01680 J (1.1e-3 above the old engine's 6.00992, 3e-5 from the exact 6.01663)."""
    sc = load_scenario(None)
    case = next(c for c in sc.cases() if c.actuator == "planar_truss")
    prep = prepare(sc, "planar_truss", case.nodes, controller="energy_lqr")
    exact = run_case(sc, "planar_truss", case.nodes, "all", prepared=prep, controller="energy_lqr").row
    radau = run_case(sc, "planar_truss", case.nodes, "all", prepared=prep, controller="energy_lqr", method="radau",
                     options={"rtol": 1e-6}).row
    assert exact["J_P_drawn"] == pytest.approx(radau["J_P_drawn"], rel=1e-4)
    assert exact["J_P_abs"] == pytest.approx(radau["J_P_abs"], rel=1e-5)


def test_drawn_energy_does_not_depend_on_the_first_block(monkeypatch):
    """A run stops at the first step below the energy tolerance, not at the end of the block it
    falls in: when only a block's last energy was measured, the proof mass's energy-LQR run from
    mode 2 ended 0.33 s later with first blocks of 256 steps than of 8, and the remainder's
    drawn energy (given to one side whole) moved J_P_drawn by 2.6e-4."""
    from flexdamp.simulate.exact.saturated import SaturatedPhase

    sc = load_scenario(None)
    case = next(c for c in sc.cases() if c.actuator == "proof_mass")
    prep = prepare(sc, "proof_mass", case.nodes, controller="energy_lqr")
    rows = []
    for first in (8, 256):
        monkeypatch.setattr(SaturatedPhase, "_first_block", lambda self, first=first: first)
        rows.append(run_case(sc, "proof_mass", case.nodes, "mode2", prepared=prep, controller="energy_lqr").row)
    assert rows[0]["t_end"] == pytest.approx(rows[1]["t_end"], abs=1e-3)
    for k in ("J_P_drawn", "J_P_abs", "J", "J_P_net", "J_D"):
        assert rows[0][k] == pytest.approx(rows[1][k], rel=1e-8), k


def test_a_power_that_changes_sign_within_every_step_is_split_a_chunk_at_a_time(monkeypatch):
    """Proof masses at the root of the 20-element beam, unsaturated: the controller's voltages ring the
    14 kHz modes, so every base step's power changes sign and is halved down to its Taylor pieces (2^8
    of a 10 ms step here). Unbounded, `place --rank-by J_P` on the README's beam asked for 47 GiB at 96 s
    of the run; the steps are now split a chunk at a time. Chunks change no number (each step's split is
    its own: a chunk of 7, not a power of two, puts the cuts inside the halves' stacks, where a mismatched
    row would move J_P_abs by 1e-7), and J_P_net is the exact integral whatever the split."""
    import flexdamp.simulate.exact.power_split as ps
    from flexdamp.actuators import ProofMass
    from flexdamp.control import lqr
    from flexdamp.plant import assemble
    from flexdamp.simulate import modal_initial_state, simulate
    from flexdamp.structure import Beam
    from support import MOTOR

    plant = assemble(Beam(20.16, 1.339e7, 34.3, 20), [ProofMass(k, MOTOR) for k in (1, 2, 3)])
    design = lqr(plant.A, plant.B, plant.state_weight(1e4), np.eye(3))
    x0 = modal_initial_state(plant, "all", energy=20.0)
    seen = []
    split = ps._split_rows

    def counted(region, level, Z, *args, **kwargs):
        seen.append(len(Z))
        return split(region, level, Z, *args, **kwargs)

    monkeypatch.setattr(ps, "_split_rows", counted)
    runs = []
    for chunk in (ps._CHUNK, 7):
        monkeypatch.setattr(ps, "_CHUNK", chunk)
        seen.clear()
        runs.append(simulate(plant, design, x0, V_max=np.inf, t_max=0.05).indices)
        assert len(seen) > 20  # the halvings ran
    assert max(seen) > 7  # ... on more steps at once than the small chunk: it was cut
    (full, small) = runs
    for k in ("J_P_abs", "J_P_drawn", "J_P_net", "J"):
        assert getattr(small, k) == pytest.approx(getattr(full, k), rel=1e-12), k
    assert full.J_P_abs - full.J_P_net > 1e-5 * full.J_P_abs  # energy was returned: the split had work


@pytest.mark.slow
def test_the_split_of_a_ringing_power_against_radau():
    """The same run against SciPy's Radau (rtol 1e-8, 45 s): its J_P_abs and J_P_drawn, from its dense
    output, agree to 5e-6 and 2.4e-6 (Radau at 1e-6 and 1e-8 are themselves 7.8e-6 apart on J_P_drawn)."""
    from flexdamp.actuators import ProofMass
    from flexdamp.control import lqr
    from flexdamp.plant import assemble
    from flexdamp.simulate import modal_initial_state, simulate
    from flexdamp.structure import Beam
    from support import MOTOR

    plant = assemble(Beam(20.16, 1.339e7, 34.3, 20), [ProofMass(k, MOTOR) for k in (1, 2, 3)])
    design = lqr(plant.A, plant.B, plant.state_weight(1e4), np.eye(3))
    x0 = modal_initial_state(plant, "all", energy=20.0)
    exact = simulate(plant, design, x0, V_max=np.inf, t_max=0.05).indices
    radau = simulate(plant, design, x0, V_max=np.inf, t_max=0.05, method="radau", options={"rtol": 1e-8}).indices
    assert exact.J_P_net == pytest.approx(radau.J_P_net, rel=1e-7)
    assert exact.J_P_abs == pytest.approx(radau.J_P_abs, rel=2e-5)
    assert exact.J_P_drawn == pytest.approx(radau.J_P_drawn, rel=2e-5)
