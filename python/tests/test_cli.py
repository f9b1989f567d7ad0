"""A path gives the CLI's calibration JSON: the package reads files with the CLI's own code and the
core makes the record, so `to_json()` equals `accelcal calibrate ... --json` (numbers to 1e-12
relative, identical keys; in fact byte for byte)."""

import accelcal
from helpers import check_same_document


def check_like_cli(cli, cli_args, **python_args):
    data = python_args.pop("data")
    ours = accelcal.calibrate(data, **python_args).to_json()
    theirs = cli("calibrate", *cli_args, "--json", "-q")
    check_same_document(ours, theirs)
    assert ours == theirs
    return ours


def test_raw_centrifuge_log_equals_cli(cli, logs):
    path = logs["centrifuge"]
    check_like_cli(cli, [path, "--plan", "centrifuge12"], data=str(path), plan="centrifuge12")


def test_path_objects_and_recognised_plan_equal_cli(cli, logs):
    # No plan: both recognise it from the data (tumble6 for a static six-position session).
    path = logs["tumble"]
    text = check_like_cli(cli, [path], data=path)
    assert '"plan_choice"' in text


def test_handheld_ellipsoid_fit_equals_cli(cli, logs):
    path = logs["handheld"]
    check_like_cli(cli, [path, "--plan", "free", "--method", "ellipsoid"], data=path, plan="free", method="ellipsoid")


def test_plateau_table_equals_cli(cli, logs):
    path = logs["table"]
    check_like_cli(cli, [path, "--plan", "centrifuge12", "--method", "paper"], data=path, plan="centrifuge12", method="paper")


def test_options_map_to_the_cli_flags(cli, logs):
    path = logs["centrifuge"]
    check_like_cli(
        cli,
        [path, "--plan", "centrifuge12", "--model", "linear", "--unit", "mV", "--exclude", "1:20",
         "--meta", "serial=A-17", "--meta", "operator=R. Doe", "--outlier-threshold", "0", "--settle", "0.5"],
        data=path, plan="centrifuge12", model="linear", unit="mV", exclude=["1:20"],
        meta={"serial": "A-17", "operator": "R. Doe"}, outlier_threshold=0, settle=0.5,
    )


def test_labelled_imucal_session_equals_cli(cli):
    from conftest import IMUCAL_SESSION

    check_like_cli(
        cli, [IMUCAL_SESSION, "--label", "part", "--method", "ferraris", "--gravity", "9.81", "--unit", "a.u."],
        data=IMUCAL_SESSION, label="part", method="ferraris", gravity=9.81, unit="a.u.",
    )


def test_joint_fit_equals_cli(cli, logs):
    first, second = logs["centrifuge"], logs["centrifuge_seed2"]
    check_like_cli(
        cli, [f"{first}@centrifuge12", f"{second}@centrifuge12"],
        data=[(first, "centrifuge12"), (second, "centrifuge12")],
    )


def test_json_reads_back(logs):
    calibration = accelcal.calibrate(logs["centrifuge"], plan="centrifuge12")
    again = accelcal.Calibration.from_json(calibration.to_json())
    assert again.to_json() == calibration.to_json()
    assert (again.bias == calibration.bias).all() and (again.matrix == calibration.matrix).all()


def test_white_noise_type_a_equals_cli_and_drops_batch_means(cli, tmp_path):
    # A low-pass filtered logger: batch means find correlated noise, and the keyword sets them aside
    # for s/sqrt(n) as the CLI's flag does.
    path = tmp_path / "filtered.csv"
    cli("simulate", "--plan", "tumble6", "--low-pass", "0.9", "-o", path, "-q")
    honest = check_like_cli(cli, [path, "--plan", "tumble6"], data=path, plan="tumble6")
    naive = check_like_cli(
        cli, [path, "--plan", "tumble6", "--white-noise-type-a"], data=path, plan="tumble6", white_noise_type_a=True
    )
    assert '"mean_variance"' in honest
    assert '"mean_variance"' not in naive
