"""The controller registry: the names, the one-line error, and the designs it makes."""

import numpy as np
import pytest

from flexdamp.control import (
    CONTROLLERS, ControlSettings, check_controller, controller_names, energy_lqr, get_controller, lqr,
)
from support import study_proof_masses


def test_names_and_check():
    assert controller_names() == ("lqr", "energy_lqr", "lqg", "dvf", "iff", "ppf") == tuple(CONTROLLERS)
    assert check_controller("energy_lqr") == "energy_lqr"
    assert get_controller("lqr").minimises_J and not get_controller("energy_lqr").minimises_J


@pytest.mark.parametrize("field, expected", [
    ("controller", "controller: must be one of lqr, energy_lqr, lqg, dvf, iff, ppf (got 'pid')"),
    ("controllers", "controllers: must be one of lqr, energy_lqr, lqg, dvf, iff, ppf (got 'pid')"),
    ("", "must be one of lqr, energy_lqr, lqg, dvf, iff, ppf (got 'pid')"),
])
def test_unknown_name_is_one_line(field, expected):
    with pytest.raises(ValueError) as info:
        check_controller("pid", field)
    assert str(info.value) == expected
    with pytest.raises(ValueError, match="^controller: must be one of"):
        get_controller("pid")


def test_designs_equal_the_direct_calls():
    plant, reference, _ = study_proof_masses()
    a = get_controller("lqr").design(plant, ControlSettings(Q=1e4, R=1.0))
    np.testing.assert_array_equal(a.K, reference.K)  # the same solve, to the bit
    b = get_controller("energy_lqr").design(plant, ControlSettings(energy_weight=0.3, stroke_weight=2.0))
    np.testing.assert_array_equal(b.K, energy_lqr(plant, weight=0.3, stroke_weight=2.0).K)
    c = get_controller("lqr").design(plant, ControlSettings(Q=10.0, R=2.0))
    np.testing.assert_array_equal(c.K, lqr(plant.A, plant.B, 10.0, 2.0).K)
