"""Physical bounds of the Table 5 audit: what the error, its trend and the magnitude and
time-variation indices can be in each vibration zone.

The derivations are in ``docs/audit_table5.md``. In short, for a zone of amplitude ``A``
(Eq. 19: ``|psi| <= A``):

* ``|D| <= error_bound * A``. A forecast within the range of the action's inputs gives
  ``|D| <= 2 A``; the bound allows the forecast to overshoot that range by
  ``(error_bound - 2) A``. :func:`measure_error_bounds` measures how often the SVR
  engines break it.
* Eqs. 12-13 with linear weights and a full window of ``b`` errors give
  ``dG = 2 / (b + 1) * (D(n) - mean of the b errors before)`` exactly, so
  ``sign(D) dG`` lies in ``2 / (b + 1) * [|D| - Dmax, |D| + Dmax]`` (the "band"). While
  the window fills (the first ``b - 1`` errors of the stream) ``|dG| <= 4 Dmax / 3``
  (the "box", which also covers the band).
* Eq. 1: ``ES`` falls with ``mu`` (both forms of A6); ``mu`` (the mean of ``|psi|`` over
  the action so far) lies in ``[0, A]`` and the habituation level ``delta`` (a running
  average of ``delta0`` and of every ``mu`` of the run) in ``[0, max(delta0, A_max)]``.
* Eqs. 7-8: ``ET = exp(-d / k)`` with ``d`` growing by 1 for every repeated input, so
  without a bound on the run's length ``ET`` can be anything in ``(0, 1]``.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np

from sgeval import formulas as F
from sgeval._validation import check_positive
from sgeval.envs.sensors import DEFAULT_AMPLITUDES
from sgeval.evaluators.constants import CommonConstants

__all__ = [
    "ZONES",
    "ZONE_AMPLITUDES",
    "dg_band",
    "dg_box",
    "magnitude_range",
    "measure_error_bounds",
]

#: Zone name -> letter of the environments.
ZONES: dict[str, str] = {"small": "s", "medium": "m", "large": "l"}
#: Zone name -> Eq. 19 amplitude ``A``.
ZONE_AMPLITUDES: dict[str, float] = {z: float(DEFAULT_AMPLITUDES[c]) for z, c in ZONES.items()}


def dg_band(b: int) -> float:
    """Slope ``2 / (b + 1)`` of the steady-state relation ``dG = 2/(b+1) (D - mean)``."""
    return 2.0 / (b + 1.0)


def dg_box(d_max: float) -> float:
    """``max |dG|`` over every window length ``m >= 2`` of Eq. 12 (linear weights): the
    coefficients of ``P(m) - P(m-1)`` on the errors have absolute sum ``4 / (m + 1)``."""
    return 4.0 * check_positive("d_max", d_max) / 3.0


def magnitude_range(
    amplitude: float, constants: CommonConstants, *, max_amplitude: float | None = None
) -> tuple[float, float]:
    """The range ``[ES_min, ES_max]`` of Eq. 1 over every input stream of a zone.

    ``mu`` ranges over ``[0, A]`` (A5 ``"abs"``; ``[-A, A]`` for ``"signed"``), ``delta``
    over ``[min(delta0, mu_min'), max(delta0, A_max)]`` where ``mu_min'`` is the lowest
    ``mu`` of any zone. ``ES`` falls with ``mu`` in both forms of A6; in ``delta`` it
    rises (``"divide"``, the exponent's derivative is ``(max - mu) / (N (max - delta)^2)``)
    or peaks at ``delta = mu`` (``"multiply"``, a concave quadratic), so the extremes lie
    at the corners or at ``delta = mu``, which are all evaluated.

    Args:
        amplitude: the zone's ``A``.
        constants: Eq. 1's constants and the A5/A6 readings.
        max_amplitude: the largest amplitude of the run (default: the largest of Eq. 19).
    """
    A = check_positive("amplitude", amplitude)
    a_max = max(ZONE_AMPLITUDES.values()) if max_amplitude is None else max_amplitude
    a_max = min(max(a_max, A), constants.max_value)
    signed = constants.magnitude_input == "signed"
    mu_lo, mu_hi = (-min(A, constants.max_value) if signed else 0.0), min(A, constants.max_value)
    d_lo = min(constants.delta0, -a_max if signed else 0.0)
    d_hi = max(constants.delta0, a_max)

    def es(mu: float, delta: float) -> float:
        return float(
            F.magnitude(
                mu,
                delta,
                max_value=constants.max_value,
                N=constants.N,
                form=constants.magnitude_form,
            )
        )

    low = min(es(mu_hi, d_lo), es(mu_hi, d_hi))
    high = max(es(mu_lo, d) for d in (d_lo, d_hi, min(max(mu_lo, d_lo), d_hi)))
    return low, high


def measure_error_bounds(
    *,
    seeds: Sequence[int] = (0, 1),
    signals: Iterable[str] = ("iid", "per_action"),
    error_bound: float = 2.25,
    layout: str | None = None,
    **svr_options: Any,
) -> list[dict[str, Any]]:
    """Measure ``|D|`` and the forecast's range on the corridor with the SVR predictor.

    Walks the corridor once per seed and signal, forecasting every action's inputs with
    a fresh :class:`~sgeval.predictors.svr.SVRPredictor` (reset per action, as in the
    paper; ``svr_options`` go to its constructor, default the exact engine).

    Returns:
        One row per (signal, zone): ``signal``, ``zone``, ``n`` (inputs), ``max_abs_D_over_A``,
        ``mean_abs_D_over_A``, ``max_abs_f_over_A``, ``frac_over_2A`` (share of inputs with
        ``|D| > 2 A``) and ``frac_over_bound`` (``|D| > error_bound * A``).
    """
    from sgeval.envs.corridor import VibrationCorridor
    from sgeval.predictors import make_predictor, predict_sequence

    check_positive("error_bound", error_bound)
    options = {"engine": "exact", **svr_options}
    rows = []
    for signal in signals:
        per_zone: dict[str, list[tuple[np.ndarray, np.ndarray]]] = {z: [] for z in ZONES}
        for seed in seeds:
            env = VibrationCorridor(layout, signal=signal)
            env.reset(seed=int(seed))
            predictor = make_predictor("svr", **options)
            done = False
            while not done:
                _obs, _r, terminated, truncated, info = env.step(0)
                done = terminated or truncated
                predictor.reset()
                x = np.asarray(info["sensor"], dtype=np.float64)
                zone = next(z for z, c in ZONES.items() if c == info["vibration"])
                per_zone[zone].append((x, predict_sequence(predictor, x)))
        for zone, pairs in per_zone.items():
            if not pairs:
                continue
            A = ZONE_AMPLITUDES[zone]
            x = np.concatenate([p[0] for p in pairs])
            f = np.concatenate([p[1] for p in pairs])
            err = np.abs(x - f)
            rows.append(
                {
                    "signal": signal,
                    "zone": zone,
                    "n": int(x.size),
                    "max_abs_D_over_A": float(err.max() / A),
                    "mean_abs_D_over_A": float(err.mean() / A),
                    "max_abs_f_over_A": float(np.abs(f).max() / A),
                    "frac_over_2A": float(np.mean(err > 2.0 * A)),
                    "frac_over_bound": float(np.mean(err > error_bound * A)),
                }
            )
    return rows
