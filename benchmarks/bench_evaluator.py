"""Whole-evaluator throughput (predictor + equations) against the predictor alone.

Measured side by side in one run on the same seeded streams: for each method
and predictor engine, inputs/s of ``SensorEvaluator.evaluate_action`` and of
the predictor's own ``predict_sequence`` over the same actions, and their
ratio (the target is >= 0.85: the per-input Python overhead is gone). It also
checks on a few actions that ``evaluate_action`` equals ``observe`` input by
input.

    python benchmarks/bench_evaluator.py [--actions 300] [--engines exact fast]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from sgeval import SensorEvaluator
from sgeval.predictors import make_predictor

AMPLITUDES = (0.5, 2.5, 9.5)
METHODS = ("previous", "prototype", "proposed")


def streams(n_actions: int, seed: int = 0) -> list[np.ndarray]:
    """Seeded actions of 100 i.i.d. inputs, cycling through the three vibration levels."""
    rng = np.random.default_rng(seed)
    return [AMPLITUDES[i % 3] * rng.uniform(-1.0, 1.0, 100) for i in range(n_actions)]


def time_predictor(engine: str, actions: list[np.ndarray]) -> float:
    """Seconds for the predictor alone over ``actions``, reset per action as in the evaluator."""
    pred = make_predictor("svr", engine=engine)
    start = time.perf_counter()
    for psis in actions:
        pred.reset()
        pred.predict_sequence(psis)
    return time.perf_counter() - start


def time_evaluator(method: str, engine: str, actions: list[np.ndarray]) -> float:
    """Seconds for the whole evaluator over ``actions``."""
    ev = SensorEvaluator(method, predictor=make_predictor("svr", engine=engine))
    start = time.perf_counter()
    for psis in actions:
        ev.evaluate_action(psis)
    return time.perf_counter() - start


def max_observe_gap(method: str, engine: str, actions: list[np.ndarray]) -> float:
    """Largest |difference| between evaluate_action and observe records over ``actions``."""
    a = SensorEvaluator(method, predictor=make_predictor("svr", engine=engine))
    b = SensorEvaluator(method, predictor=make_predictor("svr", engine=engine))
    gap = 0.0
    for psis in actions:
        _, rec = a.evaluate_action(psis)
        b.begin_action()
        recs = [b.observe(float(x)) for x in psis]
        b.end_action()
        for field in ("f", "E", "EP"):
            ours = np.asarray(getattr(rec, field))
            theirs = np.array([getattr(r, field) for r in recs])
            gap = max(gap, float(np.nanmax(np.abs(ours - theirs))))
    return gap


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--actions", type=int, default=300, help="actions (100 inputs each) per cell"
    )
    parser.add_argument("--engines", nargs="+", default=["exact", "fast"])
    parser.add_argument("--repeats", type=int, default=5, help="best of N interleaved timings")
    args = parser.parse_args(argv)
    actions = streams(args.actions)
    n_inputs = 100 * len(actions)
    print(f"{n_inputs} inputs per measurement, best of {args.repeats}\n")
    print(
        f"{'engine':8} {'method':10} {'predictor in/s':>15} {'evaluator in/s':>15} {'ratio':>7}  "
        f"{'max|eval-observe|':>18}"
    )
    worst = 1.0
    for engine in args.engines:
        time_predictor(engine, actions[:3])  # compile before timing
        time_evaluator("proposed", engine, actions[:3])
        for method in METHODS:
            # Interleaved, so a burst of load on the machine hits both sides alike.
            pairs = [
                (time_predictor(engine, actions), time_evaluator(method, engine, actions))
                for _ in range(args.repeats)
            ]
            t_pred = min(p for p, _ in pairs)
            t_eval = min(e for _, e in pairs)
            ratio = t_pred / t_eval
            worst = min(worst, ratio)
            gap = max_observe_gap(method, engine, actions[:6])
            print(
                f"{engine:8} {method:10} {n_inputs / t_pred:15,.0f} {n_inputs / t_eval:15,.0f} "
                f"{ratio:7.3f}  {gap:18.2e}"
            )
    verdict = "MET" if worst >= 0.85 else "NOT MET"
    print(
        "\ntarget: evaluator >= 85% of the predictor's throughput: "
        f"worst ratio {worst:.3f} -> {verdict}"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
