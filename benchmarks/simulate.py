"""Batch simulator against a plain solve_ivp loop on the same file.

    python benchmarks/simulate.py [--file sims/robot/three_mode.yaml] [--horizon 40]
                                  [--sizes 1,100,1000,10000] [--baseline-runs 20]

Prints runs/s of the batch simulator for each size, the solve_ivp loop's runs/s
(measured on ``--baseline-runs`` runs at rtol 1e-9, the per-run cost being what the
ratio compares), the speed-up per run, the largest difference of jump times
between the two on the runs both did, and peak memory.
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
from hybrid.scenario import sample_scenario, simulate_scenario  # noqa: E402
from baseline import solve_ivp_run  # noqa: E402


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
    draw = sample_scenario(c, range(nb))
    P = c.parameter_matrix(nb, draw.parameters or None)
    t0 = time.perf_counter()
    base = [solve_ivp_run(c, draw.state[i], P[:, i], args.horizon) for i in range(nb)]
    base_rate = nb / (time.perf_counter() - t0)
    print(f"solve_ivp loop (RK45, rtol 1e-9, atol 1e-12): {base_rate:.2f} runs/s "
          f"over {nb} runs")

    ours = simulate_scenario(c, range(nb), horizon=args.horizon, record="jumps")
    worst, mismatched = 0.0, 0
    for i in range(nb):
        tr = ours.trace(i)
        mine = [(jp.t, jp.transition) for jp in tr.jumps]
        if [n for _, n in mine] != [n for _, n in base[i]]:
            mismatched += 1
            continue
        if mine:
            worst = max(worst, max(abs(x[0] - y[0]) for x, y in zip(mine, base[i])))
    print(f"jump times: max |batch - solve_ivp| = {worst:.2e} s over {nb - mismatched} "
          f"runs with the same jump sequence ({mismatched} differ)")

    print(f"{'runs':>7} {'seconds':>9} {'runs/s':>10} {'x solve_ivp':>12} {'peak RSS MiB':>13}")
    for n in (int(s) for s in args.sizes.split(",")):
        t0 = time.perf_counter()
        r = simulate_scenario(c, range(n), horizon=args.horizon, record=args.record)
        dt = time.perf_counter() - t0
        rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
        print(f"{n:>7} {dt:>9.2f} {n / dt:>10.1f} {n / dt / base_rate:>12.1f} {rss:>13.0f}")
        del r


if __name__ == "__main__":
    main()
