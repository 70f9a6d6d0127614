"""Each mode's peak, open and closed loop (:func:`flexdamp.study.frequency.mode_peaks`), against an
independent computation: python-control's frequency response of the same loop sampled densely
over the band and around every pole of the loop in it (a different evaluator and a different
search), and the modal formula ``|r| / sigma`` of a lightly damped open-loop peak."""

import control
import numpy as np
import pytest

from flexdamp.plant import disturbance_matrix, signal_rows
from flexdamp.scenario import load_scenario
from flexdamp.study.cases import prepare
from flexdamp.study.frequency import PEAK_COLUMNS, FrequencySpec, mode_bands, mode_peaks

SC = load_scenario(None)
KINDS = ("proof_mass", "reaction_wheel", "planar_truss", "planar_truss_proof_mass")
SPEC = FrequencySpec()


@pytest.fixture(scope="module")
def systems():
    out = {}
    for kind in KINDS:
        plant, lq = prepare(SC, kind, None, controller="lqr")
        out[kind] = (plant, {"lqr": lq}, mode_peaks(plant, {"lqr": lq}, SPEC, kind))
    return out


def _oracle_peak(plant, K, lo, hi):
    """Largest |G| on [lo, hi] Hz by python-control on a dense grid: 4001 log-spaced points and
    601 points across +-3 half-power widths of every pole of the loop inside the band."""
    A = plant.A if K is None else plant.A - plant.B @ K
    sig = signal_rows(plant, "tip")
    row = sig.C[0] if K is None else sig.C[0] - sig.D[0] @ K
    sys = control.ss(A, disturbance_matrix(plant, plant.disturbance_input("tip", "force")), row[None], 0)
    f = [np.geomspace(lo, hi, 4001)]
    for lam in np.linalg.eigvals(A):
        fd, width = lam.imag / (2 * np.pi), -lam.real / (2 * np.pi)
        if lo <= fd <= hi:
            f.append(fd + width * np.linspace(-3, 3, 601))
    f = np.concatenate(f)
    f = f[(f >= lo) & (f <= hi)]
    mag = np.squeeze(control.frequency_response(sys, 2 * np.pi * f).magnitude)
    at = lambda hz: float(np.squeeze(control.frequency_response(sys, [2 * np.pi * hz]).magnitude))  # noqa: E731
    return mag.max(), at


@pytest.mark.slow  # python-control on ~50,000 frequencies per system: ~10 s each
@pytest.mark.parametrize("kind", KINDS)
def test_peaks_match_python_control_sampled_densely(systems, kind):
    plant, designs, peaks = systems[kind]
    assert list(peaks.columns) == list(PEAK_COLUMNS) and len(peaks) >= 4
    for r in peaks.itertuples():
        for K, peak, at, edge in ((None, r.open_peak, r.open_peak_hz, r.open_peak_at_edge),
                                  (designs["lqr"].K, r.closed_peak, r.closed_peak_hz, r.closed_peak_at_edge)):
            ref, magnitude_at = _oracle_peak(plant, K, r.band_low_hz, r.band_high_hz)
            # ours is refined between grid points: never below the dense sampling, and above it by at
            # most the sampling's own shortfall (0.005 half-widths off the top: 1.3e-5 relative)
            assert peak >= ref * (1 - 1e-10), (r.mode, K is None)
            assert peak == pytest.approx(ref, rel=1e-4), (r.mode, K is None)
            assert magnitude_at(at) == pytest.approx(peak, rel=1e-9)  # the peak is where it says
            assert r.band_low_hz <= at <= r.band_high_hz
            assert edge == (at in (r.band_low_hz, r.band_high_hz))
        assert r.peak_reduction_dB == pytest.approx(20 * np.log10(r.open_peak / r.closed_peak), abs=1e-12)
        assert r.open_peak_dB == pytest.approx(20 * np.log10(r.open_peak), abs=1e-12)


@pytest.mark.parametrize("kind", ["proof_mass", "reaction_wheel"])
def test_lightly_damped_open_loop_peaks_follow_the_modal_formula(systems, kind):
    # near an isolated pole lambda = -sigma + j w_d with residue r, |G(j w_d)| ~ |r| / sigma; the other
    # modes add a background of relative size ~ sigma / (mode spacing): small for the inertial actuators
    plant, _, peaks = systems[kind]
    E = disturbance_matrix(plant, plant.disturbance_input("tip", "force"))[:, 0]
    c = signal_rows(plant, "tip").C[0]
    lam, V = np.linalg.eig(plant.A)
    W = np.linalg.inv(V)
    for r in peaks.itertuples():
        if r.mode > 3:
            continue
        i = int(np.argmin(np.abs(lam - (lam.real + 2j * np.pi * r.natural_frequency_hz))
                          + 1e9 * (lam.imag <= 0)))
        residue = (c @ V[:, i]) * (W[i] @ E)
        modal = abs(residue) / -lam[i].real
        assert r.open_peak == pytest.approx(modal, rel=5e-3), r.mode


def test_bands_tile_the_range_between_the_modes():
    f = np.array([1.0, 4.0, 9.0])
    b = mode_bands(f, 0.05, 100.0)
    np.testing.assert_allclose(b, [[0.5, 2.0], [2.0, 6.0], [6.0, 13.5]])
    assert np.all((b[:, 0] <= f) & (f <= b[:, 1]))
    np.testing.assert_allclose(mode_bands(f, 0.7, 10.0)[[0, -1], [0, 1]], [0.7, 10.0])  # clipped to the range
    np.testing.assert_allclose(mode_bands(np.array([3.0]), 0.1, 50.0), [[0.1, 50.0]])
    assert mode_bands(np.array([]), 0.1, 50.0).shape == (0, 2)


def test_the_loop_lowers_the_inertial_actuators_first_peak(systems):
    # the study's gain damps mode 1 of the proof-mass and wheel systems from zeta ~ 1e-5 to ~1e-3..1e-2
    for kind in ("proof_mass", "reaction_wheel"):
        first = systems[kind][2].iloc[0]
        assert first["peak_reduction_dB"] > 20 and not first["closed_peak_at_edge"]
