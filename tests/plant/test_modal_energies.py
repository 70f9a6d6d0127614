"""modal_energies: the energy of a state mode by mode, against the energies a modal start was given."""

import numpy as np
import pytest

from flexdamp.plant import modal_energies, modal_initial_state
from flexdamp.scenario import ScenarioBuilder, load_scenario


@pytest.mark.parametrize("kind", ["proof_mass", "reaction_wheel", "planar_truss", "planar_truss_proof_mass"])
def test_a_modal_start_holds_its_prescribed_energy_in_each_mode(kind):
    plant = ScenarioBuilder(load_scenario(None)).plant(kind, None)
    x0 = modal_initial_state(plant, "1,3,6", energy=[10.0, 30.0, 5.0])
    f, e = modal_energies(plant, x0)
    want = np.zeros(len(f))
    want[[0, 2, 5]] = [10.0, 30.0, 5.0]
    assert e == pytest.approx(want, abs=1e-9)
    assert f == pytest.approx(plant.locked_modes().omega / (2 * np.pi))
    # a moving state: the kinetic part counts too (the whole state's energy, mode by mode)
    x = np.concatenate([np.zeros(plant.n_q), x0[: plant.n_q] * 3.0])
    assert modal_energies(plant, x)[1].sum() == pytest.approx(float(plant.energy(x)), rel=1e-9)
