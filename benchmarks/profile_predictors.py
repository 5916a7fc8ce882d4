"""Where the SVR engines spend their time, on the benchmark mix of bench_predictors.py.

For each engine and configuration, the compiled per-action loop is timed three
ways on the same streams, interleaved: as is; with the solver stopped before
its first iteration (``max_iter=0``: what remains is the kernel, the gamma
rule, the forecast and the bookkeeping); and on empty actions (the Python
call overhead of ``reset`` and ``predict_sequence``).  The solver's share is
the difference.  The fast engine's iterations per input are counted too.

``--per-config`` prints the same split for the fast engine configuration by
configuration, with its iterations and the solver's time per iteration.
``--mix-repeats R`` times only the fast engine over the whole mix, ``R`` times in
one process, and prints the least and the median time per input: the figure to
compare between two commits, run from a worktree of each in turn (the spread of
the least is about 1%, where the ratios to sklearn move by 5-10% between runs).

    python benchmarks/profile_predictors.py [--actions 6] [--per-config]
    python benchmarks/profile_predictors.py --mix-repeats 30
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from sgeval.predictors._numba import engine, warm, window
from sgeval.predictors.svr import SVRPredictor

AMPLITUDES = (0.5, 2.5, 9.5)
FEATURES = ("ar", "time")
GAMMAS: tuple[str | float, ...] = ("scale", 0.5)


def run_action(p: SVRPredictor, psis: np.ndarray, max_iter: int) -> None:
    p.reset()
    out = np.empty(psis.shape[0])
    engine.run(psis, out, tuple(p._st), tuple(p._sc), tuple(p._pr._replace(max_iter=max_iter)))


def fast_iterations(features: str, gamma: str | float, streams: np.ndarray) -> list[int]:
    """Solver iterations of every fitted input (the fast engine, step by step)."""
    p = SVRPredictor(engine="fast", features=features, gamma=gamma)
    its: list[int] = []
    for psis in streams:
        p.reset()
        for psi in psis:
            st, sc, pr = p._st, p._sc, p._pr
            n = int(st.ints[window.I_NP])
            if n >= pr.min_samples:
                g = pr.gamma if pr.gamma > 0 else window.scale_gamma(st.PX, n, sc.v0, sc.v1)
                sc.beta[:n] = st.ap[:n] - st.an[:n]
                toeplitz = warm.kernel(st, sc, n, g, pr.time_features)
                _, it = warm.solve(st, sc, pr, n, toeplitz)
                its.append(it)
            p.update(float(psi))
    return its


def mix(rng: np.random.Generator, actions: int) -> list[tuple[float, str, str | float, np.ndarray]]:
    """The benchmark mix: ``(amplitude, features, gamma, streams)`` of every configuration,
    drawn in this order from ``rng``."""
    return [
        (amplitude, features, gamma, amplitude * rng.uniform(-1.0, 1.0, (actions, 100)))
        for amplitude in AMPLITUDES
        for features in FEATURES
        for gamma in GAMMAS
    ]


def mix_repeats(rng: np.random.Generator, actions: int, repeats: int) -> None:
    """The fast engine alone over the whole mix, ``repeats`` times: least and median
    microseconds per input."""
    runs = [
        (SVRPredictor(engine="fast", features=f, gamma=g), s) for _, f, g, s in mix(rng, actions)
    ]
    for p, streams in runs:
        run_action(p, streams[0], -1)
    n_inputs = sum(s.size for _, s in runs)
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for p, streams in runs:
            for psis in streams:
                run_action(p, psis, -1)
        times.append(1e6 * (time.perf_counter() - t0) / n_inputs)
    print(
        f"fast engine over the mix ({n_inputs} inputs, {repeats} repeats): "
        f"least {min(times):.3f} us per input, median {np.median(times):.3f}"
    )


def per_config(rng: np.random.Generator, actions: int) -> None:
    """The fast engine's time, solver share and iterations, configuration by configuration."""
    print(
        "| A | features | gamma | us/input | without the solver | solver | iterations "
        "(mean / median) | solver us per iteration |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for amplitude, features, gamma, streams in mix(rng, actions):
        p = SVRPredictor(engine="fast", features=features, gamma=gamma)
        run_action(p, streams[0], -1)
        run_action(p, streams[0], 0)
        t = np.zeros(2)
        for _ in range(3):
            for psis in streams:
                for j, mi in enumerate((-1, 0)):
                    t0 = time.perf_counter()
                    run_action(p, psis, mi)
                    t[j] += time.perf_counter() - t0
        t *= 1e6 / (3 * streams.size)
        its = np.array(fast_iterations(features, gamma, streams))
        per_it = (t[0] - t[1]) * streams.size / max(int(its.sum()), 1)
        print(
            f"| {amplitude} | {features} | {gamma} | {t[0]:.2f} | {t[1]:.2f} | "
            f"{100 * (t[0] - t[1]) / t[0]:.0f}% | {its.mean():.1f} / {np.median(its):.0f} | "
            f"{per_it:.3f} |"
        )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--actions", type=int, default=6, help="actions per configuration")
    parser.add_argument("--seed", type=int, default=20250101)
    parser.add_argument(
        "--per-config", action="store_true", help="the fast engine's split per configuration"
    )
    parser.add_argument(
        "--mix-repeats", type=int, default=0, help="time the fast engine alone over the mix"
    )
    args = parser.parse_args(argv)
    print("load average (1, 5, 15 min): " + ", ".join(f"{v:.2f}" for v in os.getloadavg()))
    rng = np.random.default_rng(args.seed)
    if args.mix_repeats > 0:
        mix_repeats(rng, args.actions, args.mix_repeats)
        return 0
    if args.per_config:
        per_config(rng, args.actions)
        return 0
    totals = {e: np.zeros(3) for e in ("exact", "fast")}
    iters: list[int] = []
    n_inputs = 0
    for _, features, gamma, streams in mix(rng, args.actions):
        n_inputs += streams.size
        preds = {e: SVRPredictor(engine=e, features=features, gamma=gamma) for e in totals}
        for p in preds.values():  # compile / load the caches
            run_action(p, streams[0], -1)
            run_action(p, streams[0], 0)
        for psis in streams:
            for e, p in preds.items():
                for k, (x, mi) in enumerate(((psis, -1), (psis, 0), (psis[:0], -1))):
                    t0 = time.perf_counter()
                    run_action(p, x, mi)
                    totals[e][k] += time.perf_counter() - t0
        iters += fast_iterations(features, gamma, streams)
    print(f"{n_inputs} inputs per engine, 12 configurations\n")
    print(
        "| engine | us/input | solver | kernel, gamma rule, forecast, bookkeeping | Python calls |"
    )
    print("|---|---|---|---|---|")
    for e, (full, nosolve, empty) in totals.items():
        solver = full - nosolve
        rest = nosolve - empty
        print(
            f"| {e} | {1e6 * full / n_inputs:.1f} | {100 * solver / full:.0f}% | "
            f"{100 * rest / full:.0f}% | {100 * empty / full:.0f}% |"
        )
    arr = np.array(iters)
    print(
        f"\nfast engine: {arr.mean():.1f} solver iterations per fitted input "
        f"(median {np.median(arr):.0f}, 99th percentile {np.percentile(arr, 99):.0f})"
    )
    print("load average (1, 5, 15 min): " + ", ".join(f"{v:.2f}" for v in os.getloadavg()))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
