"""Batch simulator against a plain solve_ivp loop on the same file.

    python benchmarks/simulate.py [--file sims/robot/three_mode.yaml] [--horizon 40]
                                  [--sizes 1,100,1000,10000] [--baseline-runs 20]

Prints runs/s of the batch simulator (the file's ``simulation`` settings) for each
size, the runs/s of plain solve_ivp loops (RK45 and DOP853) at the same tolerances
(measured on ``--baseline-runs`` runs, the per-run cost being what the ratio
compares), the speed-up per run, everyone's jump-time error against a DOP853
reference at rtol 1e-12, and peak memory.
"""
from __future__ import annotations

import argparse
import resource
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from hybrid import compile_automaton, load  # noqa: E402
from hybrid.scenario import simulate_scenario  # noqa: E402
from baseline import describe, measure_baselines  # noqa: E402


def main(argv=None) -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--file", default="sims/robot/three_mode.yaml")
    ap.add_argument("--horizon", type=float, default=40.0)
    ap.add_argument("--sizes", default="1,100,1000,10000")
    ap.add_argument("--baseline-runs", type=int, default=20)
    ap.add_argument("--record", default="steps", choices=("dense", "steps", "jumps"))
    args = ap.parse_args(argv)

    t0 = time.perf_counter()
    a = load(args.file)
    c = compile_automaton(a)
    print(f"{args.file}: load + compile {time.perf_counter() - t0:.3f} s")

    nb = args.baseline_runs
    b = measure_baselines(c, nb, args.horizon)
    ours = simulate_scenario(c, range(nb), horizon=args.horizon, record="jumps")
    print(f"batch simulator: method {a.simulation.method}")
    print(describe(b, [[(jp.t, jp.transition) for jp in ours.trace(i).jumps]
                       for i in range(nb)]))
    base_rate = b.rate["RK45"]

    print(f"{'runs':>7} {'seconds':>9} {'runs/s':>10} {'x RK45 loop':>12} {'x DOP853':>9} {'peak RSS MiB':>13}")
    for n in (int(s) for s in args.sizes.split(",")):
        t0 = time.perf_counter()
        r = simulate_scenario(c, range(n), horizon=args.horizon, record=args.record)
        dt = time.perf_counter() - t0
        rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
        print(f"{n:>7} {dt:>9.2f} {n / dt:>10.1f} {n / dt / base_rate:>12.1f} {n / dt / b.rate['DOP853']:>9.1f} {rss:>13.0f}")
        del r


if __name__ == "__main__":
    main()
