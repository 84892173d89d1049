"""rvdock.run against the CLI's own run of the paper scenario."""

import csv
import json
import threading
import time

import numpy as np
import pytest

import rvdock
from conftest import read_json, without_timings

# Columns that are wall-clock timings.
TIMING_COLUMNS = {"solve_us"}


@pytest.fixture(scope="module")
def paper():
    return rvdock.run(rvdock.Scenario.paper())


def half_unit(cell: str) -> float:
    """Half a unit in the last digit the CSV cell was printed with."""
    mant, _, exp = cell.lower().partition("e")
    digits = len(mant.partition(".")[2])
    return 0.5 * 10.0 ** (int(exp or 0) - digits)


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], rows[1:]


def test_summary_equals_the_cli(paper, cli_paper_run):
    want = without_timings(read_json(cli_paper_run / "summary.json"))
    assert without_timings(paper.summary) == want
    assert without_timings(json.loads(paper.summary_json())) == want
    assert paper.summary["docked_all"] is True


@pytest.mark.parametrize("table, file", [("trajectory", "trajectory.csv"), ("target", "target.csv")])
def test_tables_equal_the_cli_files(paper, cli_paper_run, table, file):
    header, rows = read_csv(cli_paper_run / file)
    got = getattr(paper, table)
    assert list(got) == header
    assert list(got) == (rvdock.TRAJECTORY_COLUMNS if table == "trajectory" else rvdock.TARGET_COLUMNS)
    for c, name in enumerate(header):
        col = got[name]
        assert isinstance(col, np.ndarray) and col.shape == (len(rows),), name
        if name in TIMING_COLUMNS:
            continue
        cells = [r[c] for r in rows]
        if col.dtype.kind == "U":
            assert col.tolist() == cells, name
        elif col.dtype.kind == "i":
            assert col.tolist() == [int(x) for x in cells], name
        else:
            # The full-precision value rounds to what the CSV printed; an empty cell (a
            # navigation sigma without a filter) is NaN.
            for k, (x, cell) in enumerate(zip(col, cells)):
                want = float(cell) if cell else float("nan")
                if np.isnan(want):
                    assert np.isnan(x), (name, k)
                else:
                    assert abs(x - want) <= half_unit(cell) * (1 + 1e-9) + 1e-300, (name, k, x, cell)


def test_out_writes_the_run_directory(tmp_path, cli_paper_run):
    out = tmp_path / "run"
    r = rvdock.run(rvdock.Scenario.paper(), out=out)
    assert r.out == out
    for f in ("summary.json", "trajectory.csv", "target.csv", "scenario.toml"):
        assert (out / f).is_file(), f
    assert (out / "target.csv").read_bytes() == (cli_paper_run / "target.csv").read_bytes()
    assert (out / "scenario.toml").read_text() == (cli_paper_run / "scenario.toml").read_text()
    assert without_timings(read_json(out / "summary.json")) == without_timings(
        read_json(cli_paper_run / "summary.json"))
    # A non-empty directory is refused unless force=True, as the CLI refuses it.
    with pytest.raises(ValueError, match="out:"):
        rvdock.run(rvdock.Scenario.paper(), out=out)
    rvdock.run(rvdock.Scenario.paper(), out=out, force=True)


def test_a_changed_scenario_runs_as_changed():
    sc = rvdock.Scenario.paper()
    sc["sim.duration_s"] = 2.0
    r = rvdock.run(sc)
    assert r.trajectory["t_s"].max() == pytest.approx(2.0)
    assert len(r.target["t_s"]) == 21


def test_to_pandas(paper):
    pd = pytest.importorskip("pandas")
    df = paper.to_pandas()
    assert isinstance(df, pd.DataFrame)
    assert list(df.columns) == rvdock.TRAJECTORY_COLUMNS and len(df) == 3 * 401
    assert list(paper.to_pandas("target").columns) == rvdock.TARGET_COLUMNS
    with pytest.raises(ValueError, match="table"):
        paper.to_pandas("nothing")


def test_plot_is_not_available_yet(paper, tmp_path):
    with pytest.raises(NotImplementedError, match="rvdock plot"):
        paper.plot(tmp_path)


def test_bad_arguments():
    with pytest.raises(TypeError, match="scenario"):
        rvdock.run("scenarios/paper.toml")
    with pytest.raises(TypeError, match="out"):
        rvdock.run(rvdock.Scenario.paper(), out=3.5)


def test_run_releases_the_gil():
    """Python code keeps running in another thread while a run simulates."""
    sc = rvdock.Scenario.paper()
    sc["sim.duration_s"] = 200.0
    done = threading.Event()
    result = {}

    def work():
        # Runs back to back for at least 0.5 s, however fast one run is on this machine.
        t0 = time.perf_counter()
        runs = 0
        while runs == 0 or time.perf_counter() - t0 < 0.5:
            rvdock.run(sc)
            runs += 1
        result["wall_s"] = time.perf_counter() - t0
        result["runs"] = runs
        done.set()

    th = threading.Thread(target=work)
    ticks = 0
    th.start()
    while not done.is_set():
        time.sleep(0.001)
        ticks += 1
    th.join()
    # With the GIL held for each whole run this loop could advance only between runs, a
    # few ticks per run; released, it ticks all along (at most once per millisecond).
    assert result["wall_s"] >= 0.5
    assert ticks > 0.025 * result["wall_s"] / 0.001
    assert ticks > 20 * result["runs"]
