"""Campaigns on local processes against a Dask LocalCluster; the client's memory.

    python benchmarks/cluster.py [--file FILE] [--samples 8000] [--workers 2]
                                 [--memory-runs 1000000]

Prints the runs/s of the same MLF campaign (``verify check FILE --only mlf``) on
``--workers`` local processes and on a :class:`distributed.LocalCluster` of as many
worker processes (warmed up first: imports and the automaton's compilation happen
once per worker), and checks that the two reports agree.  With ``--memory-runs R``
it then runs campaigns of R/10 and R runs on the cluster and prints the client's
peak RSS after each: it does not grow with the number of runs (results are reduced
per chunk, seeds made per chunk).  Without ``--file``, a one-mode automaton whose
runs are cheap (the one of tests/test_cluster.py).  Needs ``pip install ".[dask]"``.
"""
from __future__ import annotations

import argparse
import json
import resource
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import verify  # noqa: E402

#: The default automaton: one mode, runs of about a millisecond.
TINY = (Path(__file__).resolve().parent.parent / "tests" / "data"
        / "campaign_tiny.yaml").read_text()
#: Runs of the warm-up campaign on the cluster.
WARM_UP_RUNS = 2000
#: Wall-clock fields and what the cluster adds, left out when comparing reports.
IGNORED = {"seconds", "scheduler"}


def _strip(x):
    if isinstance(x, dict):
        return {k: _strip(v) for k, v in x.items() if k not in IGNORED}
    if isinstance(x, list):
        return [_strip(v) for v in x]
    return x


def _peak_rss_mib() -> float:
    """This process's peak resident memory so far (Linux: ru_maxrss in KiB)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def _rate(report) -> tuple[int, float]:
    """(runs, seconds) of a report's campaign."""
    (campaign,) = report.campaigns
    return campaign["runs"], campaign["seconds"]


def main(argv=None) -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--file", default=None, help="an automaton with a scenario "
                    "(default: a cheap one-mode automaton)")
    ap.add_argument("--samples", type=int, default=8000)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--memory-runs", type=int, default=0, metavar="R",
                    help="also measure the client's peak RSS for R/10 and R runs")
    args = ap.parse_args(argv)
    from distributed import Client, LocalCluster

    with tempfile.TemporaryDirectory() as tmp:
        path = args.file
        if path is None:
            path = str(Path(tmp) / "tiny.yaml")
            Path(path).write_text(TINY)
        local = verify.check(path, only="mlf", samples=args.samples,
                             workers=args.workers)
        runs, seconds = _rate(local)
        print(f"{path}: {runs} runs, local ({args.workers} processes): {seconds:.2f} s, "
              f"{runs / seconds:.0f} runs/s")
        cluster = LocalCluster(n_workers=args.workers, threads_per_worker=1,
                               processes=True, dashboard_address=":0")
        client = Client(cluster, set_as_default=False)
        try:
            t0 = time.perf_counter()
            verify.check(path, only="mlf", samples=WARM_UP_RUNS, scheduler=client)
            print(f"LocalCluster warm-up ({WARM_UP_RUNS} runs: imports, compilation): "
                  f"{time.perf_counter() - t0:.2f} s")
            remote = verify.check(path, only="mlf", samples=args.samples,
                                  scheduler=client)
            runs, seconds = _rate(remote)
            same = _strip(json.loads(local.to_json())) == _strip(
                json.loads(remote.to_json()))
            print(f"LocalCluster ({args.workers} workers): {seconds:.2f} s, "
                  f"{runs / seconds:.0f} runs/s; report identical to the local one: "
                  f"{same}")
            if args.memory_runs:
                for n in (args.memory_runs // 10, args.memory_runs):
                    report = verify.check(path, only="mlf", samples=n, scheduler=client)
                    runs, seconds = _rate(report)
                    print(f"LocalCluster, {runs} runs: {seconds:.1f} s "
                          f"({runs / seconds:.0f} runs/s), client peak RSS "
                          f"{_peak_rss_mib():.0f} MiB")
        finally:
            client.close()
            cluster.close()


if __name__ == "__main__":
    main()
