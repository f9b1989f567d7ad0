"""Shared fixtures: the CLI binary built by cargo, and logs it simulates (an independent front end).

The CLI is `ACCELCAL_CLI` when set (``cargo xtask test`` sets it), else target/release/accelcal or
target/debug/accelcal of this repository. A missing binary fails the tests: it is never a skip.
"""

import os
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
IMUCAL_SESSION = REPO / "tests" / "data" / "imucal" / "annotated_session.csv"
IMUCAL_CALIBRATION = REPO / "tests" / "data" / "imucal" / "example_cal.json"


def cli_binary() -> Path:
    given = os.environ.get("ACCELCAL_CLI")
    candidates = [Path(given)] if given else [REPO / "target" / p / "accelcal" for p in ("release", "debug")]
    for candidate in candidates:
        if candidate.is_file():
            return candidate
    pytest.fail(f"no accelcal CLI binary at {', '.join(map(str, candidates))}: run `cargo build -p accelcal-cli`")


@pytest.fixture(scope="session")
def cli():
    """Runs the CLI; returns its stdout, failing with its stderr when it exits non-zero."""
    binary = cli_binary()

    def run(*args):
        done = subprocess.run([str(binary), *map(str, args)], capture_output=True, text=True)
        if done.returncode != 0:
            pytest.fail(f"accelcal {' '.join(map(str, args))} failed: {done.stderr}")
        return done.stdout

    return run


@pytest.fixture(scope="session")
def logs(tmp_path_factory, cli):
    """Raw logs simulated by the CLI: a centrifuge12 campaign (with time, and without at 1000 Hz), a
    second one with another seed, a tumble6 session, a hand-held (free) session, and the plateau table the CLI detects in the first."""
    root = tmp_path_factory.mktemp("logs")
    paths = {
        "centrifuge": root / "centrifuge12.csv",
        "centrifuge_seed2": root / "centrifuge12_seed2.csv",
        "no_time": root / "centrifuge12_no_time.csv",
        "tumble": root / "tumble6.csv",
        "handheld": root / "free.csv",
        "table": root / "plateaus.csv",
    }
    cli("simulate", "--plan", "centrifuge12", "-o", paths["centrifuge"], "-q")
    cli("simulate", "--plan", "centrifuge12", "--seed", "2", "-o", paths["centrifuge_seed2"], "-q")
    cli("simulate", "--plan", "centrifuge12", "--no-time", "-o", paths["no_time"], "-q")
    cli("simulate", "--plan", "tumble6", "-o", paths["tumble"], "-q")
    cli("simulate", "--plan", "free", "-o", paths["handheld"], "-q")
    cli("detect", paths["centrifuge"], "--plan", "centrifuge12", "-o", paths["table"], "-q")
    return paths
