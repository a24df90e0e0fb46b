"""``python -m paper_checks [--out DIR] [--quick]``: reproduce the paper.

Runs every check of :mod:`paper_checks.registry` (one per equation and claim), prints
each with the quoted claim, what the toolkit found and its status, regenerates
Figs. 6-9 and the Monte-Carlo plots as PNG in ``--out``, and writes ``checks.md``,
``checks.json`` and ``montecarlo.md`` there.  Exit status 0 when every check gave its
recorded status, 1 otherwise, 2 for bad usage.
"""
from __future__ import annotations

__all__ = ["build_parser", "main"]

import argparse
import sys
import time
from pathlib import Path
from typing import Sequence


def build_parser() -> argparse.ArgumentParser:
    """The command line's argument parser."""
    p = argparse.ArgumentParser(
        prog="python -m paper_checks",
        description="Check every equation and claim of 'Multi Lyapunov Function Theorem "
                    "Applied to a Mobile Robot Tracking a Trajectory in Presence of "
                    "Obstacles' with the toolkit, and regenerate its Figs. 6-9.")
    p.add_argument("--out", default="figs", metavar="DIR",
                   help="directory for the figures and reports (default: figs)")
    p.add_argument("--quick", action="store_true",
                   help="fewer Monte-Carlo runs (50 instead of 200), for the test suite")
    p.add_argument("--samples", type=int, metavar="N",
                   help="Monte-Carlo runs per automaton (overrides --quick)")
    p.add_argument("--seed", type=int, default=0, metavar="S",
                   help="first seed of the Monte-Carlo runs (default 0)")
    p.add_argument("--only", metavar="KEYS",
                   help="comma-separated check keys (see --list)")
    p.add_argument("--no-figures", action="store_true", help="do not draw the figures")
    p.add_argument("--list", action="store_true", help="list the checks and exit")
    return p


def _write(path: Path, text: str) -> None:
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(text, encoding="utf-8")
    tmp.replace(path)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the checks; return the exit status (0: every check as recorded)."""
    from .registry import REGISTRY, run_checks, select
    args = build_parser().parse_args(argv)
    if args.list:
        for c in REGISTRY:
            print(f"{c.key:18s} {c.number:45s} recorded {c.expected}")
        return 0
    if args.samples is not None and args.samples < 1:
        print("paper_checks: --samples must be >= 1", file=sys.stderr)
        return 2
    try:
        checks = select(args.only.split(",") if args.only else None)
    except ValueError as exc:
        print(f"paper_checks: {exc}", file=sys.stderr)
        return 2
    from . import figures, montecarlo, report
    from .simulations import Context
    t0 = time.perf_counter()
    ctx = Context(quick=args.quick, samples=args.samples, seed=args.seed)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    total = len(checks)
    counter = iter(range(1, total + 1))

    def progress(r):
        print(report.format_result(r, next(counter), total), flush=True)
        print()
    results = run_checks(ctx, checks, progress)
    files = []
    if not args.no_figures:
        t_fig = time.perf_counter()
        files = figures.make_figures(ctx, out)
        print(f"figures ({time.perf_counter() - t_fig:.1f} s):")
        for f in files:
            print(f"  {f}")
    study = ctx.__dict__.get("montecarlo")
    mc_text = ""
    if study is not None:
        mc_text = ("## Monte-Carlo study (beyond the paper)\n\n"
                   f"{study.samples} paired runs per automaton, seeds {study.seed}-"
                   f"{study.seed + study.samples - 1}, {study.seconds:.1f} s; see "
                   "paper_checks/montecarlo.py for the draws and definitions. Rates: k/n = "
                   "fraction [two-sided 95 % Clopper-Pearson interval].\n\n"
                   + montecarlo.rates_table(study) + "\n\n" + montecarlo.tf_table(study) + "\n")
        _write(out / "montecarlo.md", mc_text)
        print("\n" + montecarlo.rates_table(study) + "\n\n" + montecarlo.tf_table(study))
    seconds = time.perf_counter() - t0
    _write(out / "checks.md", report.markdown_report(results, seconds, mc_text))
    _write(out / "checks.json", report.json_report(
        results, seconds, quick=args.quick, samples=ctx.samples, seed=ctx.seed,
        figures=[str(f) for f in files]))
    print("\n" + report.format_summary(results, seconds))
    print(f"reports: {out / 'checks.md'}, {out / 'checks.json'}"
          + (f", {out / 'montecarlo.md'}" if study is not None else ""))
    return 0 if all(r.as_expected for r in results) else 1


if __name__ == "__main__":
    sys.exit(main())
