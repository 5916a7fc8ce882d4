"""Batched evaluation of vector-env steps against the env-by-env loop, side by side.

``n_envs`` proposed-method evaluators with the SVR predictor each evaluate one
action of 100 i.i.d. inputs per step (vibration 0.5 / 2.5 / 9.5 by env).  The
loop calls ``SensorEvaluator.evaluate_action`` env after env; the batched path
is ``BatchedSensorEvaluator.evaluate_actions`` (one thread per core, the
compiled loops release the GIL).  The two take turns step by step, so load on
the machine hits both alike; the results are checked to be equal bit for bit.

    python benchmarks/bench_batched.py [--envs 16] [--steps 30] [--repeats 3] [--split]

Each step also times the SVR predictors alone (``reset`` and ``predict_sequence``, the
compiled engine with no evaluator around it), env by env and then in two threads
that share the actions as the batched evaluator's do. Their ratio is what two threads
of this machine give to code that holds the GIL for a few microseconds per action: the
ceiling of the batched ratio, measured in the same steps, so a shortfall of the
batched ratio can be read as the evaluator's (below the ceiling) or the machine's (at
it). The target's verdict is on the batched ratio alone.

``--split`` first splits one thread's CPU time per action (``time.thread_time``, so
other load on the machine does not count) into the compiled calls that release the
GIL (the SVR engine's per-action loop and the evaluator's recursion kernel, their
numba dispatch included) and the rest, which holds it and caps the speed-up.
"""

from __future__ import annotations

import argparse
import os
import threading
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from typing import Any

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


def predictors_serial(preds: Sequence[Any], row: Sequence[np.ndarray]) -> list[np.ndarray]:
    """Each predictor's action after a reset, one after another."""
    out = []
    for p, x in zip(preds, row, strict=True):
        p.reset()
        out.append(p.predict_sequence(x))
    return out


def predictors_threaded(
    preds: Sequence[Any],
    row: Sequence[np.ndarray],
    pool: ThreadPoolExecutor,
    jobs: int,
    cost: list[float],
) -> list[np.ndarray | None]:
    """The same actions shared by the calling thread and ``jobs - 1`` pool threads, each
    taking the next action as it becomes free, the predictors whose last action took
    longest first (``cost``, updated): the batched evaluator's scheme."""
    out: list[np.ndarray | None] = [None] * len(preds)
    pending = iter(sorted(range(len(preds)), key=lambda i: -cost[i]))
    take = threading.Lock()

    def drain() -> None:
        while True:
            with take:
                i = next(pending, None)
            if i is None:
                return
            t0 = time.perf_counter()
            preds[i].reset()
            out[i] = preds[i].predict_sequence(row[i])
            cost[i] = time.perf_counter() - t0

    helpers = [pool.submit(drain) for _ in range(jobs - 1)]
    drain()
    for fut in helpers:
        fut.result()
    return out


def gil_split(engine: str, n_envs: int, steps: int, seed: int) -> None:
    """Print the GIL-held and GIL-free thread CPU per action of the env-by-env loop."""
    import sgeval.evaluators._kernel as kernel_mod
    from sgeval.predictors._numba import engine as engine_mod

    inside = [0.0]

    def timed(fn: Callable[..., Any]) -> Callable[..., Any]:
        def call(*args: Any) -> Any:
            t0 = time.thread_time()
            try:
                return fn(*args)
            finally:
                inside[0] += time.thread_time() - t0

        return call

    patched = [(engine_mod, "run"), (kernel_mod, "stream_kernel")]
    originals = [getattr(mod, name) for mod, name in patched]
    rng = np.random.default_rng(seed)
    evs = evaluators(n_envs, engine)
    for ev in evs:  # compile / load caches
        ev.evaluate_action(rng.uniform(-1, 1, 100))
    for (mod, name), fn in zip(patched, originals, strict=True):
        setattr(mod, name, timed(fn))
    try:
        held = []
        for _ in range(3):
            inside[0] = 0.0
            t0 = time.thread_time()
            for _ in range(steps):
                for e, ev in enumerate(evs):
                    ev.evaluate_action(AMPLITUDES[e % 3] * rng.uniform(-1, 1, 100))
            total = (time.thread_time() - t0) / (steps * n_envs)
            free = inside[0] / (steps * n_envs)
            held.append((total - free, total))
    finally:
        for (mod, name), fn in zip(patched, originals, strict=True):
            setattr(mod, name, fn)
    gil, total = sorted(held)[1]  # the median of 3
    print(
        f"  {engine:5} per action: CPU {total * 1e6:7.0f} us, GIL-held {gil * 1e6:5.0f} us "
        f"({gil / total:.1%}), compiled without the GIL {(total - gil) * 1e6:7.0f} us"
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--envs", type=int, default=16)
    parser.add_argument("--steps", type=int, default=30, help="vector steps per repeat")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--engines", nargs="+", default=["exact", "fast"])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--split", action="store_true", help="first print the GIL-held share of an action"
    )
    args = parser.parse_args(argv)
    print("load average (1, 5, 15 min): " + ", ".join(f"{v:.2f}" for v in os.getloadavg()))
    if args.split:
        print("GIL-held vs compiled thread CPU, env-by-env loop (10 steps):")
        for engine in args.engines:
            gil_split(engine, args.envs, 10, args.seed)
    print(f"{os.cpu_count()} cores; {args.envs} envs, {args.steps} steps x 100 inputs per repeat")
    worst = np.inf
    for engine in args.engines:
        rng = np.random.default_rng(args.seed)
        loop = evaluators(args.envs, engine)
        batch = BatchedSensorEvaluator(evaluators(args.envs, engine))
        alone = [make_predictor("svr", engine=engine) for _ in range(args.envs)]
        pool = ThreadPoolExecutor(max_workers=max(batch.jobs - 1, 1))
        warm = [AMPLITUDES[e % 3] * rng.uniform(-1, 1, 100) for e in range(args.envs)]
        batch.evaluate_actions(warm)  # compile / load caches and start the threads
        for ev, x in zip(loop, warm, strict=True):
            ev.evaluate_action(x)
        cost = [0.0] * args.envs
        predictors_threaded(alone, warm, pool, batch.jobs, cost)
        ratios = []
        ceilings = []
        for _ in range(args.repeats):
            t_loop = t_batch = cpu_loop = cpu_batch = t_alone = t_alone_par = 0.0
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
                t3 = time.perf_counter()
                f_serial = predictors_serial(alone, row)
                t4 = time.perf_counter()
                f_threaded = predictors_threaded(alone, row, pool, batch.jobs, cost)
                t5 = time.perf_counter()
                t_alone += t4 - t3
                t_alone_par += t5 - t4
                for fa, fb, b in zip(f_threaded, f_serial, ref, strict=True):
                    assert np.array_equal(fa, fb) and np.array_equal(fb, b[1].f)
            ratios.append(t_loop / t_batch)
            ceilings.append(t_alone / t_alone_par)
            n_steps = args.steps * args.envs
            print(
                f"  {engine:5} loop {n_steps / t_loop:8.1f} env-steps/s  batched "
                f"{n_steps / t_batch:8.1f} env-steps/s  ratio {t_loop / t_batch:5.2f}x  "
                f"(cores busy: loop {cpu_loop / t_loop:.2f}, batched {cpu_batch / t_batch:.2f}; "
                f"predictors alone {ceilings[-1]:.2f}x)"
            )
        batch.close()
        pool.shutdown()
        print(
            f"  {engine:5} ratio range {min(ratios):.2f}-{max(ratios):.2f}x (results equal: yes); "
            f"predictors alone, same steps and threads: {min(ceilings):.2f}-{max(ceilings):.2f}x"
        )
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
