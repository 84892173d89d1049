"""Shared fixtures: the repository, the rvdock CLI (the oracle the package must agree with)."""

import json
import os
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SCENARIOS = ROOT / "scenarios"

# Fields of summary.json and mc_summary.json that are wall-clock timings (they differ between
# any two runs); scripts/golden.py removes the same ones.
TIMING_SUMMARY = {"wall_s"}
TIMING_MPC = {"solve_us_median", "solve_us_p99", "solve_us_max", "assembly_us_median"}


def without_timings(summary: dict) -> dict:
    s = {k: v for k, v in summary.items() if k not in TIMING_SUMMARY}
    if "mpc" in s:
        s["mpc"] = {k: v for k, v in s["mpc"].items() if k not in TIMING_MPC}
    return s


@pytest.fixture(scope="session")
def cli() -> Path:
    """The rvdock binary (RVDOCK_BIN, or target/release/rvdock: `cargo build --release -p rvdock-cli`)."""
    path = Path(os.environ.get("RVDOCK_BIN", ROOT / "target" / "release" / "rvdock"))
    if not path.is_file():
        pytest.fail(f"{path} is missing: build it with `cargo build --release -p rvdock-cli`")
    return path


@pytest.fixture(scope="session")
def cli_paper_run(cli, tmp_path_factory) -> Path:
    """`rvdock run --out DIR --no-figures` of the paper scenario."""
    out = tmp_path_factory.mktemp("cli") / "paper"
    subprocess.run([str(cli), "run", "--out", str(out), "--no-figures"], check=True,
                   stdout=subprocess.DEVNULL)
    return out


@pytest.fixture(scope="session")
def cli_mc20(cli, tmp_path_factory) -> Path:
    """`rvdock mc scenarios/paper-mc.toml --runs 20 --seed 1 --no-figures`."""
    out = tmp_path_factory.mktemp("cli") / "mc20"
    subprocess.run([str(cli), "mc", str(SCENARIOS / "paper-mc.toml"), "--runs", "20", "--seed", "1",
                    "--out", str(out), "--no-figures"], check=True,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return out


def read_json(path: Path) -> dict:
    with open(path) as f:
        return json.load(f)
