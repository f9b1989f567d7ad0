"""imucal interoperability, both ways (imucal 2.6, mad-lab-fau/imucal, MIT): its labelled session as a
DataFrame with `label="part"` and method ferraris gives imucal's own FerrarisCalibration result, and
`to_imucal()` loads in imucal, whose `calibrate` then gives accelcal's `compensate`.

imucal's accelerometer model: acc = R_a⁻¹ K_a⁻¹ (raw − b_a) in m/s², so accelcal's output-per-g matrix
is K_a R_a · g and its bias b_a (tests/data/imucal/README.md)."""

import json

import numpy as np
import pandas as pd
import pytest
from imucal import FerrarisCalibration, ferraris_regions_from_df
from imucal.management import load_calibration_info

import accelcal
from conftest import IMUCAL_CALIBRATION, IMUCAL_SESSION

GRAVITY = 9.81
SAMPLING_RATE_HZ = 204.8


@pytest.fixture(scope="module")
def session():
    return pd.read_csv(IMUCAL_SESSION)


@pytest.fixture(scope="module")
def ours(session):
    return accelcal.calibrate(session, label="part", method="ferraris", gravity=GRAVITY, unit="a.u.")


@pytest.fixture(scope="module")
def imucal_result(session):
    regions = ferraris_regions_from_df(session.set_index("part"))
    return FerrarisCalibration(grav=GRAVITY).compute(
        regions, sampling_rate_hz=SAMPLING_RATE_HZ, from_acc_unit="a.u.", from_gyr_unit="a.u."
    )


def check_close(actual, expected, rel=1e-9):
    actual, expected = np.asarray(actual), np.asarray(expected)
    scale = np.max(np.abs(expected))
    assert np.max(np.abs(actual - expected)) <= rel * scale, f"{actual} != {expected}"


def test_dataframe_session_equals_imucal(ours, imucal_result):
    assert ours.plan == "tumble6" and ours.method == "ferraris"
    check_close(ours.bias, imucal_result.b_a)
    check_close(ours.matrix, imucal_result.K_a @ imucal_result.R_a * GRAVITY)


def test_dataframe_session_equals_imucal_file(ours):
    stored = json.loads(IMUCAL_CALIBRATION.read_text())
    check_close(ours.bias, stored["b_a"])
    check_close(ours.matrix, np.array(stored["K_a"]) @ np.array(stored["R_a"]) * GRAVITY)


def test_to_imucal_loads_and_calibrates_like_compensate(ours, session, tmp_path):
    path = tmp_path / "accelcal_cal.json"
    path.write_text(ours.to_imucal())
    info = load_calibration_info(path)
    acc = session[["acc_x", "acc_y", "acc_z"]].to_numpy(dtype=float)
    gyr = session[["gyr_x", "gyr_y", "gyr_z"]].to_numpy(dtype=float)
    imucal_acc, _ = info.calibrate(acc, gyr, "a.u.", "a.u.")
    check_close(ours.compensate(acc) * GRAVITY, imucal_acc)


def test_quadratic_model_refuses_imucal_export(logs):
    quadratic = accelcal.calibrate(logs["centrifuge"], plan="centrifuge12", model="quadratic")
    with pytest.raises(accelcal.AccelcalError, match="second-order"):
        quadratic.to_imucal()
