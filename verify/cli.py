"""The ``verify`` command line.

    verify check FILE [--only ...] [--samples N] [--seed S] [--set NAME=VALUE ...]
                      [--format text|markdown|json] [--workers N] [--quiet] [--out PATH]
                      [--checkpoint FILE] [--scheduler tcp://HOST:PORT|local]
    verify simulate FILE [--horizon T] [--seed S] [--set ...] [--dt STEP] [--format json|csv]
                      [--out PATH]
    verify plot FILE [--horizon T] [--seed S] [--set ...] [--out PNG|SVG|PDF]

Exit status: 0 every check passed; 1 a property was refuted; 3 nothing refuted but
something undecided; 2 bad input or usage (the message names file, line and field);
4 internal error (a bug, or a campaign chunk whose worker process kept dying); 130 and
143 interrupted by SIGINT (Ctrl-C) and SIGTERM (``--checkpoint FILE`` resumes).
``--out -`` writes to standard output; how files are written: :mod:`verify.output`.
``verify check`` is :func:`verify.api.check` (the arguments are validated there, once,
for Python and the command line) followed by the report.
"""
from __future__ import annotations

__all__ = ["main", "build_parser", "EXIT_PASS", "EXIT_FAIL", "EXIT_USAGE",
           "EXIT_UNKNOWN", "EXIT_INTERNAL", "EXIT_SIGNAL_BASE", "UsageError",
           "write_atomically"]

import argparse
import csv
import io
import json
import math
import os
import signal
import sys
from importlib import metadata
from typing import Sequence

from hybrid import HybridError, compile_automaton, load, simulate
from hybrid.limits import MAX_SAMPLES
from hybrid.scenario import simulate_scenario

from .campaign import CampaignInterrupted, ChunkFailed, stop_on_signals
from .cluster import ClusterLost
from .output import check_output_path, write_atomically, write_output
from .usage import (EXIT_FAIL, EXIT_INTERNAL, EXIT_PASS, EXIT_SIGNAL_BASE, EXIT_UNKNOWN,
                    EXIT_USAGE, MAX_SEED, MAX_WORKERS, InvalidArgument, UsageError,
                    integer_argument)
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


def _whole(text: str) -> int:
    """An integer option's text as an int; its range is checked by verify.api.check
    (one validation for Python and the command line)."""
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") \
            from None


def _seed(text: str) -> int:
    """``--seed`` of simulate and plot (check's goes through verify.api.check)."""
    try:
        return integer_argument("seed", _whole(text), 0, MAX_SEED - 1,
                                what="a seed (an integer)")
    except InvalidArgument as exc:
        raise argparse.ArgumentTypeError(f"{exc.message}, got {text!r}") from None


def _version() -> str:
    try:
        return metadata.version("hybrid-verify")
    except metadata.PackageNotFoundError:     # a source tree that is not installed
        return "0+unknown"


DESCRIPTION = """\
Describe a hybrid automaton in one YAML file (docs/FORMAT.md), simulate it, and
verify it: Lyapunov conditions proved or refuted per mode, Branicky's multiple
Lyapunov functions tested by Monte-Carlo with a statistical bound, Zeno and chatter
detected, convergence times bounded."""

EPILOG = """\
exit status of `verify check`: 0 every check passed (or met its `expect`), 1 a
property was refuted or an expected outcome did not come, 3 nothing refuted but
something undecided, 2 bad input or usage (the message names file, line and field),
4 internal error, 130/143 interrupted (SIGINT/SIGTERM; --checkpoint FILE resumes).

examples:
  verify check sims/robot/three_mode.yaml
  verify check FILE --only zeno --samples 50 --format markdown --out report.md
  verify check FILE --samples 20000 --workers 2 --checkpoint run.ckpt   # resumable
  verify check FILE --samples 1000000 --scheduler tcp://HOST:8786       # Dask cluster
  verify simulate FILE --seed 17 --horizon 40        # replay run 17 of a campaign
  verify plot FILE --seed 17 --out run17.png

From Python: verify.check(FILE, only=..., samples=..., seed=...) returns the report.
Documentation: README.md, docs/checks.md (the checks and the report)."""


def build_parser() -> argparse.ArgumentParser:
    """The ``verify`` parser: check, simulate and plot, with help for every option."""
    p = argparse.ArgumentParser(
        prog="verify", description=DESCRIPTION, epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--version", action="version",
                   version=f"%(prog)s (hybrid-verify) {_version()}",
                   help="print the version of hybrid-verify and exit")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")

    def common(sp):
        sp.add_argument("file", metavar="FILE", help="the automaton file (YAML, "
                        "docs/FORMAT.md)")
        sp.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                        help="give parameter NAME the number VALUE instead of the "
                             "file's (derived parameters follow; repeatable)")

    def horizon(sp):
        sp.add_argument("--horizon", type=_positive(float), default=None, metavar="T",
                        help="simulate up to time T in seconds (default: the file's "
                             "simulation.horizon)")

    c = sub.add_parser(
        "check", help="run the file's checks and print one verdict per check",
        description="Run the analyzers of the file's `checks` section (or the "
                    "defaults) and report one verdict per check with its evidence "
                    "(docs/checks.md). Exit status 0 pass, 1 fail, 3 unknown, 2 bad "
                    "input, 4 internal error, 130/143 interrupted.")
    common(c)
    c.add_argument("--only", default=None, metavar="CHECKS",
                   help="run only these checks, comma-separated, among lyapunov, mlf, "
                        "zeno, convergence (a check the file does not list runs with "
                        "its default options)")
    c.add_argument("--samples", type=_whole, default=None, metavar="N",
                   help="runs of every Monte-Carlo check (mlf, zeno, convergence), "
                        f"1 to {MAX_SAMPLES:,}; default: each check's `samples`")
    c.add_argument("--seed", type=_whole, default=None, metavar="S",
                   help="first run seed of every Monte-Carlo check: runs S, S+1, ... "
                        "(default: each check's `seed`, else 0)")
    c.add_argument("--format", choices=("text", "markdown", "json"), default="text",
                   help="the report on stdout: text (default), markdown (a table and "
                        "a section per check) or json (docs/report.schema.json)")
    c.add_argument("--workers", type=_whole, default=None, metavar="N",
                   help=f"local processes for the Monte-Carlo campaigns (1 to "
                        f"{MAX_WORKERS}, default 1); the report does not depend on it")
    c.add_argument("--quiet", action="store_true",
                   help="no progress bar (it is drawn on stderr only when stderr is a "
                        "terminal)")
    c.add_argument("--out", default=None, metavar="PATH",
                   help="also write the report to PATH, atomically (- : stdout only)")
    c.add_argument("--checkpoint", default=None, metavar="FILE",
                   help="save the completed chunks of the Monte-Carlo campaigns in "
                        "FILE as they complete; the same command with the same FILE "
                        "resumes an interrupted run (FILE is kept; a checkpoint of "
                        "another file, options or version is refused)")
    c.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="run the Monte-Carlo chunks on the Dask cluster of this "
                        "scheduler, tcp://HOST:PORT or tls://HOST:PORT (what `dask "
                        "scheduler` prints), or 'local' for a local Dask cluster of "
                        "--workers processes; the report is the same and names the "
                        "scheduler (needs: pip install 'hybrid-verify[dask]')")

    s = sub.add_parser("simulate", help="simulate one run and print its trace",
                       description="Simulate one run (the file's initial state, or run "
                                   "S of the scenario with --seed) and print its "
                                   "segments and jumps.")
    common(s)
    horizon(s)
    s.add_argument("--seed", type=_seed, default=None, metavar="S",
                   help="replay run S of a Monte-Carlo campaign: the scenario draw of "
                        "run seed S (default: the file's initial state)")
    s.add_argument("--format", choices=("json", "csv"), default="json",
                   help="json (default: status, initial state, jumps, final state and "
                        "the trajectory) or csv (a header, then one row per point: t, "
                        "j, mode, point, the states, the registers)")
    s.add_argument("--dt", type=_positive(float), default=None, metavar="STEP",
                   help="points every STEP seconds on the dense output, plus every "
                        "jump's state before and after (default: the integrator's "
                        "step ends)")
    s.add_argument("--out", default=None, metavar="PATH",
                   help="write the trace to PATH, atomically, instead of stdout (-: "
                        "stdout)")

    pl = sub.add_parser("plot", help="plot one run to a PNG, SVG or PDF",
                        description="Plot one run (as `verify simulate` simulates it): "
                                    "the x-y path, the state variables over time with "
                                    "the jumps marked, the active Lyapunov function and "
                                    "mode (docs/FORMAT.md, plot).")
    common(pl)
    horizon(pl)
    pl.add_argument("--seed", type=_seed, default=None, metavar="S",
                    help="plot run S of a Monte-Carlo campaign (the scenario draw of "
                         "run seed S; default: the file's initial state)")
    pl.add_argument("--out", default=None, metavar="FILE",
                    help="the figure to write, in the format of its extension (.png, "
                         ".svg, .pdf; default: FILE's stem + .png in the current "
                         "directory; -: PNG on stdout)")
    return p


def _one_run(args):
    automaton = load(args.file, overrides=_parse_set(args.set))
    compiled = compile_automaton(automaton)
    if args.seed is not None:
        result = simulate_scenario(compiled, [args.seed], horizon=args.horizon)
    else:
        result = simulate(compiled, horizon=args.horizon)
    return compiled, result.trace(0)


def _csv(points) -> str:
    """``points`` (:class:`hybrid.samples.Samples`) as CSV, numbers in full
    precision (``repr``), a header first."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(points.columns)
    for row in points.rows():
        w.writerow([repr(v) if isinstance(v, float) else v for v in row])
    return buf.getvalue()


def _finite_or_null(value):
    """``value`` with every non-finite float replaced by None (valid JSON)."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: _finite_or_null(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_finite_or_null(v) for v in value]
    return value


def cmd_simulate(args) -> int:
    check_output_path(args.out)
    from hybrid.samples import sample_trace
    _, trace = _one_run(args)
    try:
        points = sample_trace(trace, args.dt)
    except ValueError as exc:
        raise UsageError(f"--dt {args.dt:g}: {str(exc).partition(': ')[2]}") from None
    if args.format == "json":
        text = json.dumps(_finite_or_null({**trace.to_dict(),
                                           "trajectory": points.to_dict()}),
                          indent=1, allow_nan=False) + "\n"
    else:
        text = _csv(points)
    if args.out is not None:
        write_output(args.out, text.encode())
    else:
        sys.stdout.write(text)
    return EXIT_PASS


def cmd_plot(args) -> int:
    check_output_path(args.out)
    from hybrid.plot import figure_format, plot_bytes
    fmt = figure_format(args.out)            # refused before anything is simulated
    compiled, trace = _one_run(args)
    out = args.out if args.out is not None else \
        os.path.splitext(os.path.basename(args.file))[0] + ".png"
    data = plot_bytes(compiled, trace, fmt)
    write_output(out, data)
    where = "standard output" if out == "-" else out
    print(f"wrote {where} ({trace.status.value}, {trace.n_jumps} jumps, "
          f"t_final={trace.t_final:.6g})", file=sys.stderr if out == "-" else sys.stdout)
    return EXIT_PASS


def cmd_check(args) -> int:
    """``verify check``: :func:`verify.api.check` (the Python entry point), then the
    report on stdout and in ``--out``.  SIGINT and SIGTERM stop it cleanly
    (:func:`verify.campaign.stop_on_signals`; :func:`main` reports them)."""
    check_output_path(getattr(args, "out", None))
    with stop_on_signals():
        from .api import check  # noqa: PLC0415 - the analyzers load on use (fast --help)
        report = check(args.file, only=args.only, samples=args.samples, seed=args.seed,
                       workers=args.workers, overrides=_parse_set(args.set),
                       progress=False if args.quiet else None,
                       checkpoint=getattr(args, "checkpoint", None),
                       scheduler=getattr(args, "scheduler", None))
        text = report.render(getattr(args, "format", None) or "text")
        sys.stdout.write(text)
        sys.stdout.flush()
        if getattr(args, "out", None) not in (None, "-"):   # "-": stdout, written above
            write_output(args.out, text.encode())
    return report.exit_code if report.exit_code in (0, 1, 3) else EXIT_INTERNAL


def _interrupted(args, exc: KeyboardInterrupt) -> int:
    """Say what an interrupt left (runs done, how to resume); 128 + the signal."""
    signum = getattr(exc, "signum", signal.SIGINT)
    if isinstance(exc, CampaignInterrupted):
        said = str(exc)
    elif getattr(args, "checkpoint", None):
        said = (f"interrupted; the completed chunks are in the checkpoint "
                f"{args.checkpoint}: the same command resumes")
    elif args.command == "check":
        said = "interrupted (with --checkpoint FILE an interrupted campaign resumes)"
    else:
        said = "interrupted"
    print(f"verify {args.command}: {said}", file=sys.stderr)
    return EXIT_SIGNAL_BASE + int(signum)


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse has printed the usage message
        return int(exc.code or 0) and EXIT_USAGE
    try:
        return {"simulate": cmd_simulate, "plot": cmd_plot, "check": cmd_check}[
            args.command](args)
    except InvalidArgument as exc:
        print(f"verify {args.command}: {exc.command_line()}", file=sys.stderr)
        return EXIT_USAGE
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
    except KeyboardInterrupt as exc:        # Ctrl-C, SIGINT, SIGTERM
        return _interrupted(args, exc)
    except ChunkFailed as exc:
        print(f"verify {args.command}: internal error: {exc}", file=sys.stderr)
        return EXIT_INTERNAL
    except ClusterLost as exc:
        print(f"verify {args.command}: {exc}", file=sys.stderr)
        return EXIT_INTERNAL
    except Exception as exc:  # noqa: BLE001 - never a traceback on the command line
        print(f"verify {args.command}: internal error: {type(exc).__name__}: {exc} "
              "(please report it with the file)", file=sys.stderr)
        return EXIT_INTERNAL
