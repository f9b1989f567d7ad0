"""Samples in memory give the calibration of the same samples read from a file: a numpy array
(N×4 with time first, or N×3 with `rate=`) and a pandas DataFrame (columns chosen by name, as the
reader chooses them from a file's header)."""

import tracemalloc

import numpy as np
import pandas as pd
import pytest

import accelcal
from helpers import check_same_document

# What only a file has: its name and hash.
FILE_ONLY = ("source", "source_sha256")


def check_same_calibration(ours, theirs):
    check_same_document(ours.to_json(), theirs.to_json(), ignore=FILE_ONLY)
    assert ours.u == theirs.u and ours.model == theirs.model and ours.adequate == theirs.adequate


def test_array_with_time_equals_path(logs):
    path = logs["centrifuge"]
    array = np.loadtxt(path, delimiter=",", skiprows=1)
    assert array.shape[1] == 4
    check_same_calibration(
        accelcal.calibrate(array, plan="centrifuge12"), accelcal.calibrate(path, plan="centrifuge12")
    )


def test_array_without_time_equals_path_at_rate(cli, logs):
    path = logs["no_time"]
    array = np.loadtxt(path, delimiter=",", skiprows=1)
    assert array.shape[1] == 3
    from_array = accelcal.calibrate(array, plan="centrifuge12", rate=1000)
    from_cli = accelcal.Calibration.from_json(cli("calibrate", path, "--plan", "centrifuge12", "--rate", "1000", "--json", "-q"))
    check_same_document(from_array.to_json(), from_cli.to_json(), ignore=FILE_ONLY)


def test_array_view_is_read_in_place(logs):
    # A strided view (every column of a wider array, Fortran order) gives the path's calibration.
    path = logs["centrifuge"]
    base = np.asfortranarray(np.loadtxt(path, delimiter=",", skiprows=1))
    check_same_calibration(
        accelcal.calibrate(base[:, :], plan="centrifuge12"), accelcal.calibrate(path, plan="centrifuge12")
    )


def test_arrays_are_read_without_a_python_side_copy(logs):
    # numpy reports its allocations to tracemalloc: a copy made on the way in (np.ascontiguousarray of
    # the view, a DataFrame's to_numpy) would show as a traced peak of the array's size (24 MB here;
    # the calls trace a few kB).
    path = logs["centrifuge"]
    base = np.asfortranarray(np.loadtxt(path, delimiter=",", skiprows=1))
    tracemalloc.start()
    np.ascontiguousarray(base)
    _, copied = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    assert copied >= base.nbytes, "tracemalloc must see numpy's copies for this test to mean anything"
    for data in (base[:, :], pd.read_csv(path)):
        tracemalloc.start()
        accelcal.calibrate(data, plan="centrifuge12")
        _, peak = tracemalloc.get_traced_memory()
        tracemalloc.stop()
        assert peak < base.nbytes / 10, f"{peak} bytes traced while reading an array of {base.nbytes}"


def test_dataframe_equals_path(logs):
    path = logs["centrifuge"]
    frame = pd.read_csv(path)
    check_same_calibration(
        accelcal.calibrate(frame, plan="centrifuge12"), accelcal.calibrate(path, plan="centrifuge12")
    )


def test_dataframe_columns_by_name(logs):
    path = logs["centrifuge"]
    frame = pd.read_csv(path).rename(columns={"ux": "a", "uy": "b", "uz": "c"})
    frame["note"] = "text"
    ours = accelcal.calibrate(frame, plan="centrifuge12", columns=["a", "b", "c"])
    check_same_calibration(ours, accelcal.calibrate(path, plan="centrifuge12"))


def test_joint_fit_of_array_and_path_equals_files(cli, logs):
    first, second = logs["centrifuge"], logs["centrifuge_seed2"]
    array = np.loadtxt(second, delimiter=",", skiprows=1)
    ours = accelcal.calibrate([(first, "centrifuge12"), (array, "centrifuge12")])
    theirs = accelcal.Calibration.from_json(cli("calibrate", f"{first}@centrifuge12", f"{second}@centrifuge12", "--json", "-q"))
    assert np.allclose(ours.bias, theirs.bias, rtol=1e-12, atol=0)
    assert np.allclose(ours.matrix, theirs.matrix, rtol=1e-12, atol=0)
    assert np.allclose(ours.k2, theirs.k2, rtol=1e-12, atol=0)


def test_simulate_equals_cli_log(cli, logs):
    # The package's simulator is the CLI's: the same plan and seed give the same samples.
    ours = accelcal.simulate("centrifuge12", seed=1)
    theirs = np.loadtxt(logs["centrifuge"], delimiter=",", skiprows=1)
    assert ours.shape == theirs.shape
    # The CLI writes 6 decimals.
    assert np.max(np.abs(ours - theirs)) <= 5.1e-7


def test_detect_lists_the_plateaus(logs):
    found = accelcal.detect(logs["centrifuge"], plan="centrifuge12")
    assert found["plan"] == "centrifuge12"
    assert len(found["plateaus"]) == 48
    assert {p["set_g"] for p in found["plateaus"]} >= {0.0, 20.0}


def test_plans_and_plan_objects(logs):
    assert accelcal.plans() == ["centrifuge12", "tumble6", "free"]
    plan = accelcal.plan("tumble6", gravity=9.81)
    assert plan.gravity == 9.81 and len(plan.positions) == 6
    again = accelcal.plan(plan.to_toml())
    assert again.to_toml() == plan.to_toml()
    by_object = accelcal.calibrate(logs["centrifuge"], plan=accelcal.plan("centrifuge12"))
    by_name = accelcal.calibrate(logs["centrifuge"], plan="centrifuge12")
    check_same_document(by_object.to_json(), by_name.to_json(), ignore=("plan",))


def test_compensate_inverts_the_model(logs):
    calibration = accelcal.calibrate(logs["centrifuge"], plan="centrifuge12")
    inputs = np.array([[0.0, 0.0, 1.0], [3.5, -2.0, 1.0], [20.0, 0.0, 1.0]])
    # The forward model written out here: U = K·a + U0 + K2 ∘ a².
    outputs = inputs @ calibration.matrix.T + calibration.bias + calibration.k2 * inputs**2
    assert np.allclose(calibration.compensate(outputs), inputs, rtol=0, atol=1e-12)
    assert calibration.compensate(outputs[1]).shape == (3,)
    with pytest.raises(accelcal.AccelcalError, match="temperature"):
        calibration.compensate(outputs, temperature=25.0)
