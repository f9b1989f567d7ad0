"""Temperature (issue 19): `calibrate(..., thermal=True)` and `Calibration.compensate(..., temperature=)`
against the CLI's `calibrate --thermal --json` and `compensate` on the same logs.

The multi-temperature log is the CLI's own simulation of a thermal sensor (`simulate --thermal-sensor`),
whose bias rises 1e-4 V/°C by construction: three tumble6 plateau tables at -40, 25 and 85 °C made here
from one detected table, their means shifted by 1e-4 V/°C · (T − 25 °C), calibrated with `--thermal`.
"""

import csv
import json
import subprocess
import warnings

import numpy as np
import pandas as pd
import pytest

import accelcal
from conftest import cli_binary
from helpers import check_same_document

# The bias slope (V/°C) the tables are made with: the truth of the simulated sensor.
SLOPE = 1e-4


@pytest.fixture(scope="module")
def thermal(tmp_path_factory, cli):
    """The thermal sensor's centrifuge12 log at -40, -10, 25, 55 and 85 °C, the same with its temperature
    column renamed, and a log without temperatures."""
    root = tmp_path_factory.mktemp("thermal")
    cli("simulate", "--plan", "tumble6", "--seed", "2", "-o", root / "tumble.csv", "-q")
    cli("detect", root / "tumble.csv", "--plan", "tumble6", "-o", root / "table.csv", "-q")
    with open(root / "table.csv", newline="") as handle:
        rows = list(csv.DictReader(handle))
    tables = []
    for t in (-40.0, 25.0, 85.0):
        path = root / f"table_{t:g}.csv"
        with open(path, "w", newline="") as handle:
            writer = csv.DictWriter(handle, fieldnames=[*rows[0].keys(), "temperature_c"])
            writer.writeheader()
            for row in rows:
                shifted = {k: repr(float(row[k]) + SLOPE * (t - 25.0)) for k in ("ux", "uy", "uz")}
                writer.writerow({**row, **shifted, "temperature_c": repr(t)})
        tables.append(f"{path}@tumble6")
    cli("calibrate", *tables, "--thermal", "-o", root / "sensor.json", "-q")
    log = root / "run.csv"
    cli("simulate", "--plan", "centrifuge12", "--thermal-sensor", root / "sensor.json",
        "--temperature-steps", "-40,-10,25,55,85", "--rate", "200", "--seed", "3", "-o", log, "-q")
    text = log.read_text()
    assert text.startswith("t,ux,uy,uz,temperature_c\n")
    renamed = root / "renamed.csv"
    renamed.write_text(text.replace("temperature_c", "board", 1))
    plain = root / "plain.csv"
    plain.write_text("".join(",".join(line.split(",")[:4]) + "\n" for line in text.splitlines()))
    return {"log": log, "renamed": renamed, "plain": plain, "root": root}


def cli_run(*args):
    """The CLI's exit code, stdout and stderr."""
    done = subprocess.run([str(cli_binary()), *map(str, args)], capture_output=True, text=True)
    return done.returncode, done.stdout, done.stderr


def test_thermal_json_equals_cli(cli, thermal):
    log = thermal["log"]
    check_same_document(accelcal.calibrate(log, thermal=True).to_json(), cli("calibrate", log, "--thermal", "--json", "-q"))
    given = accelcal.calibrate(thermal["renamed"], thermal=True, reference_temperature=20, temperature_column="board")
    expected = cli("calibrate", thermal["renamed"], "--thermal", "--reference-temperature", "20",
                   "--temperature-column", "board", "--json", "-q")
    check_same_document(given.to_json(), expected)
    assert json.loads(expected)["thermal"]["reference_c"] == 20


def test_thermal_property_holds_the_model(thermal):
    cal = accelcal.calibrate(thermal["log"], thermal=True)
    model = cal.thermal
    assert model["reference_c"] == 25 and model["range_c"] == [-40, 85]
    assert model["degrees"] == {"bias": 1, "scale factors": 0, "cross-couplings": 0, "second-order terms": 0}
    slopes = [c for c in model["coefficients"] if c["degree"] == 1]
    assert [c["parameter"] for c in slopes] == ["U0x", "U0y", "U0z"]
    for c in slopes:
        assert abs(c["value"] - SLOPE) < 5 * c["u"] + 1e-9, c
    assert all(p["temperature_c"] in (-40, -10, 25, 55, 85) for p in cal.plateaus)
    assert model["uncertainty"].startswith("type A from the thermal fit"), model["uncertainty"]
    assert accelcal.calibrate(thermal["log"]).thermal is None


def test_dataframe_with_a_temperature_column_equals_cli(cli, thermal):
    frame = pd.read_csv(thermal["log"])
    expected = json.loads(cli("calibrate", thermal["log"], "--thermal", "--json", "-q"))["thermal"]
    check_same_document(json.loads(accelcal.calibrate(frame, thermal=True).to_json())["thermal"], expected)


def test_compensate_follows_each_rows_temperature_as_the_cli(thermal):
    root = thermal["root"]
    cal = accelcal.calibrate(thermal["log"], thermal=True)
    (root / "cal.json").write_text(cal.to_json())
    code, _, stderr = cli_run("compensate", root / "cal.json", thermal["log"], "-o", root / "out.csv", "-q")
    assert code == 0, stderr
    expected = np.loadtxt(root / "out.csv", delimiter=",", skiprows=1)[:, 1:]
    samples = np.loadtxt(thermal["log"], delimiter=",", skiprows=1)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        got = cal.compensate(samples[:, 1:4], temperature=samples[:, 4])
    np.testing.assert_allclose(got, expected, rtol=1e-12, atol=1e-12)
    # One temperature for a log without a column: the CLI's --temperature.
    code, _, stderr = cli_run("compensate", root / "cal.json", thermal["plain"], "-o", root / "plain_out.csv",
                              "--temperature", "30", "-q")
    assert code == 0, stderr
    expected = np.loadtxt(root / "plain_out.csv", delimiter=",", skiprows=1)[:, 1:]
    plain = np.loadtxt(thermal["plain"], delimiter=",", skiprows=1)
    np.testing.assert_allclose(cal.compensate(plain[:, 1:4], temperature=30), expected, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(cal.compensate(plain[0, 1:4], temperature=30), expected[0], rtol=1e-12, atol=1e-12)


def test_rows_outside_the_range_are_warned_about_with_the_clis_count(thermal):
    root = thermal["root"]
    cal = accelcal.calibrate(thermal["log"], thermal=True)
    (root / "cal.json").write_text(cal.to_json())
    plain = np.loadtxt(thermal["plain"], delimiter=",", skiprows=1)[:, 1:4]
    code, _, stderr = cli_run("compensate", root / "cal.json", thermal["plain"], "-o", root / "hot.csv",
                              "--temperature", "110")
    assert code == 0, stderr
    with pytest.warns(UserWarning) as caught:
        cal.compensate(plain, temperature=110.0)
    message = str(caught[0].message)
    assert message.startswith(f"{len(plain)} of {len(plain)} samples lie outside the calibrated temperature range -40 to 85")
    assert message in stderr
    temperatures = np.where(np.arange(len(plain)) < 30, 110.0, 25.0)
    with pytest.warns(UserWarning, match=f"^30 of {len(plain)} samples lie outside"):
        cal.compensate(plain, temperature=temperatures)


def test_refusals_name_the_keyword(thermal):
    cal = accelcal.calibrate(thermal["log"], thermal=True)
    plain = np.loadtxt(thermal["plain"], delimiter=",", skiprows=1, max_rows=2000)[:, 1:4]
    with pytest.raises(accelcal.AccelcalError, match="temperature="):
        cal.compensate(plain)
    with pytest.raises(accelcal.AccelcalError, match="no thermal model"):
        accelcal.calibrate(thermal["log"]).compensate(plain, temperature=25)
    with pytest.raises(accelcal.AccelcalError, match="3 values for 2000 rows"):
        cal.compensate(plain, temperature=[20, 25, 30])
    with pytest.raises(accelcal.AccelcalError, match="row 1: NaN is not a finite number"):
        cal.compensate(plain[:3], temperature=[20, np.nan, 30])
    with pytest.raises(accelcal.AccelcalError, match="temperature"):
        cal.compensate(plain, temperature=-500)
    # A thermal fit needs a temperature on every plateau; a bad T_ref is named.
    with pytest.raises(accelcal.AccelcalError, match="temperature_column"):
        accelcal.calibrate(thermal["plain"], thermal=True)
    with pytest.raises(accelcal.AccelcalError, match="reference_temperature"):
        accelcal.calibrate(thermal["log"], thermal=True, reference_temperature=-500)
    with pytest.raises(accelcal.AccelcalError, match="thermal: expected a bool"):
        accelcal.calibrate(thermal["log"], thermal="yes")


def test_exports_of_a_thermal_calibration_carry_or_refuse_the_model(thermal):
    # imucal's JSON has no temperature terms: refused, naming the calibration JSON to use instead.
    cal = accelcal.calibrate(thermal["log"], thermal=True)
    with pytest.raises(accelcal.AccelcalError, match="no temperature terms"):
        cal.to_imucal()
    # The report and the certificate show the thermal section and its figure.
    for html in (cal.report(), cal.certificate(meta={"serial": "T1", "date": "2026-12-22"})):
        assert "Temperature: the thermal model" in html
    assert 'data-figure="thermal"' in cal.report()
    # Without --thermal the same log still exports to imucal.
    assert json.loads(accelcal.calibrate(thermal["log"], model="linear").to_imucal())
