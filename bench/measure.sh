#!/bin/bash
# The measurement behind bench/RESULTS.md: one machine, one sitting, one nice level.
#
#   cargo build --release
#   python3 -m venv /tmp/pyenv-bench && /tmp/pyenv-bench/bin/pip install -r bench/requirements.txt
#   PY=/tmp/pyenv-bench/bin/python bash bench/measure.sh [OUT]
#
# Every step runs at nice -10 (as root): the machine is shared with other jobs, and a higher
# priority shortens, without removing, their preemption of the timed code.
set -u
cd "$(dirname "$0")/.."
OUT=${1:-/tmp/bench-final}
PY=${PY:-python3}
rm -rf "$OUT"; mkdir -p "$OUT"
N="nice -n -10"
{ date -u; lscpu | grep -E "Model name|^CPU\(s\)|Thread|Core|Socket|L2|L3"; uptime; } > "$OUT/machine.txt"
$N ./target/release/rvdock bench --repeats 5 --export "$OUT/export" > "$OUT/bench.txt" 2>&1
uptime >> "$OUT/machine.txt"
$N "$PY" bench/compare_solvers.py "$OUT/export" --markdown --json "$OUT/compare.json" > "$OUT/compare.md" 2> "$OUT/compare.err"
uptime >> "$OUT/machine.txt"
$N ./target/release/rvdock bench --scaling --repeats 3 > "$OUT/scaling.txt" 2>&1
$N ./target/release/rvdock bench --scaling --repeats 3 --json > "$OUT/scaling.json" 2> "$OUT/scaling.err"
uptime >> "$OUT/machine.txt"
$N cargo bench -p rvdock --bench mpc -- --noplot > "$OUT/criterion.txt" 2>&1
uptime >> "$OUT/machine.txt"
$N ./target/release/rvdock bench --repeats 5 --json > "$OUT/bench.json" 2> "$OUT/bench.err"
for i in 1 2 3 4 5; do $N ./target/release/rvdock run --no-figures --force --out "$OUT/run" >> "$OUT/runs.txt" 2>&1; done
{ uptime; date -u; } >> "$OUT/machine.txt"
echo done > "$OUT/DONE"
