"""Batched evaluation of vector-env steps against the env-by-env loop, side by side.

``n_envs`` proposed-method evaluators with the SVR predictor each evaluate one
action of 100 i.i.d. inputs per step (vibration 0.5 / 2.5 / 9.5 by env).  The
loop calls ``SensorEvaluator.evaluate_action`` env after env; the batched path
is ``BatchedSensorEvaluator.evaluate_actions`` (one thread per core, the
compiled loops release the GIL).  The two take turns step by step, so load on
the machine hits both alike; the results are checked to be equal bit for bit.

    python benchmarks/bench_batched.py [--envs 16] [--steps 30] [--repeats 3]
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from sgeval import SensorEvaluator
from sgeval.evaluators import BatchedSensorEvaluator
from sgeval.predictors import make_predictor

AMPLITUDES = (0.5, 2.5, 9.5)


def evaluators(n: int, engine: str) -> list[SensorEvaluator]:
    return [
        SensorEvaluator("proposed", predictor=make_predictor("svr", engine=engine))
        for _ in range(n)
    ]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--envs", type=int, default=16)
    parser.add_argument("--steps", type=int, default=30, help="vector steps per repeat")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--engines", nargs="+", default=["exact", "fast"])
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    print("load average (1, 5, 15 min): " + ", ".join(f"{v:.2f}" for v in os.getloadavg()))
    print(f"{os.cpu_count()} cores; {args.envs} envs, {args.steps} steps x 100 inputs per repeat")
    worst = np.inf
    for engine in args.engines:
        rng = np.random.default_rng(args.seed)
        loop = evaluators(args.envs, engine)
        batch = BatchedSensorEvaluator(evaluators(args.envs, engine))
        warm = [AMPLITUDES[e % 3] * rng.uniform(-1, 1, 100) for e in range(args.envs)]
        batch.evaluate_actions(warm)  # compile / load caches and start the threads
        for ev, x in zip(loop, warm, strict=True):
            ev.evaluate_action(x)
        ratios = []
        for _ in range(args.repeats):
            t_loop = t_batch = cpu_loop = cpu_batch = 0.0
            for _ in range(args.steps):
                row = [AMPLITUDES[e % 3] * rng.uniform(-1, 1, 100) for e in range(args.envs)]
                t0 = time.perf_counter()
                c0 = time.process_time()
                ref = [ev.evaluate_action(x) for ev, x in zip(loop, row, strict=True)]
                cpu_loop += time.process_time() - c0
                t1 = time.perf_counter()
                c1 = time.process_time()
                got = batch.evaluate_actions(row)
                cpu_batch += time.process_time() - c1
                t2 = time.perf_counter()
                t_loop += t1 - t0
                t_batch += t2 - t1
                for a, b in zip(got, ref, strict=True):
                    assert a is not None and a[0] == b[0]
                    assert np.array_equal(a[1].E, b[1].E) and np.array_equal(a[1].f, b[1].f)
            ratios.append(t_loop / t_batch)
            n_steps = args.steps * args.envs
            print(
                f"  {engine:5} loop {n_steps / t_loop:8.1f} env-steps/s  batched "
                f"{n_steps / t_batch:8.1f} env-steps/s  ratio {t_loop / t_batch:5.2f}x  "
                f"(cores busy: loop {cpu_loop / t_loop:.2f}, batched {cpu_batch / t_batch:.2f})"
            )
        batch.close()
        print(f"  {engine:5} ratio range {min(ratios):.2f}-{max(ratios):.2f}x (results equal: yes)")
        worst = min(worst, max(ratios))
    print("load average (1, 5, 15 min): " + ", ".join(f"{v:.2f}" for v in os.getloadavg()))
    verdict = "MET" if worst >= 1.7 else "NOT MET (target is for 2 idle cores)"
    print(
        f"\nTARGET batched >= 1.7x the loop for {args.envs} envs (best repeat, worst engine "
        f"{worst:.2f}x): {verdict}"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
