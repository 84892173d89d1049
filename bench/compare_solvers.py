#!/usr/bin/env python3
"""Re-solve the QPs recorded by `rvdock bench --export DIR` with OSQP, DAQP and Clarabel.

    rvdock bench --export out/bench          # writes qps.jsonl, rvdock.json, README.md
    python bench/compare_solvers.py out/bench [--markdown] [--limit N]

Each solver's *own reported* time is used (not Python's wall time around the call):

- OSQP: one solver per servicer, set up on its first QP, then warm-started: `update(q, l, u,
  Ax)` and `solve()` for each following QP, as an MPC loop would use it. Reported time:
  `setup_time + solve_time (+ polish_time)` on the first QP, `update_time + solve_time
  (+ polish_time)` after it (the update refactors the KKT matrix since `A` changed). Two
  settings: eps_abs = eps_rel = 1e-3 (OSQP's defaults) and a tight one
  (1e-6, polishing on, up to 20 000 iterations; tighter settings mostly hit the cap).
- DAQP: `daqp.solve` per QP, cold (DAQP's `setup_time + solve_time`); and a warm variant with
  `dual_start` = the multipliers of the previous QP of the same servicer (same rows, same
  order). DAQP has no persistent workspace in Python: every call sets up again, warm or not.
- OSQP on the x-only form also cold: a new solver per QP, `setup_time + solve_time`.
- Clarabel: a new `DefaultSolver` per QP (an interior point has no warm start), with the
  settings of rvdock's `ClarabelSolver::default()`; reported time: `solve_time`.

**Like with like: the slack-augmented QP.** rvdock's QP has soft rows with an exact L1 + L2
penalty, `ρ₁ sᵢ + ½ ρ₂ sᵢ²`, `lbᵢ − sᵢ ≤ aᵢᵀx ≤ ubᵢ + sᵢ`, `sᵢ ≥ 0` (see `rvdock::qp`).
DAQP's own soft constraints use a different, quadratic-only penalty and OSQP has none, so
every solver here gets the same explicit QP in `z = [x; s]`, one slack per soft row, exactly
as `crates/rvdock/src/qp/clarabel_backend.rs` builds it: `P = blkdiag(H, ρ₂ I)`,
`q = [f; ρ₁ 1]`, and the rows

    hard row i:  lbᵢ ≤ aᵢᵀx ≤ ubᵢ            (Clarabel: the two finite sides as two rows)
    soft row i:  aᵢᵀx − sₖ ≤ ubᵢ,  aᵢᵀx + sₖ ≥ lbᵢ   (each finite side)
                 sₖ ≥ 0

(OSQP and DAQP take two-sided rows natively, so a hard row stays one row there; DAQP gets
`sₖ ≥ 0` as simple bounds.) The augmented problem has n + n_soft variables where rvdock's
solver sees n: that is the price of solving rvdock's problem without native L1 soft rows.
For reference, more rows solve the *x-only* QP (n variables): DAQP with its native soft
constraints (`sense = 8`, its own penalty), and OSQP and DAQP with every row hard. These are
not the same problem where a slack is needed (2 of the paper run's 1203 QPs; the hard one is
infeasible at one of them), but the same minimizer everywhere else, and the fastest way a
user of those solvers would pose it.

The difference column is max over QPs of ‖x − x_rvdock‖∞ on the n original variables, where
`x_rvdock` is the active-set solution recorded in qps.jsonl (`rvdock bench` shows it within
~1e-13 of the polished KKT minimizer).
"""

import argparse
import json
import os
import platform
import subprocess
import sys
import time

import numpy as np
import scipy.sparse as sp

INF = 1e30  # DAQP's infinity
TIGHT_OSQP_MAX_ITER = 20000


def load(path, limit=None):
    qps = []
    with open(path) as fh:
        for line in fh:
            if limit is not None and len(qps) >= limit:
                break
            r = json.loads(line)
            q = {
                "servicer": r["servicer"],
                "step": r["step"],
                "H": np.array(r["H"], dtype=float),
                "f": np.array(r["f"], dtype=float),
                "A": np.array(r["A"], dtype=float).reshape(r["m"], r["n"]),
                "lb": np.array([-np.inf if v is None else v for v in r["lb"]], dtype=float),
                "ub": np.array([np.inf if v is None else v for v in r["ub"]], dtype=float),
                "soft": np.array(r["soft"], dtype=bool),
                "rho1": float(r["soft_l1_weight"]),
                "rho2": float(r["soft_l2_weight"]),
                "x": np.array(r["x"], dtype=float),
            }
            qps.append(q)
    return qps


class Augmented:
    """The slack-augmented QP in two-sided form, `l ≤ G z ≤ u`, z = [x; s].

    The structure (which rows exist, which slack each uses) depends only on which bounds are
    finite and which rows are soft; the per-servicer OSQP solver checks it stays the same.
    """

    def __init__(self, q):
        n = q["H"].shape[0]
        soft_rows = np.flatnonzero(q["soft"])
        ns = len(soft_rows)
        slack_of = {int(i): k for k, i in enumerate(soft_rows)}
        self.n, self.ns = n, ns
        rows, lo, up, slack, sign = [], [], [], [], []
        for i in range(q["A"].shape[0]):
            lb, ub = q["lb"][i], q["ub"][i]
            if not (np.isfinite(lb) or np.isfinite(ub)):
                continue
            if q["soft"][i]:
                k = slack_of[i]
                if np.isfinite(ub):  # aᵀx − s ≤ ub
                    rows.append(i); lo.append(-np.inf); up.append(ub); slack.append(k); sign.append(-1.0)
                if np.isfinite(lb):  # aᵀx + s ≥ lb
                    rows.append(i); lo.append(lb); up.append(np.inf); slack.append(k); sign.append(1.0)
            else:
                rows.append(i); lo.append(lb); up.append(ub); slack.append(-1); sign.append(0.0)
        self.rows = np.array(rows, dtype=int)
        self.slack = np.array(slack, dtype=int)
        self.sign = np.array(sign)
        self.l = np.array(lo)
        self.u = np.array(up)
        self.key = (n, ns, tuple(self.rows), tuple(self.slack))
        mr = len(rows)
        # Dense x block (explicit zeros kept, so the pattern never changes), slack block.
        G = np.zeros((mr, n + ns))
        G[:, :n] = q["A"][self.rows, :]
        has = self.slack >= 0
        G[np.flatnonzero(has), n + self.slack[has]] = self.sign[has]
        self.G = G
        self.P = np.zeros((n + ns, n + ns))
        self.P[:n, :n] = 0.5 * (q["H"] + q["H"].T)
        self.P[n:, n:] = q["rho2"] * np.eye(ns)
        self.q = np.concatenate([q["f"], q["rho1"] * np.ones(ns)])

    def csc_pattern(self, M, pattern):
        """CSC of `M` storing the x block on `pattern` (m×n bool, rvdock's rows), explicit
        zeros included, so that OSQP's pattern stays fixed along the sequence."""
        rows, cols = M.shape
        n = self.n
        xpat = pattern[self.rows, :]
        data, indices, indptr = [], [], [0]
        for j in range(cols):
            if j < n:
                idx = np.flatnonzero(xpat[:, j])
            else:
                idx = np.flatnonzero(M[:, j])
            data.extend(M[idx, j]); indices.extend(idx); indptr.append(len(indices))
        return sp.csc_matrix((np.array(data), np.array(indices), np.array(indptr)), shape=M.shape)

    def p_triu_full(self):
        """The upper triangle of P, the dense H block stored in full."""
        n, nz = self.n, self.n + self.ns
        data, indices, indptr = [], [], [0]
        for j in range(nz):
            idx = np.arange(j + 1) if j < n else np.array([j])
            data.extend(self.P[idx, j]); indices.extend(idx); indptr.append(len(indices))
        return sp.csc_matrix((np.array(data), np.array(indices), np.array(indptr)), shape=(nz, nz))


class XOnly(Augmented):
    """rvdock's QP with every row hard (no slacks): the same minimizer whenever the soft rows
    need no slack, and the form a user of a solver without soft rows would reach for first."""

    def __init__(self, q):
        n = q["H"].shape[0]
        self.n, self.ns = n, 0
        keep = np.isfinite(q["lb"]) | np.isfinite(q["ub"])
        self.rows = np.flatnonzero(keep)
        self.l = q["lb"][keep]
        self.u = q["ub"][keep]
        self.key = (n, 0, tuple(self.rows))
        self.G = q["A"][self.rows, :]
        self.P = 0.5 * (q["H"] + q["H"].T)
        self.q = q["f"].copy()


def stats(us):
    a = np.asarray(us, dtype=float)
    if a.size == 0:
        return float("nan"), float("nan"), float("nan")
    s = np.sort(a)
    rank = lambda q: s[min(len(s), max(1, int(np.ceil(q * len(s))))) - 1]
    return rank(0.5), rank(0.99), s[-1]


def union_pattern(qps):
    """Where any recorded A has a nonzero: the structural pattern an MPC user would give."""
    pat = np.zeros(qps[0]["A"].shape, dtype=bool)
    for q in qps:
        if q["A"].shape == pat.shape:
            pat |= q["A"] != 0.0
    return pat


def run_osqp(qps, eps, tight, hard=False, cold=False):
    """Warm: one solver per servicer, updated and warm-started; cold: a new solver per QP
    (`setup_time + solve_time (+ polish_time)` every time)."""
    import osqp

    settings = dict(eps_abs=eps, eps_rel=eps, verbose=False, warm_starting=True)
    if tight:
        settings.update(polishing=True, max_iter=TIGHT_OSQP_MAX_ITER)
    pattern = union_pattern(qps)
    solvers = {}
    us, diffs, iters, fails = [], [], [], 0
    for q in qps:
        aug = XOnly(q) if hard else Augmented(q)
        s = solvers.get(q["servicer"])
        G = aug.csc_pattern(aug.G, pattern)
        if cold or s is None or s[1] != aug.key:
            prob = osqp.OSQP()
            prob.setup(aug.p_triu_full(), aug.q, G, aug.l, aug.u, **settings)
            solvers[q["servicer"]] = (prob, aug.key)
            first = True
        else:
            prob = s[0]
            prob.update(q=aug.q, l=aug.l, u=aug.u, Ax=G.data)
            first = False
        res = prob.solve()
        info = res.info
        t = (info.setup_time if first else info.update_time) + info.solve_time + info.polish_time
        us.append(t * 1e6)
        iters.append(info.iter)
        if info.status_val not in (1, 2):  # solved, solved inaccurate
            fails += 1
            continue
        diffs.append(np.max(np.abs(res.x[: aug.n] - q["x"])))
    return us, diffs, iters, fails


def daqp_data(aug):
    """[s; x] ordering: the slacks' bounds s ≥ 0 are DAQP's simple bounds."""
    n, ns = aug.n, aug.ns
    perm = np.concatenate([np.arange(n, n + ns), np.arange(n)])
    H = aug.P[np.ix_(perm, perm)]
    f = aug.q[perm]
    A = aug.G[:, perm]
    bu = np.concatenate([np.full(ns, INF), np.where(np.isfinite(aug.u), aug.u, INF)])
    bl = np.concatenate([np.zeros(ns), np.where(np.isfinite(aug.l), aug.l, -INF)])
    return H, f, A, bu, bl


def run_daqp(qps, warm):
    import daqp

    us, diffs, iters, fails = [], [], [], 0
    prev = {}
    for q in qps:
        aug = Augmented(q)
        H, f, A, bu, bl = daqp_data(aug)
        sense = np.zeros(len(bu), dtype=np.int32)
        kw = {}
        p = prev.get(q["servicer"])
        if warm and p is not None and p[0] == aug.key:
            kw["dual_start"] = p[1]
        x, _, flag, info = daqp.solve(H, f, A, bu, bl, sense, primal_tol=1e-9, **kw)
        us.append((info["setup_time"] + info["solve_time"]) * 1e6)
        iters.append(info["iterations"])
        if flag < 1:
            fails += 1
            prev.pop(q["servicer"], None)
            continue
        prev[q["servicer"]] = (aug.key, np.array(info["lam"], dtype=float))
        diffs.append(np.max(np.abs(x[aug.ns :] - q["x"])))
    return us, diffs, iters, fails


def run_daqp_x_only(qps, native_soft, warm=False):
    """x only: rvdock's soft rows as DAQP soft constraints (DAQP's own penalty), or hard.
    Warm: `dual_start` = the multipliers of the previous QP of the same servicer when it had
    the same rows (the rows in play, those with a finite bound, change when a keep-out row is
    switched off)."""
    import daqp

    us, diffs, iters, fails = [], [], [], 0
    prev = {}
    for q in qps:
        keep = np.isfinite(q["lb"]) | np.isfinite(q["ub"])
        A = q["A"][keep]
        bu = np.where(np.isfinite(q["ub"][keep]), q["ub"][keep], INF)
        bl = np.where(np.isfinite(q["lb"][keep]), q["lb"][keep], -INF)
        sense = np.where(q["soft"][keep] & native_soft, 8, 0).astype(np.int32)
        kw = {}
        key = keep.tobytes()
        p = prev.get(q["servicer"])
        if warm and p is not None and p[0] == key:
            kw["dual_start"] = p[1]
        x, _, flag, info = daqp.solve(q["H"], q["f"], A, bu, bl, sense, primal_tol=1e-9, **kw)
        us.append((info["setup_time"] + info["solve_time"]) * 1e6)
        iters.append(info["iterations"])
        if flag < 1:
            fails += 1
            prev.pop(q["servicer"], None)
            continue
        prev[q["servicer"]] = (key, np.array(info["lam"], dtype=float))
        diffs.append(np.max(np.abs(x - q["x"])))
    return us, diffs, iters, fails


def run_clarabel(qps):
    import clarabel

    us, diffs, iters, fails = [], [], [], 0
    for q in qps:
        aug = Augmented(q)
        n, ns = aug.n, aug.ns
        # Exactly clarabel_backend.rs: each finite side one row of G z ≤ h, then −s ≤ 0.
        rows, h = [], []
        for r in range(aug.G.shape[0]):
            g = aug.G[r].copy()
            if np.isfinite(aug.u[r]):
                rows.append(g); h.append(aug.u[r])
            if np.isfinite(aug.l[r]):
                # aᵀx + s ≥ lb  ⇔  −aᵀx − s ≤ −lb
                rows.append(-g); h.append(-aug.l[r])
        for k in range(ns):
            g = np.zeros(n + ns); g[n + k] = -1.0
            rows.append(g); h.append(0.0)
        G = sp.csc_matrix(np.array(rows))
        P = sp.csc_matrix(np.triu(aug.P))
        st = clarabel.DefaultSettings()
        st.verbose = False
        st.max_iter = 200
        st.tol_gap_abs = st.tol_gap_rel = st.tol_feas = st.tol_ktratio = 1e-10
        solver = clarabel.DefaultSolver(P, aug.q, G, np.array(h), [clarabel.NonnegativeConeT(len(h))], st)
        sol = solver.solve()
        us.append(sol.solve_time * 1e6)
        iters.append(sol.iterations)
        if str(sol.status) not in ("Solved", "AlmostSolved"):
            fails += 1
            continue
        diffs.append(np.max(np.abs(np.array(sol.x)[:n] - q["x"])))
    return us, diffs, iters, fails


class quiet_stdout:
    """OSQP's C code prints (e.g. "Polishing not needed") straight to file descriptor 1;
    send it to /dev/null while a solver runs, so that stdout holds only the table."""

    def __enter__(self):
        sys.stdout.flush()
        self.saved = os.dup(1)
        self.null = os.open(os.devnull, os.O_WRONLY)
        os.dup2(self.null, 1)

    def __exit__(self, *exc):
        sys.stdout.flush()
        os.dup2(self.saved, 1)
        os.close(self.saved)
        os.close(self.null)


def machine():
    cpu = platform.processor() or "unknown"
    try:
        out = subprocess.run(["lscpu"], capture_output=True, text=True).stdout
        for line in out.splitlines():
            if line.startswith("Model name:"):
                cpu = line.split(":", 1)[1].strip()
    except OSError:
        pass
    try:
        load = os.getloadavg()
    except OSError:
        load = (float("nan"),) * 3
    return cpu, os.cpu_count(), load


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("dir", help="the directory written by `rvdock bench --export DIR`")
    ap.add_argument("--start", type=int, default=0, help="skip the first N QPs")
    ap.add_argument("--limit", type=int, default=None, help="use only N QPs")
    ap.add_argument("--markdown", action="store_true", help="print the table as Markdown")
    ap.add_argument("--json", metavar="FILE", help="also write the figures to FILE")
    ap.add_argument("--only", metavar="TEXT", action="append",
                    help="run only the solver rows whose setting contains TEXT (repeatable)")
    args = ap.parse_args()

    qps = load(os.path.join(args.dir, "qps.jsonl"), None if args.limit is None else args.start + args.limit)
    qps = qps[args.start :]
    rv = json.load(open(os.path.join(args.dir, "rvdock.json")))
    count = len(qps)
    cpu, cores, load0 = machine()
    n = qps[0]["H"].shape[0]
    m = qps[0]["A"].shape[0]
    aug0 = Augmented(qps[0])
    print(f"{count} QPs from {args.dir}: n = {n}, m = {m}; slack-augmented: "
          f"{n + aug0.ns} variables, {aug0.G.shape[0]} two-sided rows", file=sys.stderr)

    rows = []
    per = rv.get("per_qp", {})

    def rvdock_row(name, key, note):
        if key in per:
            med, p99, mx = stats(per[key][args.start : args.start + count])
            rows.append((name, note, med, p99, mx, float("nan"), 0.0, 0))

    rvdock_row("rvdock active_set", "plan_us", "closed-loop agent.plan, whole call")
    rvdock_row("rvdock active_set", "step_us", "closed-loop step: assembly + solve")
    rvdock_row("rvdock active_set", "solve_us", "closed-loop solve only")
    rvdock_row("rvdock active_set", "active_set_resolve_us", "re-solve, cache warm")
    rvdock_row("rvdock active_set", "active_set_resolve_cold_cache_us", "re-solve, cache cold")

    runs = [
        ("OSQP", "eps 1e-3, warm (update + solve)", lambda: run_osqp(qps, 1e-3, False)),
        ("OSQP", "eps 1e-6, polish, warm", lambda: run_osqp(qps, 1e-6, True)),
        ("OSQP", "eps 1e-3, warm, x only, all rows hard", lambda: run_osqp(qps, 1e-3, False, True)),
        ("OSQP", "eps 1e-6, polish, warm, x only, all rows hard", lambda: run_osqp(qps, 1e-6, True, True)),
        ("OSQP", "eps 1e-3, cold (setup + solve), x only, all rows hard",
         lambda: run_osqp(qps, 1e-3, False, True, cold=True)),
        ("DAQP", "cold, setup + solve", lambda: run_daqp(qps, False)),
        ("DAQP", "dual warm start, setup + solve", lambda: run_daqp(qps, True)),
        ("DAQP", "cold, x only, native soft (other penalty)", lambda: run_daqp_x_only(qps, True)),
        ("DAQP", "cold, x only, all rows hard", lambda: run_daqp_x_only(qps, False)),
        ("DAQP", "dual warm start, x only, native soft (other penalty)",
         lambda: run_daqp_x_only(qps, True, warm=True)),
        ("DAQP", "dual warm start, x only, all rows hard", lambda: run_daqp_x_only(qps, False, warm=True)),
        ("Clarabel", "tol 1e-10, solve_time", lambda: run_clarabel(qps)),
    ]
    if args.only:
        runs = [r for r in runs if any(t in r[1] for t in args.only)]
    for name, note, fn in runs:
        t0 = time.perf_counter()
        with quiet_stdout():
            us, diffs, iters, fails = fn()
        print(f"  {name}, {note}: {time.perf_counter() - t0:.1f} s", file=sys.stderr)
        med, p99, mx = stats(us)
        rows.append((name, note, med, p99, mx, float(np.median(iters)),
                     float(np.max(diffs)) if diffs else float("nan"), fails))
    _, _, load1 = machine()

    sel = slice(args.start, args.start + count)
    step_med = stats(per.get("step_us", [float("nan")])[sel])[0]
    solve_cold = stats(per.get("active_set_resolve_cold_cache_us", [float("nan")])[sel])[0]
    header = ("solver", "setting / what is timed", "median µs", "p99 µs", "max µs", "iters",
              "max ‖x − x_rvdock‖∞", "failed", "÷ rvdock step", "÷ rvdock cold re-solve")
    table = []
    for name, note, med, p99, mx, it, d, fails in rows:
        is_rv = name.startswith("rvdock")
        table.append((name, note, f"{med:.1f}", f"{p99:.1f}", f"{mx:.1f}",
                      "" if np.isnan(it) else f"{it:g}",
                      "—" if is_rv else f"{d:.1e}", "" if is_rv else str(fails),
                      "" if is_rv else f"{med / step_med:.1f}×",
                      "" if is_rv else f"{med / solve_cold:.1f}×"))
    mach = (f"{cpu}, {cores} cores; load average {load0[0]:.2f} at the start, "
            f"{load1[0]:.2f} at the end; Python {platform.python_version()}")
    if args.markdown:
        print("| " + " | ".join(header) + " |")
        print("|" + "---|" * len(header))
        for r in table:
            print("| " + " | ".join(r) + " |")
        print()
        print(f"{count} QPs, n = {n}, m = {m} (slack-augmented: {n + aug0.ns} variables). Machine: {mach}.")
    else:
        widths = [max(len(h), *(len(r[i]) for r in table)) for i, h in enumerate(header)]
        print("  ".join(h.ljust(w) for h, w in zip(header, widths)))
        for r in table:
            print("  ".join(c.ljust(w) for c, w in zip(r, widths)))
        print(f"\nmachine: {mach}")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump({"qps": count, "n": n, "m": m, "machine": mach,
                       "rows": [dict(zip(header, r)) for r in table]}, fh, indent=1)


if __name__ == "__main__":
    main()
