"""Benchmark: the MLF Monte-Carlo campaign on the paper's three-mode robot.

    python benchmarks/mlf.py [--quick] [--sizes 100,1000,10000] [--workers N]
                             [--baseline-runs K] [--file sims/robot/three_mode.yaml]

Prints, for the three-mode robot over 40 s:

* runs/s of the MLF campaign (batch simulator with the file's ``simulation``
  settings, chunks of 1000 runs, dense output, the MLF per-run check) for each size,
  each size in a fresh process so that its peak resident memory
  (``resource.getrusage``) is its own;
* the ratio to plain ``scipy.integrate.solve_ivp`` loops on the same file and the same
  tolerances (per run, one ``solve_ivp`` per mode segment, terminal events from the
  compiled guards ``c.guards[k]`` evaluated on one column, resets from
  ``c.resets[k]``), RK45 (the plain loop) and DOP853 (the batch simulator's method
  for the robot), measured on ``--baseline-runs`` runs; and the jump times of all
  three against a DOP853 reference at rtol 1e-12, so that the ratio compares equally
  accurate work;
* how the cost grows with the horizon (10, 20, 40, 80 s) and with the number of
  obstacles (1, 2, 4, 8 obstacles on a longer reference, same per-obstacle layout).
"""
from __future__ import annotations

import argparse
import copy
import json
import os
import resource
import subprocess
import sys
import tempfile
import time

import yaml

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from hybrid import compile_automaton, load  # noqa: E402
from verify.campaign import run_campaign  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from baseline import describe, measure_baselines  # noqa: E402
from verify.mlf import MLFConsumer, MLFOptions  # noqa: E402

DEFAULT_FILE = os.path.join(ROOT, "sims", "robot", "three_mode.yaml")
HORIZON = 40.0
#: Spacing of obstacles along the reference in the obstacle-count study [m].
OBSTACLE_SPACING = 15.0


# ---------------------------------------------------------------- one size
def one_size(path, n, horizon, workers, record_jumps=False):
    """Time the MLF campaign of n runs in this process; peak RSS in MiB."""
    a = load(path)
    c = compile_automaton(a)
    modes = tuple(m.name for m in a.modes if m.lyapunov is not None)
    relax = float(a.checks.get("mlf", {}).get("relax", 0.0)) if a.checks else 0.0
    opts = MLFOptions(modes=("TT",) if "TT" in modes else modes, samples=n,
                      horizon=horizon, relax=relax)
    t0 = time.perf_counter()
    res = run_campaign(c, [MLFConsumer(opts)], seed=0, horizon=horizon, workers=workers,
                       path=path, progress=False)
    seconds = time.perf_counter() - t0
    recs = res.records[0]
    out = {"runs": n, "seconds": seconds, "runs_per_s": n / seconds,
           "violations": sum(r.violation is not None for r in recs),
           "peak_rss_mib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
           "steps": int(sum(r.points for r in recs))}
    if record_jumps:
        from verify.campaign import simulate_chunk
        b = simulate_chunk(c, tuple(range(n)), horizon, "jumps")
        out["jumps"] = [[(jp.t, jp.transition) for jp in b.trace(i).jumps]
                        for i in range(n)]
    return out


def subprocess_size(path, n, horizon, workers):
    cmd = [sys.executable, os.path.abspath(__file__), "--one", str(n), "--file", path,
           "--horizon", str(horizon), "--workers", str(workers)]
    out = subprocess.run(cmd, capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


# ---------------------------------------------------------------- obstacle variants
def with_obstacles(path, count, folder):
    """A copy of the three-mode robot with ``count`` obstacles every 15 m."""
    doc = yaml.safe_load(open(path))
    pars = doc["parameters"]
    base = [t for t in doc["transitions"] if t["name"] == "TT->OA#1"][0]
    others = [t for t in doc["transitions"] if not t["name"].startswith("TT->OA#")]
    new = []
    for k in range(1, count + 1):
        sign = 1 if k % 2 else -1
        pars[f"ox{k}"] = 10.0 + OBSTACLE_SPACING * (k - 1)
        pars[f"oy{k}"] = 0.4 * sign
        pars[f"r{k}"] = 0.8
        pars[f"R{k}"] = f"r{k} + margin"
        pars[f"xt{k}"] = f"ox{k} + sqrt((R{k} + eps)**2 - oy{k}**2)"
        pars[f"yt{k}"] = 0
        t = copy.deepcopy(base)
        t["name"] = f"TT->OA#{k}"
        t["when"] = f"hypot(x - ox{k}, y - oy{k}) <= R{k}"
        t["reset"] = {"ox": f"ox{k}", "oy": f"oy{k}", "Ri": f"R{k}",
                      "dir": f"where(cos(theta)*(oy{k} - y) - sin(theta)*(ox{k} - x) >= 0,"
                             f" 1, -1)", "xt": f"xt{k}", "yt": f"yt{k}"}
        new.append(t)
    doc["transitions"] = new + others
    doc["scenario"]["parameters"] = {"oy1": "uniform(0.2, 0.6)"}
    doc["initial"]["registers"].update({"ox": "ox1", "oy": "oy1", "Ri": "R1",
                                        "xt": "xt1", "yt": "yt1"})
    doc.pop("plot", None)
    doc.pop("checks", None)
    out = os.path.join(folder, f"robot_{count}_obstacles.yaml")
    with open(out, "w") as fh:
        yaml.safe_dump(doc, fh, sort_keys=False)
    return out


# ---------------------------------------------------------------- main
def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--file", default=DEFAULT_FILE)
    p.add_argument("--quick", action="store_true", help="small sizes (about a minute)")
    p.add_argument("--sizes", default=None, help="comma-separated run counts")
    p.add_argument("--workers", type=int, default=1)
    p.add_argument("--baseline-runs", type=int, default=None)
    p.add_argument("--horizon", type=float, default=HORIZON)
    p.add_argument("--one", type=int, default=None, help=argparse.SUPPRESS)
    args = p.parse_args(argv)
    if args.one is not None:
        print(json.dumps(one_size(args.file, args.one, args.horizon, args.workers)))
        return 0
    sizes = ([int(s) for s in args.sizes.split(",")] if args.sizes
             else [100, 1000] if args.quick else [100, 1000, 10000])
    n_base = args.baseline_runs or (5 if args.quick else 20)
    print(f"# MLF campaign benchmark: {os.path.relpath(args.file, ROOT)}, horizon "
          f"{args.horizon:g} s, workers {args.workers}, {os.cpu_count()} CPUs")

    # Baselines, and the accuracy of everyone's jumps against a tight reference.
    b = measure_baselines(compile_automaton(load(args.file)), n_base, args.horizon)
    ref = one_size(args.file, n_base, args.horizon, 1, record_jumps=True)
    print(f"batch simulator: method {load(args.file).simulation.method}")
    print(describe(b, [[(t, k) for t, k in run] for run in ref["jumps"]]))

    print("\n| runs | seconds | runs/s | x RK45 loop | x DOP853 loop | peak RSS MiB | "
          "violations |")
    print("|---:|---:|---:|---:|---:|---:|---:|")
    for n in sizes:
        r = subprocess_size(args.file, n, args.horizon, args.workers)
        print(f"| {n} | {r['seconds']:.2f} | {r['runs_per_s']:.1f} | "
              f"{r['runs_per_s'] / b.rate['RK45']:.0f} | "
              f"{r['runs_per_s'] / b.rate['DOP853']:.0f} | {r['peak_rss_mib']:.0f} | "
              f"{r['violations']} |", flush=True)

    n_scale = 100 if args.quick else 300
    print(f"\ncost against the horizon ({n_scale} runs):")
    print("| horizon s | seconds | ms per run per simulated s |")
    print("|---:|---:|---:|")
    for h in (10.0, 20.0, 40.0, 80.0):
        r = one_size(args.file, n_scale, h, args.workers)
        print(f"| {h:g} | {r['seconds']:.2f} | {1000 * r['seconds'] / n_scale / h:.3f} |",
              flush=True)

    print(f"\ncost against the number of obstacles ({n_scale} runs, one every "
          f"{OBSTACLE_SPACING:g} m, horizon 15 s per obstacle + 10 s):")
    print("| obstacles | horizon s | seconds | ms per run per simulated s |")
    print("|---:|---:|---:|---:|")
    with tempfile.TemporaryDirectory() as folder:
        for count in (1, 2, 4, 8):
            f = with_obstacles(args.file, count, folder)
            h = OBSTACLE_SPACING * count + 10.0
            r = one_size(f, n_scale, h, args.workers)
            print(f"| {count} | {h:g} | {r['seconds']:.2f} | "
                  f"{1000 * r['seconds'] / n_scale / h:.3f} |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
