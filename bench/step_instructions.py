#!/usr/bin/env python3
"""Instructions per call of one rvdock function over a whole run, from callgrind.

    python3 bench/step_instructions.py [--bin target/release/rvdock]
        [--function rvdock::control::mpc::Mpc::step] [--json] -- ARGS...

runs `BIN ARGS` under `valgrind --tool=callgrind`, counting only inside FUNCTION (and what it
calls) and writing one profile after each of its calls, then prints the distribution of the
instructions per call: the median, p90, p99, the largest, the mean, and the first calls (the
cold starts). `{out}` in ARGS is replaced by a fresh directory, removed afterwards. The count
does not depend on the machine's load or clock, so it compares builds and sittings that
timings on a shared machine cannot, and it is the operation budget a flight processor has to
meet. For example, the MPC step of the paper run and the navigation filter of the campaign
scenario:

    python3 bench/step_instructions.py -- run --no-figures --no-animation -q --out {out}
    python3 bench/step_instructions.py --function rvdock::agent::filter::NavFilter::propagate -- \\
        run scenarios/paper-mc.toml --no-figures --no-animation -q --out {out}

Needs valgrind (Debian: `apt-get install valgrind`); a run takes about 50 times its normal time.
"""

import argparse
import glob
import json
import math
import os
import shutil
import statistics
import subprocess
import sys
import tempfile


def quantile(sorted_values, q):
    """The value at rank ceil(q n) of n sorted values (the nearest-rank quantile)."""
    n = len(sorted_values)
    return sorted_values[max(1, min(n, math.ceil(q * n))) - 1]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--bin", default="target/release/rvdock", help="the rvdock binary")
    parser.add_argument(
        "--function",
        default="rvdock::control::mpc::Mpc::step",
        help="the function whose calls are counted (a symbol as callgrind names it)",
    )
    parser.add_argument("--first", type=int, default=6, help="how many first calls to list")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    argv = sys.argv[1:]
    if "--" not in argv:
        parser.error("give the rvdock arguments after --")
    split = argv.index("--")
    opts = parser.parse_args(argv[:split])
    args = argv[split + 1 :]
    if shutil.which("valgrind") is None:
        print("step_instructions: valgrind not found (Debian: apt-get install valgrind)", file=sys.stderr)
        return 2
    if not os.access(opts.bin, os.X_OK):
        print(f"step_instructions: {opts.bin}: not an executable (cargo build --release)", file=sys.stderr)
        return 2

    work = tempfile.mkdtemp(prefix="rvdock-steps-")
    try:
        out = os.path.join(work, "run")
        cmd = [
            "valgrind",
            "--tool=callgrind",
            "--collect-atstart=no",
            f"--toggle-collect={opts.function}",
            f"--dump-after={opts.function}",
            f"--callgrind-out-file={os.path.join(work, 'cg')}",
            opts.bin,
            *[a.replace("{out}", out) for a in args],
        ]
        proc = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        if proc.returncode != 0:
            sys.stderr.write(proc.stderr[-2000:])
            print(f"step_instructions: the run failed (exit {proc.returncode})", file=sys.stderr)
            return 1
        calls = []
        for path in glob.glob(os.path.join(work, "cg.*")):
            # One dump per call, numbered from 1 in call order.
            index = int(path.rsplit(".", 1)[1])
            with open(path) as f:
                for line in f:
                    if line.startswith("summary:"):
                        calls.append((index, int(line.split()[1])))
                        break
        calls.sort()
        counts = [c for _, c in calls]
    finally:
        shutil.rmtree(work, ignore_errors=True)
    if not counts:
        print(f"step_instructions: {opts.function} was never called", file=sys.stderr)
        return 1

    ranked = sorted(counts)
    figures = {
        "function": opts.function,
        "args": args,
        "calls": len(counts),
        "median": quantile(ranked, 0.5),
        "p90": quantile(ranked, 0.9),
        "p99": quantile(ranked, 0.99),
        "max": ranked[-1],
        "mean": statistics.fmean(counts),
        "total": sum(counts),
        "first": counts[: opts.first],
        # The calls in four equal parts of the run, in call order: where the work sits.
        "quarters_median": [
            statistics.median(counts[q * len(counts) // 4 : (q + 1) * len(counts) // 4] or [0])
            for q in range(4)
        ],
    }
    if opts.json:
        print(json.dumps(figures))
        return 0
    print(f"{opts.function}: {figures['calls']} calls, instructions per call (x86-64, callgrind)")
    print(
        f"  median {figures['median']:,}  p90 {figures['p90']:,}  p99 {figures['p99']:,}  "
        f"max {figures['max']:,}  mean {figures['mean']:,.0f}  total {figures['total']:,}"
    )
    print("  first calls: " + ", ".join(f"{c:,}" for c in figures["first"]))
    print(
        "  median by quarter of the run: "
        + ", ".join(f"{c:,.0f}" for c in figures["quarters_median"])
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
