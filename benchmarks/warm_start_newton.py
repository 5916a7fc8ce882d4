"""How many solver iterations the fast engine's Newton step saves (``_numba/newton.py``).

An experiment, not a benchmark: it counts solver iterations, which do not depend on
the machine's load.  On the mix of ``bench_predictors.py`` (the seed and streams of
``profile_predictors.py``) it solves every fitted input twice from the previous
multipliers, the new pair at 0, on identical states:

* ``plain``: the warm-started SMO alone (the fast engine before the Newton step);
* ``newton``: :func:`sgeval.predictors._numba.newton.step`, then the same SMO (the fast
  engine as it is).

It prints, per configuration, the mean size of the free set and the mean and median
iterations of both, then the totals.

    python benchmarks/warm_start_newton.py [--actions 6]
"""

from __future__ import annotations

import argparse
import copy

import numpy as np

from sgeval.predictors._numba import newton, warm, window
from sgeval.predictors.svr import SVRPredictor

AMPLITUDES = (0.5, 2.5, 9.5)
FEATURES = ("ar", "time")
GAMMAS: tuple[str | float, ...] = ("scale", 0.5)


def iterations(features: str, gamma: str | float, streams: np.ndarray) -> dict[str, list[int]]:
    """Free-set sizes and both solvers' iterations at every fitted input."""
    p = SVRPredictor(engine="fast", features=features, gamma=gamma)
    out: dict[str, list[int]] = {"free": [], "plain": [], "newton": []}
    for psis in streams:
        p.reset()
        for psi in psis:
            st, sc, pr = p._st, p._sc, p._pr
            n = int(st.ints[window.I_NP])
            if n >= pr.min_samples:
                g = pr.gamma if pr.gamma > 0 else window.scale_gamma(st.PX, n, sc.v0, sc.v1)
                sc.beta[:n] = st.ap[:n] - st.an[:n]
                warm.kernel(st, sc, n, g, pr.time_features)
                ap, an = st.ap[:n], st.an[:n]
                free = np.sum((ap > 0) & (ap < pr.C)) + np.sum((an > 0) & (an < pr.C))
                out["free"].append(int(free))
                twin = window.State(*(copy.copy(a) for a in st))
                _, it = warm.solve(twin, sc, pr, n)
                out["plain"].append(it)
                newton.step(st, sc, pr, n)
                _, it = warm.solve(st, sc, pr, n)
                out["newton"].append(it)
            p.update(float(psi))
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--actions", type=int, default=6, help="actions per configuration")
    parser.add_argument("--seed", type=int, default=20250101)
    args = parser.parse_args(argv)
    rng = np.random.default_rng(args.seed)
    print("| amplitude | features | gamma | free set | plain iterations | newton iterations |")
    print("|---|---|---|---|---|---|")
    total: dict[str, list[int]] = {"plain": [], "newton": []}
    for amplitude in AMPLITUDES:
        for features in FEATURES:
            for gamma in GAMMAS:
                streams = amplitude * rng.uniform(-1.0, 1.0, (args.actions, 100))
                r = iterations(features, gamma, streams)
                cells = [f"{np.mean(r['free']):.1f}"]
                for key in total:
                    total[key] += r[key]
                    cells.append(f"{np.mean(r[key]):.1f} (median {np.median(r[key]):.0f})")
                print(f"| {amplitude} | {features} | {gamma} | " + " | ".join(cells) + " |")
    plain, new = np.mean(total["plain"]), np.mean(total["newton"])
    print(
        f"\n{len(total['plain'])} fitted inputs: plain {plain:.2f}, newton {new:.2f} "
        f"solver iterations per input ({100 * (1 - new / plain):.0f}% fewer)"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
