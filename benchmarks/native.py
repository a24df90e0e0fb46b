"""Benchmark: the numba backend against the numpy reference and solve_ivp loops.

    python benchmarks/native.py [--file sims/robot/three_mode.yaml] [--runs 10000]
                                [--numpy-runs 1000] [--baseline-runs 5] [--quick]

Prints, for the file's MLF campaign (the robot by default, 40 s, the file's
``simulation`` settings, one worker, chunks of 1000 runs, the MLF check on every run):

* the cold compile time: a fresh process with an empty kernel cache compiling the
  shared kernel and the file's functions (``hybrid.native.warm_up``), and the warm
  start-up: a fresh process with the cache filled, from its start to the first
  native result;
* per backend, runs/s of the campaign and of the bare simulation (``record="jumps"``),
  each measured in a fresh process with a warm cache so that compilation is not
  counted, and the ratio per run to plain ``scipy.integrate.solve_ivp`` loops
  (benchmarks/baseline.py; RK45 and DOP853 at the file's tolerances) measured in
  this process on ``--baseline-runs`` runs;
* whether the two backends' campaigns agree (statuses, violations, switch-ins).
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

DEFAULT_FILE = os.path.join(ROOT, "sims", "robot", "three_mode.yaml")
HORIZON = 40.0
#: Environment variable of the kernel cache (hybrid.native.cache.CACHE_ENV).
CACHE_ENV = "HYBRID_VERIFY_CACHE"


# ---------------------------------------------------------------- child processes
def _child_compile(path: str) -> dict:
    """In a fresh process: seconds to import, then to compile (or load) the kernels."""
    t0 = time.perf_counter()
    from hybrid import compile_automaton, load
    from hybrid.native import warm_up
    c = compile_automaton(load(path))
    t1 = time.perf_counter()
    seconds = warm_up(c)
    return {"import_and_compile_automaton": t1 - t0, "kernels": seconds,
            "total": time.perf_counter() - t0}


def _child_campaign(path: str, backend: str, runs: int, horizon: float) -> dict:
    """In a fresh process (kernels warmed first, not timed): the MLF campaign and
    the bare simulation of ``runs`` runs with ``backend``."""
    import dataclasses

    from hybrid import compile_automaton, load
    from hybrid.native import warm_up
    from hybrid.scenario import simulate_scenario
    from verify.campaign import run_campaign
    from verify.mlf import MLFConsumer, MLFOptions

    a = load(path)
    a = dataclasses.replace(a, simulation=dataclasses.replace(a.simulation,
                                                              backend=backend))
    c = compile_automaton(a)
    if backend == "numba":
        warm_up(c)
    modes = tuple(m.name for m in a.modes if m.lyapunov is not None)
    relax = float(a.checks.get("mlf", {}).get("relax", 0.0)) if a.checks else 0.0
    opts = MLFOptions(modes=("TT",) if "TT" in modes else modes, samples=runs,
                      horizon=horizon, relax=relax)
    t0 = time.perf_counter()
    res = run_campaign(c, [MLFConsumer(opts)], seed=0, horizon=horizon, workers=1,
                       progress=False)
    campaign = time.perf_counter() - t0
    recs = res.records[0]
    bare_runs = min(runs, 1000)
    t0 = time.perf_counter()
    r = simulate_scenario(c, range(bare_runs), horizon=horizon, record="jumps")
    bare = time.perf_counter() - t0
    return {"backend": backend, "ran": r.backend, "runs": runs, "campaign_s": campaign,
            "bare_runs": bare_runs, "bare_s": bare,
            "violations": sum(x.violation is not None for x in recs),
            "statuses": [x.status for x in recs[:1000]],
            "switch_ins": [x.switch_ins for x in recs[:1000]]}


def _child_startup(path: str) -> dict:
    """In a fresh process with a warm cache: seconds from start to a first result."""
    t0 = time.perf_counter()
    from hybrid import compile_automaton, load, simulate
    c = compile_automaton(load(path))
    r = simulate(c, n=1, record="jumps", backend="numba")
    return {"seconds": time.perf_counter() - t0, "ran": r.backend}


def _spawn(kind: str, args: list[str], cache: str) -> dict:
    env = dict(os.environ, **{CACHE_ENV: cache})
    cmd = [sys.executable, os.path.abspath(__file__), "--child", kind, *args]
    out = subprocess.run(cmd, capture_output=True, text=True, env=env, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


# ---------------------------------------------------------------- main
def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--file", default=DEFAULT_FILE)
    p.add_argument("--runs", type=int, default=10000, help="numba campaign runs")
    p.add_argument("--numpy-runs", type=int, default=1000, help="numpy campaign runs")
    p.add_argument("--baseline-runs", type=int, default=5)
    p.add_argument("--horizon", type=float, default=HORIZON)
    p.add_argument("--quick", action="store_true", help="1000 / 1000 / 3 runs")
    p.add_argument("--child", default=None, help=argparse.SUPPRESS)
    p.add_argument("--backend", default="numba", help=argparse.SUPPRESS)
    args = p.parse_args(argv)
    if args.child == "compile":
        print(json.dumps(_child_compile(args.file)))
        return 0
    if args.child == "campaign":
        print(json.dumps(_child_campaign(args.file, args.backend, args.runs,
                                         args.horizon)))
        return 0
    if args.child == "startup":
        print(json.dumps(_child_startup(args.file)))
        return 0
    if args.quick:
        args.runs, args.numpy_runs, args.baseline_runs = 1000, 1000, 3

    from hybrid import compile_automaton, load
    from baseline import measure_baselines

    rel = os.path.relpath(args.file, ROOT)
    a = load(args.file)
    print(f"# numba backend benchmark: {rel}, horizon {args.horizon:g} s, method "
          f"{a.simulation.method}, rtol {a.simulation.rtol:g}, one worker, "
          f"{os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.1f}")
    with tempfile.TemporaryDirectory() as cache:
        cold = _spawn("compile", ["--file", args.file], cache)
        warm = _spawn("compile", ["--file", args.file], cache)
        start = _spawn("startup", ["--file", args.file], cache)
        rows = {}
        for backend, runs in (("numba", args.runs), ("numpy", args.numpy_runs)):
            rows[backend] = _spawn("campaign", ["--file", args.file, "--backend",
                                                backend, "--runs", str(runs),
                                                "--horizon", str(args.horizon)], cache)
    print(f"cold compile (empty cache; kernel + file): {cold['kernels']:.1f} s; "
          f"warm (cache filled): {warm['kernels']:.2f} s; warm start-up of a fresh "
          f"process to its first native result: {start['seconds']:.2f} s")
    b = measure_baselines(compile_automaton(a), args.baseline_runs, args.horizon)
    print(f"solve_ivp loops over {b.runs} runs: RK45 {b.rate['RK45']:.2f} runs/s, "
          f"DOP853 {b.rate['DOP853']:.2f} runs/s")
    print("\n| backend | campaign runs | campaign s | runs/s | ms per run | x RK45 loop "
          "| x DOP853 loop | bare simulation runs/s | x RK45 loop |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    for backend, r in rows.items():
        rate = r["runs"] / r["campaign_s"]
        bare = r["bare_runs"] / r["bare_s"]
        print(f"| {r['ran']} | {r['runs']} | {r['campaign_s']:.1f} | {rate:.0f} | "
              f"{1000 / rate:.2f} | {rate / b.rate['RK45']:.0f} | "
              f"{rate / b.rate['DOP853']:.0f} | {bare:.0f} | "
              f"{bare / b.rate['RK45']:.0f} |")
    n = min(rows["numba"]["runs"], rows["numpy"]["runs"], 1000)
    same = (rows["numba"]["statuses"][:n] == rows["numpy"]["statuses"][:n]
            and rows["numba"]["switch_ins"][:n] == rows["numpy"]["switch_ins"][:n])
    print(f"\nfirst {n} runs: same statuses and switch-ins in both backends: {same}; "
          f"violations numba {rows['numba']['violations']} of {rows['numba']['runs']}, "
          f"numpy {rows['numpy']['violations']} of {rows['numpy']['runs']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
