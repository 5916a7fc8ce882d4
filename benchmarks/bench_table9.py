"""Wall time of the full Table 9: 5 seeds x 800 trials x 3 methods, one SVR engine.

Runs ``sgeval reproduce table9`` (the literal readings, the paper's settings) in a new
run folder and prints one Markdown row for ``docs/performance.md``: wall time, CPU time
(this process and its workers), sensor inputs evaluated (total actions x inputs per
action) and inputs per second, and the load average at the start, at the end and at its
highest (sampled every 10 s).  It then prints each method's total actions, so the row
can be checked against the run's ``summary.json``, and whether issue 9's target holds
(fast at most 10 min, exact at most 30 min, on an idle 2-core machine).

    python benchmarks/bench_table9.py --engine fast [--jobs 2] [--out DIR]
    python benchmarks/bench_table9.py --engine exact --jobs 2
    python benchmarks/bench_table9.py --engine fast --seeds 1 --trials 4 --switch-after 2

The folder must be new (a resumed run would time only its remainder); without ``--out``
it is a temporary folder, removed afterwards.
"""

from __future__ import annotations

import argparse
import os
import resource
import sys
import tempfile
import threading
import time
from pathlib import Path

from sgeval.paper.config import Table9Config
from sgeval.paper.run import run_experiment

TARGET_MIN = {"fast": 10.0, "exact": 30.0}  # issue 9, idle 2-core machine, full config


class LoadSampler:
    """The 1-minute load average every ``every`` seconds, in a daemon thread."""

    def __init__(self, every: float = 10.0) -> None:
        self.samples = [os.getloadavg()[0]]
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._loop, args=(every,), daemon=True)

    def _loop(self, every: float) -> None:
        while not self._stop.wait(every):
            self.samples.append(os.getloadavg()[0])

    def __enter__(self) -> LoadSampler:
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join()
        self.samples.append(os.getloadavg()[0])


def cpu_seconds() -> float:
    """User + system time of this process and of its finished children."""
    own = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--engine", choices=("exact", "fast"), required=True)
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--trials", type=int, default=800)
    parser.add_argument("--switch-after", type=int, default=400)
    parser.add_argument("--out", type=Path, default=None, help="a new run folder (kept)")
    args = parser.parse_args(argv)
    config = Table9Config(
        seeds=args.seeds, trials=args.trials, switch_after=args.switch_after, engine=args.engine
    )
    full = (args.seeds, args.trials, args.switch_after) == (5, 800, 400)
    if args.out is not None and args.out.exists() and any(args.out.iterdir()):
        print(f"--out {args.out} is not empty: a resumed run would time only its remainder")
        return 2
    with tempfile.TemporaryDirectory(prefix="bench-table9-") as tmp:
        out = args.out if args.out is not None else Path(tmp) / "table9"
        cpu0 = cpu_seconds()
        t0 = time.perf_counter()
        with LoadSampler() as load:
            result = run_experiment(config, out, jobs=args.jobs, progress=False)
        wall = time.perf_counter() - t0
        cpu = cpu_seconds() - cpu0
    table = result.summary["table9"]
    actions = sum(sum(row["total_actions_per_seed"]) for row in table.values())
    inputs = actions * config.n_inputs
    samples = load.samples
    print(
        "| engine | jobs | seeds x trials | wall | CPU | inputs | inputs/s (wall) | "
        "load start / end / max |"
    )
    print("|---|---|---|---|---|---|---|---|")
    print(
        f"| {args.engine} | {args.jobs} | {args.seeds} x {args.trials} | "
        f"{wall:.0f} s ({wall / 60:.1f} min) | {cpu:.0f} s | {inputs:,} | {inputs / wall:,.0f} | "
        f"{samples[0]:.2f} / {samples[-1]:.2f} / {max(samples):.2f} |"
    )
    print()
    for method, row in table.items():
        std = row["total_actions_std"]
        std_text = "-" if std is None else f"{std:,.1f}"
        print(f"{method}: total actions {row['total_actions_mean']:,.1f} +- {std_text}")
    if full:
        limit = TARGET_MIN[args.engine]
        verdict = "MET" if wall / 60 <= limit else "NOT MET"
        print(f"TARGET {args.engine} <= {limit:.0f} min ({wall / 60:.1f} min): {verdict}")
    else:
        print("(not the full configuration: no target applies)")
    print(f"python {sys.version.split()[0]}, {os.cpu_count()} CPUs")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
