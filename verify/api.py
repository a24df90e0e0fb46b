"""The Python entry point of ``verify check``: :func:`check`.

    >>> import verify
    >>> report = verify.check("sims/robot/three_mode.yaml", only="zeno", samples=5)
    >>> report.verdict, report.exit_code
    ('pass', 0)

The command line calls the same function (:func:`verify.cli.cmd_check`), so a Python
call and ``verify check FILE --only zeno --samples 5`` give the same report.  Every
argument is validated and normalised before anything runs: a bad one raises
:class:`verify.usage.InvalidArgument` (a ``ValueError``) that names the argument and
its value, what was expected and the fix; a bad file or ``checks`` section raises
:class:`hybrid.ModelError` naming the file, line and field.
"""
from __future__ import annotations

__all__ = ["check", "CheckArguments", "normalise_arguments"]

import difflib
import math
import os
from contextlib import nullcontext
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, Iterable, Mapping

from hybrid import HybridAutomaton, from_dict, load
from hybrid.limits import MAX_SAMPLES

from . import __version__
from .campaign import stop_on_signals
from .check import parse_only, plan_checks, run_checks
from .checkpoint import Checkpoint, checkpoint_header
from .cluster import SCHEDULER_LOCAL, parse_scheduler
from .report import Report
from .usage import MAX_SEED, MAX_WORKERS, InvalidArgument, integer_argument


@dataclass(frozen=True)
class CheckArguments:
    """The arguments of :func:`check`, validated and normalised.

    Attributes
    ----------
    only : tuple of str or None
        Check names in :data:`verify.check.CHECK_NAMES`, or None for the file's.
    samples, seed : int or None
        Overrides of every Monte-Carlo check's options.
    workers : int
        Local processes for the campaigns (>= 1).
    overrides : mapping of str to float
        Parameter values (``--set``), finite numbers.
    checkpoint : str or None
        The checkpoint file's path (``--checkpoint``), or None.
    scheduler : str, distributed.Client or None
        The Dask cluster of the campaigns (``--scheduler``): an address
        ``tcp://HOST:PORT``, "local", a client, or None (local processes).
    """

    only: tuple[str, ...] | None = None
    samples: int | None = None
    seed: int | None = None
    workers: int = 1
    overrides: Mapping[str, float] = field(default_factory=lambda: MappingProxyType({}))
    checkpoint: str | None = None
    scheduler: Any = None


def _overrides(value: Any) -> Mapping[str, float]:
    if value is None:
        return MappingProxyType({})
    if not isinstance(value, Mapping):
        raise InvalidArgument("overrides", value, "expected a mapping of parameter name "
                              "to number", example={"e": 0.5}, shown=str(value))
    out: dict[str, float] = {}
    for name, number in value.items():
        shown = f"{name}={number}"
        if not isinstance(name, str) or not name:
            raise InvalidArgument("overrides", dict(value), f"expected parameter names "
                                  f"(texts), got {type(name).__name__} {name!r}",
                                  shown=shown)
        # Texts are refused although float("0.5") works: the command line parses
        # --set itself, and a text here is a mistake in the caller's code.
        if isinstance(number, (bool, str, bytes)) or not hasattr(number, "__float__"):
            raise InvalidArgument("overrides", dict(value), f"{name!r}: expected a "
                                  f"number, got {type(number).__name__} {number!r}",
                                  shown=shown)
        try:
            f = float(number)
        except (TypeError, ValueError, OverflowError):
            f = math.nan
        if not math.isfinite(f):
            raise InvalidArgument("overrides", dict(value), f"{name!r}: expected a "
                                  f"finite number, got {number!r}", shown=shown)
        out[name] = f
    return MappingProxyType(out)


def _checkpoint_path(value: Any) -> str | None:
    """``checkpoint`` as a path text (None: no checkpoint)."""
    if value is None:
        return None
    if not isinstance(value, (str, os.PathLike)):
        raise InvalidArgument("checkpoint", value, "expected a file path (str or "
                              f"pathlib.Path), got {type(value).__name__}",
                              example="campaign.ckpt")
    path = os.fsdecode(os.fspath(value))
    if not path or path == "-":
        raise InvalidArgument("checkpoint", value, "expected the path of a file to "
                              "write the completed chunks to", example="campaign.ckpt")
    return path


def normalise_arguments(*, only: str | Iterable[str] | None = None,
                        samples: int | None = None, seed: int | None = None,
                        workers: int | None = None,
                        overrides: Mapping[str, float] | None = None,
                        checkpoint: str | os.PathLike | None = None,
                        scheduler: Any = None) -> CheckArguments:
    """Validate and normalise the arguments of :func:`check`.

    Raises
    ------
    verify.usage.InvalidArgument
        Naming the argument and value, what was expected and the fix.
    """
    scheduler = parse_scheduler(scheduler)
    if workers is not None and scheduler is not None and scheduler != SCHEDULER_LOCAL:
        shown = scheduler if isinstance(scheduler, str) else "a distributed.Client"
        raise InvalidArgument("workers", workers, f"with the scheduler {shown} the "
                              "campaigns run on the Dask cluster's workers: leave "
                              "workers out (it is the size of a 'local' cluster only)")
    return CheckArguments(
        only=parse_only(only),
        samples=None if samples is None else integer_argument(
            "samples", samples, 1, MAX_SAMPLES, example=1000,
            why=" (the documented maximum: docs/FORMAT.md, Limits)"),
        seed=None if seed is None else integer_argument(
            "seed", seed, 0, MAX_SEED - 1, what="a seed (an integer)", example=0),
        workers=1 if workers is None else integer_argument(
            "workers", workers, 1, MAX_WORKERS, example=2),
        overrides=_overrides(overrides), checkpoint=_checkpoint_path(checkpoint),
        scheduler=scheduler)


def _with_overrides(a: HybridAutomaton, overrides: Mapping[str, float]
                    ) -> HybridAutomaton:
    """``a`` with parameter values replaced (derived parameters follow)."""
    if not overrides:
        return a
    known = a.parameter_names
    shown = " ".join(f"{k}={v:g}" for k, v in overrides.items())
    for name in overrides:
        if name not in known:
            hint = difflib.get_close_matches(name, known, n=1)
            tip = f"; did you mean {hint[0]!r}?" if hint else ""
            raise InvalidArgument("overrides", dict(overrides), f"no parameter named "
                                  f"{name!r}{tip} (parameters: "
                                  f"{', '.join(known) or 'none'})", shown=shown)
    try:
        result = a.with_parameters(overrides)
    except (TypeError, ValueError, ZeroDivisionError) as exc:
        raise InvalidArgument("overrides", dict(overrides), "a derived parameter does "
                              f"not evaluate to a real number ({exc})", shown=shown
                              ) from None
    for name, number in zip(result.parameter_names, result.parameter_values):
        if not math.isfinite(number):
            raise InvalidArgument("overrides", dict(overrides), f"parameter {name!r} "
                                  f"becomes {number} (expected a finite number)",
                                  shown=shown)
    return result


def _automaton(spec: Any) -> tuple[HybridAutomaton, str]:
    """(automaton, path for the report and the replay commands) of ``spec``."""
    if isinstance(spec, HybridAutomaton):
        return spec, spec.source
    if isinstance(spec, Mapping):
        return from_dict(spec), ""
    if isinstance(spec, (str, os.PathLike)):
        path = os.fspath(spec)
        if isinstance(path, bytes):
            path = os.fsdecode(path)
        return load(path), path
    raise InvalidArgument("path_or_automaton", spec, "expected a file path (str or "
                          "pathlib.Path), a hybrid.HybridAutomaton or a mapping laid out "
                          f"as a file, got {type(spec).__name__}")


def _open_checkpoint(args: CheckArguments, path: str) -> Checkpoint | None:
    """The checkpoint of ``args`` for the automaton file ``path`` (None without one);
    its header (toolkit version, the file's sha256, the options that change results)
    must match a stored one (:mod:`verify.checkpoint`)."""
    if args.checkpoint is None:
        return None
    if not path:
        raise InvalidArgument("checkpoint", args.checkpoint, "needs the automaton as a "
                              "file path (the checkpoint records the sha256 of the "
                              "file's content), not a loaded automaton or a mapping")
    header = checkpoint_header(version=__version__, path=path, only=args.only,
                               samples=args.samples, seed=args.seed,
                               overrides=args.overrides)
    return Checkpoint.open(args.checkpoint, header)


def check(path_or_automaton: str | os.PathLike | HybridAutomaton | Mapping[str, Any], *,
          only: str | Iterable[str] | None = None, samples: int | None = None,
          seed: int | None = None, workers: int | None = None,
          overrides: Mapping[str, float] | None = None,
          progress: bool | None = False,
          checkpoint: str | os.PathLike | None = None,
          scheduler: Any = None) -> Report:
    """Run the checks of an automaton, as ``verify check`` does.

    Parameters
    ----------
    path_or_automaton : path, HybridAutomaton or mapping
        An automaton file, a loaded automaton (:func:`hybrid.load`), or a mapping laid
        out as a file (:func:`hybrid.from_dict`).
    only : str or iterable of str, optional
        The checks to run ("mlf,zeno" or ``["mlf", "zeno"]``): ``--only``.  Default:
        the file's ``checks`` section (or the defaults without one).
    samples, seed : int, optional
        Runs and first run seed of every Monte-Carlo check (``--samples``,
        ``--seed``); ``1 <= samples <= hybrid.limits.MAX_SAMPLES`` (10,000,000),
        ``0 <= seed < 2**63``.
    workers : int, optional
        Local processes for the Monte-Carlo campaigns (default 1); the report does not
        depend on it.
    overrides : mapping of str to number, optional
        Parameter values (``--set NAME=VALUE``); derived parameters follow.
    progress : bool or None
        A progress bar on stderr; None: when stderr is a terminal (the command line's
        default).  Default False.
    checkpoint : path, optional
        ``--checkpoint FILE``: completed chunks of the Monte-Carlo campaigns are saved
        there as they complete, and a call with the same file, automaton file and
        options resumes (the report is the one of an uninterrupted call).  The file is
        kept afterwards.  With a checkpoint, SIGINT and SIGTERM stop the campaign
        (workers included) and raise :class:`verify.campaign.CampaignInterrupted`
        once the checkpoint is written (docs/checks.md, Long campaigns).
    scheduler : str or distributed.Client, optional
        ``--scheduler``: run the campaigns' chunks on a Dask cluster, given by its
        scheduler's address ``"tcp://HOST:PORT"`` (or ``tls://``), ``"local"`` (a
        local cluster of ``workers`` processes, started and closed for the call) or a
        ``distributed.Client`` (left open).  The report is the one of a local run,
        each campaign naming the scheduler (needs ``pip install
        'hybrid-verify[dask]'``; :mod:`verify.cluster`).  A remote cluster is left
        running; a checkpoint does not depend on the scheduler.

    Returns
    -------
    verify.report.Report
        ``verdict`` ("pass", "fail", "unknown"), ``exit_code`` (0, 1, 3), ``checks``
        (per-check outcomes with their expected verdicts), ``to_dict()``,
        ``to_json()``, ``to_text()``, ``to_markdown()``.

    Raises
    ------
    verify.usage.InvalidArgument
        A bad argument (a ``ValueError``; the message names it, e.g. ``samples=0:
        expected an integer from 1 to 10,000,000 ...``).
    hybrid.ModelError
        A bad file or ``checks`` section (file:line:col: field: message).
    verify.checkpoint.CheckpointMismatch
        A checkpoint of another automaton file, options or toolkit version (an
        ``InvalidArgument`` naming the path and what differs).
    verify.campaign.CampaignInterrupted, verify.campaign.ChunkFailed
        An interrupted campaign; a chunk whose worker process kept dying.
    """
    args = normalise_arguments(only=only, samples=samples, seed=seed, workers=workers,
                               overrides=overrides, checkpoint=checkpoint,
                               scheduler=scheduler)
    if progress is not None and not isinstance(progress, bool):
        raise InvalidArgument("progress", progress, "expected True, False or None")
    automaton, path = _automaton(path_or_automaton)
    automaton = _with_overrides(automaton, args.overrides)
    plan = plan_checks(automaton, only=args.only, samples=args.samples, seed=args.seed)
    store = _open_checkpoint(args, path if isinstance(path_or_automaton,
                                                      (str, os.PathLike)) else "")
    # With a checkpoint, SIGTERM (not only Ctrl-C) saves what was done and stops.
    with stop_on_signals() if store is not None else nullcontext():
        return run_checks(automaton, plan, path=path, overrides=dict(args.overrides),
                          workers=args.workers, progress=progress, checkpoint=store,
                          scheduler=args.scheduler)
