"""Benchmark of the forecasters: speed and agreement with scikit-learn, side by side.

Every engine runs on the same seeded streams (i.i.d. vibration ``psi = A U``,
``U ~ Uniform(-1, 1)``, ``A`` in 0.5 / 2.5 / 9.5, 100 inputs per action, reset
at each action) for each configuration (AR window 1 and time features, gamma
"scale" and 0.5).  The engines take turns action by action, so that a busy
machine slows them alike.  Reported: inputs per second of the ``sklearn``,
``exact`` and ``fast`` SVR engines and of KRR and RLS, the ratio of each to
``sklearn``, and the largest forecast difference of ``exact`` and ``fast``
against ``sklearn``.  Numba compile (or cache load) time is measured by a
warm-up before timing and reported separately.

Usage::

    python benchmarks/bench_predictors.py            # >= 20,000 inputs per engine
    python benchmarks/bench_predictors.py --quick    # a smoke run
    python benchmarks/bench_predictors.py --inputs 40000
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from sgeval.predictors.krr import KRRPredictor
from sgeval.predictors.rls import RLSPredictor
from sgeval.predictors.svr import SVRPredictor

AMPLITUDES = (0.5, 2.5, 9.5)
FEATURES = ("ar", "time")
GAMMAS: tuple[str | float, ...] = ("scale", 0.5)
ACTION = 100
ENGINES = ("sklearn", "exact", "fast", "krr", "rls")
# A fixed-gamma incremental update needs one kernel row (n exp) and a few O(n^2) passes:
# about 1-3 million inputs/s on one core; 2e6 is used as the reference bound.
PHYSICAL_BOUND = 2.0e6


@dataclass
class Tally:
    seconds: float = 0.0
    inputs: int = 0
    worst_df: float = 0.0
    per_config: dict[str, tuple[float, int, float]] = field(default_factory=dict)

    @property
    def rate(self) -> float:
        return self.inputs / self.seconds if self.seconds > 0 else math.nan


def make(engine: str, features: str, gamma: str | float) -> Any:
    if engine in ("sklearn", "exact", "fast"):
        return SVRPredictor(engine=engine, features=features, gamma=gamma)
    if engine == "krr":
        return KRRPredictor(features=features, gamma=1.0 if gamma == "scale" else float(gamma))
    return RLSPredictor(window=1)


def timed_action(p: Any, psis: np.ndarray) -> tuple[np.ndarray, float]:
    t0 = time.perf_counter()
    p.reset()
    out = p.predict_sequence(psis)
    return out, time.perf_counter() - t0


def warm_up() -> dict[str, float]:
    """First call of every compiled path (numba compile, or load from its cache)."""
    psis = np.random.default_rng(0).uniform(-1, 1, ACTION)
    seconds: dict[str, float] = {}
    for engine in ENGINES[1:]:
        t0 = time.perf_counter()
        for features in FEATURES:
            for gamma in GAMMAS:
                p = make(engine, features, gamma)
                p.predict_sequence(psis)
                p.reset()
                for psi in psis[:3]:
                    p.predict_next()
                    p.update(float(psi))
        seconds[engine] = time.perf_counter() - t0
    t0 = time.perf_counter()
    make("sklearn", "ar", "scale").predict_sequence(psis[:5])
    seconds["sklearn"] = time.perf_counter() - t0  # import of scikit-learn
    return seconds


def run(n_inputs: int, seed: int) -> dict[str, Tally]:
    configs = [(a, f, g) for a in AMPLITUDES for f in FEATURES for g in GAMMAS]
    actions_per_config = max(1, math.ceil(n_inputs / (len(configs) * ACTION)))
    tallies = {e: Tally() for e in ENGINES}
    rng = np.random.default_rng(seed)
    for amplitude, features, gamma in configs:
        name = f"A={amplitude:<3} {features:<4} gamma={gamma!s:<5}"
        streams = amplitude * rng.uniform(-1.0, 1.0, (actions_per_config, ACTION))
        predictors = {e: make(e, features, gamma) for e in ENGINES}
        secs = dict.fromkeys(ENGINES, 0.0)
        worst = dict.fromkeys(ENGINES, 0.0)
        for psis in streams:
            ref, dt = timed_action(predictors["sklearn"], psis)
            secs["sklearn"] += dt
            for e in ENGINES[1:]:
                out, dt = timed_action(predictors[e], psis)
                secs[e] += dt
                worst[e] = max(worst[e], float(np.max(np.abs(out - ref))))
        for e in ENGINES:
            t = tallies[e]
            t.seconds += secs[e]
            t.inputs += streams.size
            t.worst_df = max(t.worst_df, worst[e])
            t.per_config[name] = (streams.size / secs[e], streams.size, worst[e])
    return tallies


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--inputs", type=int, default=20_000, help="inputs per engine (total)")
    parser.add_argument("--quick", action="store_true", help="a short smoke run (2,400 inputs)")
    parser.add_argument("--seed", type=int, default=20250101)
    args = parser.parse_args(argv)
    n_inputs = 2_400 if args.quick else args.inputs

    warm = warm_up()
    print("warm-up (numba compile or cache load; scikit-learn import), excluded from timing:")
    print("  " + ", ".join(f"{e} {warm[e]:.2f} s" for e in ENGINES))

    tallies = run(n_inputs, args.seed)
    sk = tallies["sklearn"]
    print(
        f"\nper configuration (inputs/s; x sklearn; max |f - f_sklearn|), {ACTION} inputs/action:"
    )
    for name in sk.per_config:
        cells = []
        for e in ENGINES:
            rate, _, worst = tallies[e].per_config[name]
            ratio = rate / sk.per_config[name][0]
            if e == "sklearn":
                cells.append(f"sklearn {rate:7.0f}/s")
            elif e in ("exact", "fast"):
                cells.append(f"{e} {rate:8.0f}/s {ratio:6.1f}x df={worst:.1e}")
            else:
                cells.append(f"{e} {rate:8.0f}/s {ratio:6.0f}x")
        print(f"  {name}: " + " | ".join(cells))

    print(f"\nall configurations, {sk.inputs} inputs per engine:")
    for e in ENGINES:
        t = tallies[e]
        line = f"  {e:<8} {t.rate:10.0f} inputs/s  {t.rate / sk.rate:7.1f}x sklearn"
        if e in ("exact", "fast"):
            line += f"  max|df| vs sklearn = {t.worst_df:.3e}"
        if e != "sklearn":
            line += (
                f"  ({100 * t.rate / PHYSICAL_BOUND:.1f}% of ~{PHYSICAL_BOUND:.0e} inputs/s bound)"
            )
        print(line)
    print(
        "  (bound: an exact incremental update with fixed gamma needs one new kernel row and a few"
        " O(n^2) passes, ~1-3 million inputs/s; gamma='scale' changes every kernel entry per input)"
    )

    exact_ratio = tallies["exact"].rate / sk.rate
    fast_ratio = tallies["fast"].rate / sk.rate
    checks = [
        (f"exact >= 20x sklearn ({exact_ratio:.1f}x)", exact_ratio >= 20.0),
        (f"fast >= 60x sklearn ({fast_ratio:.1f}x)", fast_ratio >= 60.0),
        (
            f"exact max|df| <= 1e-9 over {tallies['exact'].inputs} inputs "
            f"({tallies['exact'].worst_df:.3e})",
            tallies["exact"].worst_df <= 1e-9,
        ),
    ]
    print()
    for text, ok in checks:
        print(f"TARGET {text}: {'MET' if ok else 'NOT MET'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
