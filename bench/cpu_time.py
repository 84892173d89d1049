#!/usr/bin/env python3
"""The CPU time of whole rvdock processes, several builds alternated run by run.

    python3 bench/cpu_time.py [--repeats 10] BIN... -- ARGS...

runs `BIN ARGS` for every BIN in turn, `--repeats` times, and prints, per build, the minimum
and the median of the process's user + system CPU time (from `wait4`, so the children's
time counts too) and of its wall time. `{out}` in ARGS is replaced by a fresh empty
directory for each run, removed afterwards. Alternating the builds spreads a change of the
machine's speed over all of them instead of charging it to one. For example, the whole paper
run of two builds:

    python3 bench/cpu_time.py --repeats 20 /tmp/rvdock-old target/release/rvdock -- \\
        run --no-figures --no-animation -q --out {out}
"""

import argparse
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=10, help="runs per build (default 10)")
    parser.add_argument("bins", nargs="+", help="the builds, then -- and their arguments")
    argv = sys.argv[1:]
    if "--" not in argv:
        parser.error("give the arguments after --")
    split = argv.index("--")
    opts = parser.parse_args(argv[:split])
    args = argv[split + 1 :]
    if opts.repeats < 1:
        parser.error("--repeats must be at least 1")
    cpu = {b: [] for b in opts.bins}
    wall = {b: [] for b in opts.bins}
    for _ in range(opts.repeats):
        for b in opts.bins:
            out = tempfile.mkdtemp(prefix="rvdock-cpu-")
            try:
                cmd = [b] + [a.replace("{out}", out) for a in args]
                t0 = time.perf_counter()
                proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL)
                _, status, usage = os.wait4(proc.pid, 0)
                wall[b].append(time.perf_counter() - t0)
                code = os.waitstatus_to_exitcode(status)
                if code != 0:
                    print(f"{' '.join(cmd)}: exit status {code}", file=sys.stderr)
                    return 1
                cpu[b].append(usage.ru_utime + usage.ru_stime)
            finally:
                shutil.rmtree(out, ignore_errors=True)
    width = max(len(b) for b in opts.bins)
    print(f"{'build':<{width}}  CPU min  CPU median  wall min  wall median  (ms, {opts.repeats} runs each)")
    for b in opts.bins:
        c, w = cpu[b], wall[b]
        print(
            f"{b:<{width}}  {min(c) * 1e3:7.1f}  {statistics.median(c) * 1e3:10.1f}"
            f"  {min(w) * 1e3:8.1f}  {statistics.median(w) * 1e3:11.1f}"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
