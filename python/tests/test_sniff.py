"""The core's shared sniffing cases (tests/data/sniff.json): Python takes the CLI's and the page's
decision for each kind and each near miss."""

import json
import pathlib

import pytest

import accelcal

CASES = json.loads((pathlib.Path(__file__).parents[2] / "tests" / "data" / "sniff.json").read_text("utf-8"))


@pytest.mark.parametrize("case", CASES, ids=[c["what"] for c in CASES])
def test_python_sniffs_as_the_core_does(case):
    head = case["text"].encode("utf-8")
    if case["kind"] is None:
        with pytest.raises(accelcal.AccelcalError):
            accelcal.sniff(case["name"], head, case["label"])
    else:
        assert accelcal.sniff(case["name"], head, case["label"])["kind"] == case["kind"]


def test_plan_text_is_told_from_a_name_by_the_same_rule():
    text = accelcal.plan("centrifuge12").to_toml()
    assert accelcal.plan(text).name == "centrifuge12"
    assert accelcal.sniff("imucal.csv", b"part,samples,acc_x,acc_y,acc_z\n")["label"] == "part"
