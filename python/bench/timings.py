#!/usr/bin/env python3
"""Timings of the Python package against Rust and the CLI.

1. **One agent step from Python.** Servicer 1 alone in the hand-written CW plant of
   ``python/examples/agent_in_cw_plant.py``; each call timed on its own (``sense`` includes
   building the ``Measurements``). Compare with
   ``cargo run --release -p rvdock-py --example agent_step_timing`` (the same calls in Rust on
   the same scenario).
2. **A campaign.** ``rvdock.mc(paper-mc, RUNS, seed 1)`` against
   ``rvdock mc scenarios/paper-mc.toml --runs RUNS --seed 1 --no-figures``, alternated
   ``--repeats`` times; the ``runs.csv`` of the two must be identical.

    python python/bench/timings.py [--campaign-runs 1000] [--repeats 1] [--jobs N]
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import rvdock

ROOT = Path(__file__).resolve().parents[2]


def load_cw():
    spec = importlib.util.spec_from_file_location(
        "agent_in_cw_plant", ROOT / "python" / "examples" / "agent_in_cw_plant.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules["agent_in_cw_plant"] = mod
    spec.loader.exec_module(mod)
    return mod


def agent_step(repeats: int) -> None:
    cw = load_cw()
    sc = cw.one_servicer()
    timings: dict[str, list[float]] = {}
    for _ in range(repeats):
        cw.fly(sc, timings)
    print(f"Python agent calls, {len(timings['sense'])} control ticks ({repeats} flights):")
    for name in ("sense", "plan", "command", "applied"):
        v = [x * 1e6 for x in timings[name]]
        print(f"{name:>8}: median {statistics.median(v):7.2f} µs  mean {statistics.fmean(v):7.2f} µs"
              f"  ({len(v)} calls)")


def campaign(runs: int, repeats: int, jobs: int | None) -> None:
    cli = Path(os.environ.get("RVDOCK_BIN", ROOT / "target" / "release" / "rvdock"))
    sc = rvdock.Scenario.from_toml(ROOT / "scenarios" / "paper-mc.toml")
    jobs_arg = ["--jobs", str(jobs)] if jobs else []
    py_s, cli_s = [], []
    with tempfile.TemporaryDirectory() as tmp:
        for r in range(repeats):
            out = Path(tmp) / f"cli{r}"
            t0 = time.perf_counter()
            subprocess.run([str(cli), "mc", str(ROOT / "scenarios" / "paper-mc.toml"), "--runs", str(runs),
                            "--seed", "1", "--out", str(out), "--no-figures", *jobs_arg],
                           check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            cli_s.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            res = rvdock.mc(sc, runs, 1, jobs)
            py_s.append(time.perf_counter() - t0)
            if res.runs_csv() != (out / "runs.csv").read_text():
                raise SystemExit("runs.csv differs between the CLI and the Python package")
            print(f"  repeat {r + 1}: CLI {cli_s[-1]:.1f} s, Python {py_s[-1]:.1f} s "
                  f"({res.jobs} threads; runs.csv identical)")
    print(f"{runs}-run campaign: CLI median {statistics.median(cli_s):.1f} s, "
          f"Python median {statistics.median(py_s):.1f} s")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--agent-repeats", type=int, default=5)
    p.add_argument("--campaign-runs", type=int, default=1000)
    p.add_argument("--repeats", type=int, default=1)
    p.add_argument("--jobs", type=int)
    a = p.parse_args()
    agent_step(a.agent_repeats)
    if a.campaign_runs > 0:
        campaign(a.campaign_runs, a.repeats, a.jobs)


if __name__ == "__main__":
    main()
