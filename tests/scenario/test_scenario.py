"""Scenario files: default values and provenance, overrides, one-line validation errors."""

import math
import tomllib
from importlib import resources

import pytest

from flexdamp.study import ScenarioError, load_scenario
from flexdamp.scenario import default_scenario_path

PHYSICAL = ("beam", "motor", "proof_mass", "reaction_wheel", "planar_truss", "planar_truss_proof_mass",
            "control", "initial", "simulation")


def test_default_ships_as_package_data():
    assert (resources.files("flexdamp") / "data" / "default.toml").is_file()
    assert (resources.files("flexdamp") / "data" / "table1.toml").is_file()


def test_every_default_value_is_a_table_with_provenance():
    raw = tomllib.loads(default_scenario_path().read_text())
    for section in PHYSICAL:
        for name, entry in raw[section].items():
            assert isinstance(entry, dict), f"{section}.{name} is a bare value"
            assert set(entry) == {"value", "unit", "source", "note"}, f"{section}.{name}"
            assert entry["source"] in {"study", "derived", "assumed"}, f"{section}.{name}"
            assert entry["note"], f"{section}.{name} has no note"
    prov = load_scenario().provenance()
    assert set(prov["source"]) <= {"study", "derived", "assumed"}
    assert len(prov) > 40


# values and sources as parameters.md states them (the reference, not the code)
@pytest.mark.parametrize("param, value, source", [
    ("beam.length", 20.16, "assumed"), ("beam.EI", 1.339e7, "derived"), ("beam.mass_per_length", 34.3, "assumed"),
    ("beam.n_elements", 4, "study"), ("motor.K_T", 0.4237, "study"), ("motor.K_B", 0.4237, "derived"),
    ("motor.R_a", 2.3, "assumed"), ("motor.rotor_inertia", 0.0, "study"), ("motor.V_max", 100.0, "assumed"),
    ("proof_mass.stator_mass", 8.0, "study"), ("proof_mass.secondary_mass", 12.0, "study"),
    ("proof_mass.lead", 8.0851e-4, "study"), ("reaction_wheel.wheel_inertia", 12.0, "study"),
    ("reaction_wheel.gear_ratio", 8.0851e-4, "study"), ("planar_truss.plate_mass", 20.0, "study"),
    ("planar_truss.plate_inertia", 20.0, "study"), ("planar_truss.d", 0.606, "assumed"),
    ("planar_truss.h", 1.12, "assumed"), ("planar_truss_proof_mass.link_moving_mass", 2.0, "assumed"),
    ("planar_truss_proof_mass.link_offset", 0.3, "assumed"), ("control.Q", 1e4, "study"), ("control.R", 1.0, "study"),
    ("initial.single_mode_energy", 100.0, "study"), ("initial.per_mode_energy", 20.0, "study"),
])
def test_default_matches_parameters_md(param, value, source):
    row = load_scenario().provenance().set_index("parameter").loc[param]
    assert row["value"] == pytest.approx(value)
    assert row["source"] == source


def test_derived_EI_gives_the_studys_tip_deflection():
    # Sec. 6.2: 20 J of first-mode strain energy <-> 0.089 m tip deflection; EI/L^3 = 1634 N/m
    s = load_scenario()
    assert s.beam_params.EI.value / s.beam_params.length.value**3 == pytest.approx(1634, rel=2e-3)


def test_study_cases_and_builders():
    s = load_scenario()
    assert [(c.actuator, c.nodes) for c in s.study.cases] == [
        ("proof_mass", [2, 3, 4]), ("reaction_wheel", [2, 3, 4]), ("planar_truss", None),
        ("planar_truss_proof_mass", None)]
    assert s.study.initials == ["mode1", "mode2", "mode3", "all"]
    assert [a.node for a in s.actuators("proof_mass")] == [2, 3, 4]
    assert [a.node for a in s.actuators("reaction_wheel", [4])] == [4]
    (tip,) = s.actuators("planar_truss_proof_mass")
    assert tip.nodes_on(s.beam()) == (4,)
    assert len(s.actuators("planar_truss")) == 1
    assert [a.node for a in s.actuators("planar_truss", [2])] == [2]  # a bay inserted at node 2
    assert s.beam().n_elements == 4 and s.motor().V_max == 100.0
    assert s.initial_energy("mode2") == 100.0 and s.initial_energy("all") == 20.0


def test_override_merge(write_toml):
    path = write_toml('[beam]\nlength = 10.0\nn_elements = { value = 6, source = "assumed", note = "finer" }\n'
                      '[motor]\nV_max = "none"\n[proof_mass]\nsecondary_mass = 6.0\n')
    s = load_scenario(path)
    prov = s.provenance().set_index("parameter")
    assert prov.loc["beam.length", "value"] == 10.0
    assert prov.loc["beam.length", "source"] == "user"
    assert prov.loc["beam.length", "unit"] == "m"  # kept from the default
    assert prov.loc["beam.n_elements", "source"] == "assumed"
    assert prov.loc["beam.EI", "source"] == "derived"  # untouched values keep their provenance
    assert s.motor().V_max is None
    assert s.actuators("proof_mass")[0].secondary_mass == 6.0
    assert s.actuators("proof_mass")[0].stator_mass == 8.0


BAD = [
    ("[beam]\nn_elements = 0\n", "beam.n_elements: must be an integer in [1, 400] (got 0"),
    ("[beam]\nn_elements = 2.5\n", "beam.n_elements: must be an integer"),
    ("[beam]\nlength = -1.0\n", "beam.length: must be a finite number > 0 m"),
    ("[beam]\nEI = 0\n", "beam.EI: must be a finite number > 0"),
    ("[beam]\nmass_per_length = -2\n", "beam.mass_per_length:"),
    ("[motor]\nR_a = 0\n", "motor.R_a: must be a finite number > 0 Ohm"),
    ("[motor]\nK_T = -1\n", "motor.K_T:"),
    ("[proof_mass]\nsecondary_mass = -3.0\n", "proof_mass.secondary_mass:"),
    ("[reaction_wheel]\nwheel_inertia = 0.0\n", "reaction_wheel.wheel_inertia:"),
    ("[planar_truss]\nplate_mass = 0.0\n", "planar_truss.plate_mass:"),
    ("[planar_truss]\nlink_offset = 5.0\n", "planar_truss.link_offset:"),
    ("[proof_mass]\nmass = 1.0\n", "proof_mass.mass: unknown parameter"),
    ("[beam]\nlenght = 1.0\n", "beam.lenght: unknown key"),
    ("[magnet]\nstrength = 1\n", "magnet: unknown section"),
    ('[[study.cases]]\nactuator = "magnet"\n', "study.cases[0].actuator: unknown actuator 'magnet'"),
    ('[[study.cases]]\nactuator = "proof_mass"\nnodes = [2, 7]\n', "study.cases[0].nodes: must be an integer in ["),
    ('[[study.cases]]\nactuator = "proof_mass"\nnodes = [0]\n', "study.cases[0].nodes:"),
    ('[[study.cases]]\nactuator = "planar_truss"\nnodes = [4]\n', "study.cases[0].nodes: must be an integer in [0, 3]"),
    ("[beam]\nn_elements = 2\n", "study.cases[0].nodes: must be an integer in ["),
    ('[study]\ninitials = ["mode9"]\n', "study.initials[0]: mode 9 is outside [1, 8]"),
    ('[simulation]\nintegrator = "euler"\n', "simulation.integrator: must be one of exact, rk2, radau"),
    ("[simulation]\nenergy_tol = 2.0\n", "simulation.energy_tol: must be a number in (0, 1)"),
    ('[beam]\nlength = { value = 3.0, unit = "ft" }\n', "beam.length: unit must be 'm'"),
    ('[beam]\nlength = { value = 3.0, source = "guess" }\n', "beam.length.source:"),
    ("[control]\nR = 0\n", "control.R: must be a finite number > 0"),
]


@pytest.mark.parametrize("text, expected", BAD)
def test_bad_input_gives_one_line_naming_the_field(write_toml, text, expected):
    with pytest.raises(ScenarioError) as info:
        load_scenario(write_toml(text))
    msg = str(info.value)
    assert "\n" not in msg
    assert msg.startswith(expected), msg


def test_malformed_toml(write_toml):
    path = write_toml("[beam]\nlength = 20.16\nEI == 3\n")
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    assert str(info.value).startswith(f"scenario {path}: invalid TOML at line 3:")
    assert "\n" not in str(info.value)


def test_missing_file(tmp_path):
    with pytest.raises(ScenarioError, match=r"^scenario .*nope\.toml: no such file$"):
        load_scenario(tmp_path / "nope.toml")


def test_nodes_outside_beam_from_the_builder():
    with pytest.raises(ScenarioError, match=r"^nodes: must be an integer in \[\d, 4\].*got 5$"):
        load_scenario().actuators("proof_mass", [2, 5])
    with pytest.raises(ScenarioError, match=r"^actuator: unknown type 'magnet'"):
        load_scenario().actuators("magnet")


def test_a_new_actuator_type_needs_no_scenario_change(fifth_type, write_toml):
    s = load_scenario(write_toml("[soft_proof_mass]\nlead = 1e-3\n"))
    prov = s.provenance().set_index("parameter")
    assert prov.loc["soft_proof_mass.lead", "source"] == "user"
    assert prov.loc["soft_proof_mass.secondary_mass", "value"] == 3.0  # the class's default
    assert prov.loc["soft_proof_mass.secondary_mass", "source"] == "assumed"
    (a,) = s.actuators("soft_proof_mass", [3])
    assert isinstance(a, fifth_type) and a.lead == 1e-3
    assert "soft_proof_mass" in [c.actuator for c in s.cases()]
    assert math.isfinite(a.secondary_mass)
