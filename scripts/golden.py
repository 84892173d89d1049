#!/usr/bin/env python3
"""Regression fingerprints of rvdock's outputs, with every timing field removed.

    scripts/golden.py record   # write scripts/golden.json from the current build
    scripts/golden.py check    # compare the current build with scripts/golden.json

Each entry is a SHA-256 of one output file of one run: `trajectory.csv` without its
`solve_us` column, `target.csv`, `summary.json` without `wall_s` and the MPC timing
quantiles, and the `runs.csv` of a 20-run `paper-mc` campaign. A refactoring must leave every
fingerprint unchanged; a change of behaviour changes them and says so.
"""
import csv, hashlib, io, json, os, subprocess, sys, tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BIN = os.environ.get("RVDOCK", os.path.join(ROOT, "target", "release", "rvdock"))
TIMING_SUMMARY = {"wall_s"}
TIMING_MPC = {"solve_us_median", "solve_us_p99", "solve_us_max", "assembly_us_median"}
TIMING_COLUMNS = {"solve_us", "plan_us", "assembly_us"}
# `GOLDEN_IGNORE=key,column,...` leaves new keys and columns out, to show that a change only
# added them (every old fingerprint then still matches).
IGNORE = set(filter(None, os.environ.get("GOLDEN_IGNORE", "").split(",")))


def ignored(name):
    return name in IGNORE or any(name.endswith("_" + i) and name[0] == "s" for i in IGNORE)


def sha(b):
    return hashlib.sha256(b).hexdigest()


def trajectory(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    keep = [i for i, h in enumerate(rows[0]) if h not in TIMING_COLUMNS and not ignored(h)]
    out = io.StringIO()
    w = csv.writer(out, lineterminator="\n")
    for r in rows:
        w.writerow([r[i] for i in keep])
    return out.getvalue().encode()


def summary(path):
    with open(path) as f:
        s = json.load(f)
    for k in TIMING_SUMMARY:
        s.pop(k, None)
    for k in TIMING_MPC:
        s.get("mpc", {}).pop(k, None)

    def strip(v):
        if isinstance(v, dict):
            return {k: strip(x) for k, x in v.items() if k not in IGNORE}
        if isinstance(v, list):
            return [strip(x) for x in v]
        return v

    return json.dumps(strip(s), sort_keys=True).encode()


def run_case(name, scenario, tmp):
    out = os.path.join(tmp, name)
    cmd = [BIN, "run"] + ([scenario] if scenario else []) + ["--out", out, "--no-figures"]
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    return {
        f"{name}/trajectory.csv": sha(trajectory(os.path.join(out, "trajectory.csv"))),
        f"{name}/target.csv": sha(trajectory(os.path.join(out, "target.csv"))),
        f"{name}/summary.json": sha(summary(os.path.join(out, "summary.json"))),
    }


def fingerprints():
    res = {}
    with tempfile.TemporaryDirectory() as tmp:
        res.update(run_case("paper", None, tmp))
        faults = os.path.join(ROOT, "scenarios", "faults")
        for f in sorted(os.listdir(faults)):
            if f.endswith(".toml"):
                res.update(run_case("faults-" + f[:-5], os.path.join(faults, f), tmp))
        out = os.path.join(tmp, "mc")
        subprocess.run(
            [BIN, "mc", os.path.join(ROOT, "scenarios", "paper-mc.toml"), "--runs", "20",
             "--seed", "1", "--out", out, "--no-figures"],
            check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        res["paper-mc-20/runs.csv"] = sha(trajectory(os.path.join(out, "runs.csv")))
    return res


def main():
    mode = sys.argv[1] if len(sys.argv) > 1 else "check"
    path = os.path.join(ROOT, "scripts", "golden.json")
    now = fingerprints()
    if mode == "record":
        with open(path, "w") as f:
            json.dump(now, f, indent=1, sort_keys=True)
            f.write("\n")
        print(f"recorded {len(now)} fingerprints in {path}")
        return 0
    want = json.load(open(path))
    bad = [k for k in sorted(set(want) | set(now)) if want.get(k) != now.get(k)]
    for k in bad:
        print(f"CHANGED {k}")
    print(f"{len(want) - len(bad)} of {len(want)} fingerprints unchanged")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
