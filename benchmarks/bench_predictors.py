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
import os
import sys
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numba import njit

from sgeval.predictors._numba import numerics
from sgeval.predictors.krr import KRRPredictor
from sgeval.predictors.rls import RLSPredictor
from sgeval.predictors.svr import SVRPredictor

AMPLITUDES = (0.5, 2.5, 9.5)
FEATURES = ("ar", "time")
GAMMAS: tuple[str | float, ...] = ("scale", 0.5)
ACTION = 100
ENGINES = ("sklearn", "exact", "fast", "krr", "rls")


# --------------------------------------------------------------------------- physical bound


@njit(cache=True, error_model="numpy")
def _bound_loop(
    n_exp: Any, n_pairs: Any, x: Any, out: Any, K: Any, f: Any, accurate: bool
) -> float:
    """The least work of each input: ``n_exp[k]`` vectorised exps (``exp_fast``, as the
    bit-exact kernel needs, or the fast engine's ``exp_poly7``) and one ``n x n``
    multiply-add pass (re-forming ``f = K beta``)."""
    acc = 0.0
    for k in range(n_exp.shape[0]):
        m = n_exp[k]
        n = n_pairs[k]
        if accurate:
            for t in range(m):
                out[t] = numerics.exp_fast(x[t])
        else:
            for t in range(m):
                out[t] = numerics.exp_poly7(x[t])
        for s in range(n):
            b = out[s]
            row = K[s]
            for t in range(n):
                f[t] += row[t] * b
        acc += out[m - 1] + f[n - 1] if n > 0 else out[0]
    return acc


def work_per_input(features: str, gamma: str | float) -> tuple[np.ndarray, np.ndarray]:
    """Exps and pairs of each fitted input of one action: gamma "scale" changes every
    kernel entry (``n(n+1)/2`` exps with AR features, ``n`` with time features, whose
    kernel is Toeplitz); a fixed gamma needs one new row (``n``); the forecast ``n`` more."""
    ns = np.array([j - 1 if features == "ar" else j for j in range(ACTION)], dtype=np.int64)
    ns = ns[ns >= 1]
    full = gamma == "scale" and features == "ar"
    kernel = ns * (ns + 1) // 2 if full else ns.copy()
    return kernel + ns, ns


def measure_bound(repeats: int = 5) -> dict[str, float]:
    """Seconds per input of the least work, exact-grade and fast-grade exps, over the
    benchmark mix (every configuration, equal inputs; unfitted inputs count as free)."""
    parts = [work_per_input(f, g) for f in FEATURES for g in GAMMAS]
    n_exp = np.concatenate([p[0] for p in parts])
    n_pairs = np.concatenate([p[1] for p in parts])
    n_inputs = len(FEATURES) * len(GAMMAS) * ACTION
    rng = np.random.default_rng(0)
    x = -rng.uniform(0.0, 30.0, int(n_exp.max()))
    out = np.empty_like(x)
    K = rng.uniform(0.0, 1.0, (ACTION, ACTION))
    f = np.zeros(ACTION)
    seconds: dict[str, float] = {}
    for name, accurate in (("exact", True), ("fast", False)):
        _bound_loop(n_exp[:2], n_pairs[:2], x, out, K, f, accurate)  # compile
        best = math.inf
        for _ in range(repeats):
            t0 = time.perf_counter()
            _bound_loop(n_exp, n_pairs, x, out, K, f, accurate)
            best = min(best, time.perf_counter() - t0)
        seconds[name] = best / n_inputs
    return seconds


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


def run(n_inputs: int, seed: int, bounds: list[dict[str, float]]) -> dict[str, Tally]:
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
        bounds.append(measure_bound(repeats=3))  # sampled through the run, like the load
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

    print("load average (1, 5, 15 min): " + ", ".join(f"{v:.2f}" for v in os.getloadavg()))
    warm = warm_up()
    print("warm-up (numba compile or cache load; scikit-learn import), excluded from timing:")
    print("  " + ", ".join(f"{e} {warm[e]:.2f} s" for e in ENGINES))

    samples: list[dict[str, float]] = []
    tallies = run(n_inputs, args.seed, samples)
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

    bound = {e: float(np.mean([b[e] for b in samples])) for e in ("exact", "fast")}
    print(f"\nall configurations, {sk.inputs} inputs per engine:")
    for e in ENGINES:
        t = tallies[e]
        line = f"  {e:<8} {t.rate:10.0f} inputs/s  {t.rate / sk.rate:7.1f}x sklearn"
        if e in ("exact", "fast"):
            line += f"  max|df| vs sklearn = {t.worst_df:.3e}"
            line += f"  {100 * bound[e] * t.rate:5.1f}% of its bound"
        print(line)
    print(
        "  bound (least work per input, sampled after each configuration: the exps it needs at"
        " each input's n, exact-grade or fast-grade, and one n x n multiply-add pass): "
        f"exact {1e6 * bound['exact']:.2f} us, fast {1e6 * bound['fast']:.2f} us per input"
    )
    print("  load average (1, 5, 15 min): " + ", ".join(f"{v:.2f}" for v in os.getloadavg()))

    exact_ratio = tallies["exact"].rate / sk.rate
    fast_ratio = tallies["fast"].rate / sk.rate
    checks = [
        (f"exact >= 30x sklearn ({exact_ratio:.1f}x)", exact_ratio >= 30.0),
        (f"fast >= 200x sklearn ({fast_ratio:.1f}x)", fast_ratio >= 200.0),
        (
            f"exact max|df| == 0 over {tallies['exact'].inputs} inputs "
            f"({tallies['exact'].worst_df:.3e})",
            tallies["exact"].worst_df == 0.0,
        ),
        (
            f"fast max|df| <= 5e-2 ({tallies['fast'].worst_df:.3e})",
            tallies["fast"].worst_df <= 5e-2,
        ),
    ]
    print()
    for text, ok in checks:
        print(f"TARGET {text}: {'MET' if ok else 'NOT MET'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
