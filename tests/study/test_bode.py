"""Frequency responses of the actuator systems: the closed loop against python-control, the open
loop's peaks at the natural frequencies ``flexdamp modes`` prints, the low-frequency limit equal to
the static compliance ``c K^-1 d`` and to the cantilever's ``L^3 / 3 EI``."""

import control
import numpy as np
import pytest

from flexdamp.plant import (
    disturbance_matrix,
    frequency_grid,
    natural_frequencies,
    signal_rows,
    static_response,
)
from flexdamp.scenario import load_scenario
from flexdamp.study.cases import prepare
from flexdamp.study.frequency import FrequencySpec, system_response

SC = load_scenario(None)
KINDS = ("proof_mass", "reaction_wheel", "planar_truss", "planar_truss_proof_mass")


@pytest.fixture(scope="module")
def systems():
    out = {}
    for kind in KINDS:
        plant, lq = prepare(SC, kind, None, controller="lqr")
        out[kind] = (plant, {"lqr": lq, "energy_lqr": prepare(SC, kind, None, controller="energy_lqr")[1]})
    return out


def _oracle(plant, K, d, C, D, f):
    """python-control's frequency response of ``x' = (A - B K) x + E w``, ``y = (C - D K) x``."""
    A = plant.A if K is None else plant.A - plant.B @ K
    row = C if K is None else C - D @ K
    fr = control.frequency_response(control.ss(A, disturbance_matrix(plant, d), row[None], 0), 2 * np.pi * f)
    return np.squeeze(fr.magnitude), np.squeeze(fr.phase)


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("response, node, load", [("tip", "tip", "force"), ("beam.y2", 3, "moment")])
def test_closed_and_open_loop_match_python_control(systems, kind, response, node, load):
    plant, designs = systems[kind]
    spec = FrequencySpec(node, load, response, 0.05, 100.0, 60)
    rows, _ = system_response(plant, designs, spec, kind)
    d = plant.disturbance_input(node, load)
    sig = signal_rows(plant, response)
    for (loop, ctrl), c in rows.groupby(["loop", "controller"]):
        K = None if loop == "open" else designs[ctrl].K
        mag, ph = _oracle(plant, K, d, sig.C[0], sig.D[0], c["frequency_hz"].to_numpy())
        np.testing.assert_allclose(c["magnitude"], mag, rtol=1e-8)
        np.testing.assert_allclose(c["magnitude_dB"], 20 * np.log10(mag), atol=1e-7)
        # the same angle, up to whole turns (each side unwraps its own way)
        turns = (c["phase_deg"].to_numpy() - np.degrees(ph)) / 360
        np.testing.assert_allclose(turns, np.round(turns), atol=1e-9)


def test_a_motor_current_response_folds_the_voltage_term_into_the_loop(systems):
    # i = G [x; V]: with V = -K x the closed loop's row is C - D K; open loop V = 0 keeps C
    plant, designs = systems["proof_mass"]
    name = f"{plant.drive_names[0]}.i"
    spec = FrequencySpec("tip", "force", name, 0.1, 50.0, 40)
    rows, _ = system_response(plant, {"lqr": designs["lqr"]}, spec, "proof_mass")
    sig = signal_rows(plant, name)
    assert rows["unit"].iloc[0] == "A/N"
    c = rows[rows["loop"] == "closed"]
    mag, _ = _oracle(plant, designs["lqr"].K, plant.disturbance_input(), sig.C[0], sig.D[0], c["frequency_hz"].to_numpy())
    np.testing.assert_allclose(c["magnitude"], mag, rtol=1e-8)


@pytest.mark.parametrize("kind", ["proof_mass", "reaction_wheel", "planar_truss_proof_mass"])
def test_open_loop_peaks_at_the_natural_frequencies_of_flexdamp_modes(systems, kind):
    # V = 0 shorts the motors: their back-emf damping is so stiff that the open loop rings at the
    # frequencies `flexdamp modes` lists with the actuators locked; each of the first three
    # peaks of |G| lies there (the grid holds the open loop's natural frequencies exactly)
    plant, designs = systems[kind]
    rows, f_n = system_response(plant, designs, FrequencySpec(), kind)
    c = rows[rows["loop"] == "open"]
    m, f = c["magnitude"].to_numpy(), c["frequency_hz"].to_numpy()
    peaks = f[1:-1][(m[1:-1] > m[:-2]) & (m[1:-1] > m[2:])]
    np.testing.assert_allclose(peaks[:3], f_n[:3], rtol=1e-6)  # lightly damped: a peak at |lambda| (1 - zeta^2)
    locked = plant.locked_modes().frequencies_hz[:3]
    np.testing.assert_allclose(peaks[:3], locked, rtol=2e-4)  # the shorted motors are nearly rigid
    assert set(f_n) <= set(f)  # the natural frequencies are on the grid, marked in the table
    assert set(c.loc[c["natural_frequency"], "frequency_hz"]) == set(f_n)


@pytest.mark.parametrize("kind", ["proof_mass", "reaction_wheel", "planar_truss_proof_mass"])
def test_low_frequency_asymptote_is_the_static_compliance(systems, kind):
    plant, _ = systems[kind]
    d = plant.disturbance_input()
    static = static_response(plant, d)
    beam = SC.beam()
    # the actuators add mass, not stiffness: a cantilever's P L^3 / 3 EI (cubic elements are exact)
    assert static == pytest.approx(beam.length**3 / (3 * beam.EI), rel=1e-10)
    rows, _ = system_response(plant, {}, FrequencySpec(f_min=1e-5, f_max=1e-3, points=10), kind)
    assert rows["real"].iloc[0] == pytest.approx(static, rel=1e-9)
    assert abs(rows["phase_deg"].iloc[0]) < 1e-6


def test_the_root_truss_open_loop_is_a_mechanism(systems):
    # with its motors shorted the root truss holds the beam by dampers only: no static compliance,
    # and |G| grows like 1 / omega at low frequency (a damper in series)
    plant, _ = systems["planar_truss"]
    with pytest.raises(ValueError, match="mechanism"):
        static_response(plant, plant.disturbance_input())
    rows, _ = system_response(plant, {}, FrequencySpec(f_min=1e-5, f_max=1e-4, points=10), "planar_truss")
    m = rows["magnitude"].to_numpy()
    assert m[0] / m[-1] == pytest.approx(10.0, rel=1e-3)


def test_grid_holds_each_lightly_damped_mode_exactly():
    A = np.array([[0.0, 1.0], [-(2 * np.pi * 3.0) ** 2, -2 * 1e-5 * 2 * np.pi * 3.0]])
    f_n, zeta = natural_frequencies(A)
    assert f_n == pytest.approx([3.0], rel=1e-12) and zeta == pytest.approx([1e-5], rel=1e-9)
    f = frequency_grid([A], 0.1, 10.0, 50)
    assert f_n[0] in f and np.all(np.diff(f) > 0) and f[0] == 0.1 and f[-1] == pytest.approx(10.0)
    assert np.sum(np.abs(f / 3.0 - 1) < 1e-4) >= 10  # dense within a few half-power widths
