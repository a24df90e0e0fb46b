"""The ``verify`` command line.

    verify check FILE [--only ...] [--samples N] [--seed S] [--set NAME=VALUE ...]
                      [--format text|markdown|json] [--workers N] [--quiet]
    verify simulate FILE [--horizon T] [--seed S] [--set ...] [--format json|csv]
                      [--out PATH]
    verify plot FILE [--horizon T] [--seed S] [--set ...] [--out PNG]

Exit status: 0 every check passed; 1 a property was refuted; 3 nothing refuted but
something undecided; 2 bad input or usage (the message names file, line and field).
``--out -`` writes to standard output; how files are written: :mod:`verify.output`.
"""
from __future__ import annotations

__all__ = ["main", "build_parser", "EXIT_PASS", "EXIT_FAIL", "EXIT_USAGE",
           "EXIT_UNKNOWN", "UsageError", "write_atomically"]

import argparse
import csv
import io
import json
import os
import sys
from typing import Sequence

from hybrid import HybridError, compile_automaton, load, simulate
from hybrid.limits import MAX_SAMPLES
from hybrid.scenario import simulate_scenario

from .output import check_output_path, write_atomically, write_output
from .usage import EXIT_FAIL, EXIT_PASS, EXIT_UNKNOWN, EXIT_USAGE, UsageError
from .usage import parse_set as _parse_set


def _positive(kind, maximum=None):
    def parse(text: str):
        try:
            value = kind(text)
        except (ValueError, OverflowError):
            raise argparse.ArgumentTypeError(f"expected a {kind.__name__}, got {text!r}")
        if not value > 0 or value == float("inf"):
            raise argparse.ArgumentTypeError(f"expected a finite value > 0, got {text!r}")
        if maximum is not None and value > maximum:
            raise argparse.ArgumentTypeError(f"expected at most {maximum:,}, got {text!r} "
                                             "(docs/FORMAT.md, Limits)")
        return value
    return parse


def _seed(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if not 0 <= value < 2**63:
        raise argparse.ArgumentTypeError(f"expected a seed 0 <= S < 2**63, got {text!r}")
    return value


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="verify", description=__doc__.split("\n\n")[0])
    sub = p.add_subparsers(dest="command", required=True)

    def common(sp):
        sp.add_argument("file", help="automaton YAML file")
        sp.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                        help="override a parameter (repeatable)")

    c = sub.add_parser("check", help="simulate and run the file's checks")
    common(c)
    c.add_argument("--only", default=None,
                   help="comma-separated subset of lyapunov,mlf,zeno,convergence")
    c.add_argument("--samples", type=_positive(int, MAX_SAMPLES), default=None)
    c.add_argument("--seed", type=_seed, default=None)
    c.add_argument("--format", choices=("text", "markdown", "json"), default="text")
    c.add_argument("--workers", type=_positive(int, 1024), default=1)
    c.add_argument("--quiet", action="store_true", help="no progress bar")
    c.add_argument("--out", default=None,
                   help="also write the report to this file (- for stdout only)")

    s = sub.add_parser("simulate", help="simulate one run and print its jumps")
    common(s)
    s.add_argument("--horizon", type=_positive(float), default=None)
    s.add_argument("--seed", type=_seed, default=None,
                   help="replay the scenario draw of this run seed")
    s.add_argument("--format", choices=("json", "csv"), default="json")
    s.add_argument("--out", default=None, help="write here instead of stdout (-: stdout)")

    pl = sub.add_parser("plot", help="plot one run to a PNG")
    common(pl)
    pl.add_argument("--horizon", type=_positive(float), default=None)
    pl.add_argument("--seed", type=_seed, default=None)
    pl.add_argument("--out", default=None,
                    help="PNG path (default: FILE stem + .png; -: stdout)")
    return p


def _one_run(args):
    automaton = load(args.file, overrides=_parse_set(args.set))
    compiled = compile_automaton(automaton)
    if args.seed is not None:
        result = simulate_scenario(compiled, [args.seed], horizon=args.horizon)
    else:
        result = simulate(compiled, horizon=args.horizon)
    return compiled, result.trace(0)


def _csv(trace) -> str:
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(["t", "j", "mode", *trace.state_names, *trace.register_names])
    for seg in trace.segments:
        t, x = seg.sample(1)
        for ti, xi in zip(t, x):
            w.writerow([repr(float(ti)), seg.j, seg.mode, *map(repr, map(float, xi)),
                        *map(repr, map(float, seg.registers))])
    return buf.getvalue()


def cmd_simulate(args) -> int:
    check_output_path(args.out)
    _, trace = _one_run(args)
    text = (json.dumps(trace.to_dict(), indent=1) + "\n" if args.format == "json"
            else _csv(trace))
    if args.out is not None:
        write_output(args.out, text.encode())
    else:
        sys.stdout.write(text)
    return EXIT_PASS


def cmd_plot(args) -> int:
    check_output_path(args.out)
    from hybrid.plot import plot_png
    compiled, trace = _one_run(args)
    out = args.out if args.out is not None else \
        os.path.splitext(os.path.basename(args.file))[0] + ".png"
    data = plot_png(compiled, trace)
    write_output(out, data)
    where = "standard output" if out == "-" else out
    print(f"wrote {where} ({trace.status.value}, {trace.n_jumps} jumps, "
          f"t_final={trace.t_final:.6g})", file=sys.stderr if out == "-" else sys.stdout)
    return EXIT_PASS


def cmd_check(args) -> int:
    check_output_path(getattr(args, "out", None))
    from . import check as _check
    return _check.main(args)


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse has printed the usage message
        return int(exc.code or 0) and EXIT_USAGE
    try:
        return {"simulate": cmd_simulate, "plot": cmd_plot, "check": cmd_check}[
            args.command](args)
    except (HybridError, UsageError) as exc:
        print(f"verify {args.command}: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except OSError as exc:
        name = f" {exc.filename}" if getattr(exc, "filename", None) else ""
        print(f"verify {args.command}:{name}: {exc.strerror or exc}", file=sys.stderr)
        return EXIT_USAGE
    except MemoryError:
        print(f"verify {args.command}: out of memory (see the limits in "
              "docs/FORMAT.md)", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print(f"verify {args.command}: interrupted", file=sys.stderr)
        return 130
    except Exception as exc:  # noqa: BLE001 - never a traceback on the command line
        print(f"verify {args.command}: internal error: {type(exc).__name__}: {exc} "
              "(please report it with the file)", file=sys.stderr)
        return EXIT_USAGE
