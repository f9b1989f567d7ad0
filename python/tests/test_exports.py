"""The exports are the core's, as the CLI writes them: the HTML report, the certificate and imucal's
JSON of the same input and options are the CLI's files, byte for byte."""

import numpy as np

import accelcal


def test_report_and_certificate_equal_the_cli_files(cli, logs, tmp_path):
    path = logs["centrifuge"]
    meta = {"serial": "A-17", "operator": "R. Doe"}
    cli(
        "calibrate", path, "--plan", "centrifuge12", "--model", "linear", "-q",
        "--report", tmp_path / "cli_report.html", "--certificate", tmp_path / "cli_certificate.html",
        "--imucal", tmp_path / "cli_imucal.json", "--meta", "serial=A-17", "--meta", "operator=R. Doe",
    )
    calibration = accelcal.calibrate(path, plan="centrifuge12", model="linear", meta=meta)
    calibration.report(tmp_path / "report.html")
    assert (tmp_path / "report.html").read_text() == (tmp_path / "cli_report.html").read_text()
    assert calibration.certificate() == (tmp_path / "cli_certificate.html").read_text()
    assert calibration.to_imucal() == (tmp_path / "cli_imucal.json").read_text()


def test_certificate_meta_adds_to_the_calibration(logs):
    calibration = accelcal.calibrate(logs["table"], plan="centrifuge12")
    text = calibration.certificate(meta={"serial": "B-9"})
    assert "B-9" in text and "B-9" not in calibration.certificate()


def test_repr_html_lists_every_parameter(logs):
    calibration = accelcal.calibrate(logs["centrifuge"], plan="centrifuge12")
    html = calibration._repr_html_()
    assert html.count("<tr>") == 1 + 15
    for name in calibration.u:
        assert f"<td>{name}</td>" in html


def test_properties_agree_with_the_json(logs):
    import json

    calibration = accelcal.calibrate(logs["centrifuge"], plan="centrifuge12")
    document = json.loads(calibration.to_json())
    assert np.array_equal(calibration.bias, document["bias"])
    assert np.array_equal(calibration.matrix, document["matrix"])
    assert np.array_equal(calibration.k2, document["second_order"])
    assert np.array_equal(calibration.covariance, document["covariance"])
    assert calibration.parameter_names == document["parameter_names"]
    assert calibration.fit == document["fit"]
    assert calibration.budget["uncertainty_scope"] == document["uncertainty_scope"]
    assert calibration.budget["uncertainty_budget"] == document["uncertainty_budget"]
    assert calibration.model == document["model"] and calibration.method == document["method"]
    # The standard uncertainties are the covariance's diagonal.
    diagonal = dict(zip(calibration.parameter_names, np.sqrt(np.diag(calibration.covariance))))
    assert all(np.isclose(calibration.u[name], diagonal[name], rtol=1e-12) for name in calibration.u)
