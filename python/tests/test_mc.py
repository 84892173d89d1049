"""rvdock.mc against `rvdock mc scenarios/paper-mc.toml --runs 20 --seed 1`."""

import csv
import io
import threading
import time

import numpy as np
import pytest

import rvdock
from conftest import SCENARIOS, read_json

TIMING_META = {"wall_s", "jobs"}


@pytest.fixture(scope="module")
def campaign():
    return rvdock.mc(rvdock.Scenario.from_toml(SCENARIOS / "paper-mc.toml"), runs=20, seed=1)


def test_runs_csv_equals_the_cli(campaign, cli_mc20):
    assert campaign.runs_csv() == (cli_mc20 / "runs.csv").read_text()
    assert len(campaign) == 20


def test_summary_equals_the_cli(campaign, cli_mc20):
    assert campaign.summary == read_json(cli_mc20 / "mc_summary.json")


def test_runs_table_holds_the_csv_values(campaign, cli_mc20):
    rows = list(csv.reader(io.StringIO((cli_mc20 / "runs.csv").read_text())))
    header, rows = rows[0], rows[1:]
    runs = campaign.runs
    assert list(runs) == header
    for c, name in enumerate(header):
        col, cells = runs[name], [r[c] for r in rows]
        assert col.shape == (20,), name
        kind = col.dtype.kind
        if kind == "U":
            assert col.tolist() == cells, name
        elif kind == "b":
            assert col.tolist() == [x == "true" for x in cells], name
        elif kind in "iu":
            assert col.tolist() == [int(x) for x in cells], name
        else:
            want = np.array([float(x) if x else np.nan for x in cells])
            np.testing.assert_array_equal(col, want, err_msg=name)  # shortest round-trip floats
    assert runs["seed"].dtype == np.uint64
    assert runs["docked_all"].dtype == np.bool_


def test_rows_do_not_depend_on_jobs(campaign):
    sc = rvdock.Scenario.from_toml(SCENARIOS / "paper-mc.toml")
    one = rvdock.mc(sc, 20, 1, jobs=1)
    assert one.jobs == 1
    assert one.runs_csv() == campaign.runs_csv()


def test_out_writes_the_campaign_directory(tmp_path, cli_mc20):
    sc = rvdock.Scenario.from_toml(SCENARIOS / "paper-mc.toml")
    r = rvdock.mc(sc, 20, 1, out=tmp_path / "mc")
    for f in ("runs.csv", "mc_summary.json", "scenario.toml"):
        assert (tmp_path / "mc" / f).read_bytes() == (cli_mc20 / f).read_bytes(), f
    meta = read_json(tmp_path / "mc" / "campaign.json")
    want = read_json(cli_mc20 / "campaign.json")
    assert {k: v for k, v in meta.items() if k not in TIMING_META} == {
        k: v for k, v in want.items() if k not in TIMING_META}
    assert r.out == tmp_path / "mc"


def test_to_pandas(campaign):
    pd = pytest.importorskip("pandas")
    df = campaign.to_pandas()
    assert isinstance(df, pd.DataFrame) and df.shape[0] == 20


def test_bad_arguments():
    sc = rvdock.Scenario.paper()
    with pytest.raises(ValueError, match="runs"):
        rvdock.mc(sc, 0, 1)
    with pytest.raises(ValueError, match="jobs"):
        rvdock.mc(sc, 2, 1, jobs=0)
    with pytest.raises(OverflowError, match="seed"):
        rvdock.mc(sc, 2, -1)
    with pytest.raises(TypeError, match="runs"):
        rvdock.mc(sc, "20", 1)
    with pytest.raises(TypeError, match="scenario"):
        rvdock.mc(None, 2, 1)


def test_mc_releases_the_gil():
    sc = rvdock.Scenario.from_toml(SCENARIOS / "paper-mc.toml")
    done = threading.Event()
    wall = {}

    def work():
        # Campaigns back to back for at least 0.5 s, however fast one is on this machine.
        t0 = time.perf_counter()
        wall["campaigns"] = 0
        while wall["campaigns"] == 0 or time.perf_counter() - t0 < 0.5:
            rvdock.mc(sc, 8, 3, jobs=1)
            wall["campaigns"] += 1
        wall["s"] = time.perf_counter() - t0
        done.set()

    th = threading.Thread(target=work)
    ticks = 0
    th.start()
    while not done.is_set():
        time.sleep(0.001)
        ticks += 1
    th.join()
    # Held for each whole campaign, the GIL would let this loop tick only between them.
    assert wall["s"] >= 0.5
    assert ticks > 0.025 * wall["s"] / 0.001
    assert ticks > 20 * wall["campaigns"]
