"""Labelled results: a run's series as DataFrame/Dataset with units, a sweep as a Dataset."""

import numpy as np
import pandas as pd
import pytest

from flexdamp.explore.datasets import sweep_dataset
from flexdamp.simulate import simulate
from support import study_proof_masses


@pytest.fixture(scope="module")
def run():
    plant, design, x0 = study_proof_masses(4)
    return plant, simulate(plant, design, x0, t_max=1.0, t_record=1.0)


def test_dataframe_labels_itself(run):
    plant, res = run
    df = res.to_dataframe()  # no plant passed back
    motor = plant.drive_names[0]
    assert {"t", "E", "tip", plant.state_names[0], f"{motor}.V", f"{motor}.i", f"{motor}.omega"} <= set(df.columns)
    units = df.attrs["units"]
    assert units["t"] == "s" and units["tip"] == "m" and units[f"{motor}.i"] == "A" and units["beam.beta1"] == "rad"
    np.testing.assert_allclose(df["tip"], res.x[:, : plant.n_q] @ plant.tip_row)
    np.testing.assert_allclose(df[f"{motor}.omega"], res.x @ plant.motor_speed_matrix[0])
    pd.testing.assert_frame_equal(df, res.to_dataframe(plant))  # the old call still works


def test_xarray_dataset(run):
    pytest.importorskip("xarray")
    plant, res = run
    ds = res.to_xarray()
    assert ds["tip"].dims == ("t",) and ds["t"].attrs["units"] == "s"
    assert ds["tip"].attrs == {"units": "m", "long_name": "tip displacement"}
    assert ds.attrs["J_D"] == res.indices.J_D
    np.testing.assert_allclose(ds["E"].values, res.energy)
    # the run's attributes under the results tables' column names (one name per quantity)
    from flexdamp.study.cases import COLUMNS

    assert ds.attrs["ended_with_tail"] == int(res.tail_added) and ds.attrs["saturated_time"] == res.saturated_time_any
    assert not {"tail_added", "saturated_fraction"} & set(ds.attrs)
    assert set(res.summary()) - {"peak_command", "disturbance_work", "peak_current_A", "peak_stroke_m"} <= set(COLUMNS)


def test_sweep_table_as_dataset():
    pytest.importorskip("xarray")
    rows = [{"case_id": f"c{i}{j}", "motor.R_a": ra, "controller": c, "actuator": "proof_mass", "J_D": 10 * ra + j,
             "ended_by": "energy_tolerance", "notes": np.nan, "error": np.nan}  # all-empty text columns, as a CSV reads them
            for i, ra in enumerate([1.0, 2.3]) for j, c in enumerate(["lqr", "energy_lqr"])]
    ds = sweep_dataset(pd.DataFrame(rows))
    assert set(ds.dims) == {"motor.R_a", "controller"} and list(ds.data_vars) == ["J_D"]
    assert float(ds.J_D.sel({"motor.R_a": 2.3, "controller": "energy_lqr"})) == pytest.approx(24.0)
    assert ds.J_D.attrs["units"] == "J s"
    with pytest.raises(KeyError, match="axes: no column 'nope'"):
        sweep_dataset(pd.DataFrame(rows), axes=["nope"])
    with pytest.raises(ValueError, match="do not identify the cases"):
        sweep_dataset(pd.DataFrame(rows), axes=["controller"])


def test_a_sweep_of_the_studys_cases_keeps_each_actuators_nodes_as_a_coordinate():
    # the nodes follow the actuator (a study's cases): no nodes dimension, so no empty cells; where one
    # actuator sits on several node sets (a placement sweep) the nodes are a dimension again
    pytest.importorskip("xarray")
    cases = {"proof_mass": "2,3,4", "planar_truss": "0"}
    rows = [{"case_id": f"{a}{ra}", "actuator": a, "nodes": nd, "motor.R_a": ra, "J_D": ra + len(nd)}
            for a, nd in cases.items() for ra in (1.0, 2.3)]
    ds = sweep_dataset(pd.DataFrame(rows))
    assert set(ds.J_D.dims) == {"actuator", "motor.R_a"} and not np.isnan(ds.J_D.values).any()
    assert dict(zip(ds["actuator"].values, ds["nodes"].values)) == cases
    assert float(ds.J_D.sel(actuator="planar_truss", **{"motor.R_a": 2.3})) == pytest.approx(3.3)
    rows.append({"case_id": "pm-other", "actuator": "proof_mass", "nodes": "1,2,3", "motor.R_a": 1.0, "J_D": 9.0})
    ds = sweep_dataset(pd.DataFrame(rows))
    assert set(ds.J_D.dims) == {"actuator", "nodes", "motor.R_a"}


def test_a_failed_case_without_nodes_and_nodes_read_as_numbers_keep_the_coordinate():
    # a failed case's row has no nodes (NaN); single-node cases a CSV reads as floats (4.0): still one set of
    # nodes per actuator, labelled as the tables write them
    pytest.importorskip("xarray")
    rows = [{"case_id": f"t{ra}", "actuator": "planar_truss_proof_mass", "nodes": 4.0, "motor.R_a": ra, "J_D": ra}
            for ra in (1.0, 2.3)]
    rows += [{"case_id": "pm1", "actuator": "proof_mass", "nodes": 3.0, "motor.R_a": 1.0, "J_D": 5.0},
             {"case_id": "pm2", "actuator": "proof_mass", "nodes": np.nan, "motor.R_a": 2.3, "J_D": np.nan}]
    ds = sweep_dataset(pd.DataFrame(rows))
    assert set(ds.J_D.dims) == {"actuator", "motor.R_a"}
    assert dict(zip(ds["actuator"].values, ds["nodes"].values)) == {"planar_truss_proof_mass": "4", "proof_mass": "3"}


def test_a_failed_case_without_nodes_adds_no_nodes_dimension():
    # one actuator on one placement over R_a; the failed case's row names no nodes (NaN in results.csv)
    pytest.importorskip("xarray")
    rows = [{"case_id": f"c{i}", "motor.R_a": ra, "actuator": "proof_mass", "nodes": "2,3,4" if i else np.nan,
             "J_D": np.nan if i == 0 else 5.0 * ra, "error": "ValueError: x" if i == 0 else np.nan}
            for i, ra in enumerate([1.0, 2.3, 5.0])]
    ds = sweep_dataset(pd.DataFrame(rows))
    assert set(ds.dims) == {"motor.R_a"}
    assert np.isnan(float(ds.J_D.sel({"motor.R_a": 1.0}))) and float(ds.J_D.sel({"motor.R_a": 5.0})) == 25.0
