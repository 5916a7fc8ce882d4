"""Known answers for the base method's equations (Eqs. 1-11), computed by hand."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from sgeval import formulas as F


def _sigmoid_down(x: float) -> float:
    """1 / (1 + exp(x)), the shape of Eq. 1."""
    return 1.0 / (1.0 + math.exp(x))


# -- Eq. 1: magnitude -----------------------------------------------------------------------
class TestMagnitude:
    def test_midpoint_is_one_half(self) -> None:
        # mu at (max + delta) / 2 = (10 + 5) / 2 = 7.5 puts the sigmoid at its centre.
        assert float(F.magnitude(7.5, 5.0)) == 0.5

    @pytest.mark.parametrize(
        ("mu", "delta", "max_value", "N", "expected"),
        [
            # (8 - 7.5) / (0.08 * 5) = 1.25
            (8.0, 5.0, 10.0, 0.08, _sigmoid_down(1.25)),
            # (7 - 7.5) / 0.4 = -1.25
            (7.0, 5.0, 10.0, 0.08, _sigmoid_down(-1.25)),
            # (1 - (4 + 2) / 2) / (0.5 * (4 - 2)) = -2 / 1 = -2
            (1.0, 2.0, 4.0, 0.5, _sigmoid_down(-2.0)),
            # (0.25 - 7.5) / 0.4 = -18.125: calm input, ES close to 1
            (0.25, 5.0, 10.0, 0.08, _sigmoid_down(-18.125)),
        ],
    )
    def test_divide_form(
        self, mu: float, delta: float, max_value: float, N: float, expected: float
    ) -> None:
        got = float(F.magnitude(mu, delta, max_value=max_value, N=N))
        assert got == pytest.approx(expected, rel=1e-14, abs=1e-15)

    def test_known_decimals(self) -> None:
        # 1 / (1 + e^1.25) and 1 / (1 + e^-1.25), to 12 places.
        assert float(F.magnitude(8.0, 5.0)) == pytest.approx(0.222700138825, abs=1e-12)
        assert float(F.magnitude(7.0, 5.0)) == pytest.approx(0.777299861175, abs=1e-12)

    def test_multiply_form_a6(self) -> None:
        # A6 "multiply": (8 - 7.5) * (0.08 * 5) = 0.2
        got = float(F.magnitude(8.0, 5.0, form="multiply"))
        assert got == pytest.approx(_sigmoid_down(0.2), rel=1e-14)
        # (1 - 3) * (0.5 * 2) = -2
        got = float(F.magnitude(1.0, 2.0, max_value=4.0, N=0.5, form="multiply"))
        assert got == pytest.approx(_sigmoid_down(-2.0), rel=1e-14)

    def test_forms_differ_off_centre_and_agree_at_centre(self) -> None:
        assert float(F.magnitude(7.5, 5.0, form="multiply")) == 0.5
        assert float(F.magnitude(9.0, 5.0)) != pytest.approx(
            float(F.magnitude(9.0, 5.0, form="multiply")), abs=0.1
        )

    def test_falls_as_mu_rises(self) -> None:
        es = F.magnitude(np.linspace(0.0, 10.0, 41), 5.0)
        assert np.all(np.diff(es) < 0)

    def test_delta_at_max_is_a_step(self) -> None:
        # The limit delta -> max of Eq. 1 is a step at mu = max.
        got = F.magnitude(np.array([3.0, 10.0, 12.0]), 10.0)
        np.testing.assert_array_equal(got, [1.0, 0.5, 0.0])

    def test_habituation_shifts_the_curve(self) -> None:
        # A higher delta (more habituated) rates the same mu as calmer.
        assert float(F.magnitude(8.0, 7.0)) > float(F.magnitude(8.0, 5.0))


# -- Eq. 2: action mean (A5) ------------------------------------------------------------------
class TestActionMean:
    def test_abs_default(self) -> None:
        np.testing.assert_array_equal(F.action_mean([1.0, -3.0, 5.0]), [1.0, 2.0, 3.0])

    def test_signed_a5(self) -> None:
        got = F.action_mean([1.0, -3.0, 5.0], absolute=False)
        np.testing.assert_array_equal(got, [1.0, -1.0, 1.0])

    def test_batched_last_axis(self) -> None:
        got = F.action_mean([[2.0, 4.0], [-2.0, 0.0]])
        np.testing.assert_array_equal(got, [[2.0, 3.0], [2.0, 1.0]])


# -- Eq. 3: habituation -----------------------------------------------------------------------
class TestHabituation:
    def test_step(self) -> None:
        # 5 + 0.5 * (1 - 5) = 3
        assert float(F.habituation_step(5.0, 1.0, beta=0.5)) == 3.0
        # 5 + 0.001 * (7 - 5) = 5.002
        assert float(F.habituation_step(5.0, 7.0)) == pytest.approx(5.002, abs=1e-15)

    def test_sequence(self) -> None:
        # 5 -> 3 -> 2 -> 0.5 * 2 + 0.5 * 8 = 5
        got = F.habituation([1.0, 1.0, 8.0], delta0=5.0, beta=0.5)
        np.testing.assert_array_equal(got, [3.0, 2.0, 5.0])

    def test_sequence_equals_repeated_steps(self) -> None:
        mu = np.array([0.3, 7.1, 2.2, 9.9])
        d = 4.0
        expected = []
        for m in mu:
            d = float(F.habituation_step(d, m, beta=0.2))
            expected.append(d)
        np.testing.assert_allclose(F.habituation(mu, delta0=4.0, beta=0.2), expected, rtol=1e-15)

    def test_beta_zero_keeps_delta(self) -> None:
        np.testing.assert_array_equal(F.habituation([9.0, 1.0], delta0=5.0, beta=0.0), [5.0, 5.0])


# -- Eqs. 4-5: predictability -----------------------------------------------------------------
class TestPredictability:
    def test_known_answers(self) -> None:
        assert float(F.predictability(0.0)) == 1.0
        assert float(F.predictability(2.0, S=4.0)) == pytest.approx(math.exp(-1.0), rel=1e-15)
        # exp(-(-3)^2 / 20) = exp(-0.45)
        assert float(F.predictability(-3.0)) == pytest.approx(math.exp(-0.45), rel=1e-15)

    def test_symmetric_in_D(self) -> None:
        d = np.array([0.1, 1.0, 4.0])
        np.testing.assert_array_equal(F.predictability(d), F.predictability(-d))

    def test_prediction_error(self) -> None:
        assert float(F.prediction_error(1.5, 0.5)) == 1.0
        np.testing.assert_array_equal(F.prediction_error([1.0, -2.0], [3.0, -2.0]), [-2.0, 0.0])


# -- Eqs. 7-8: time variation (A13) -----------------------------------------------------------
class TestTimeVariation:
    def test_known_answers(self) -> None:
        assert float(F.time_variation(0.0)) == 1.0
        assert float(F.time_variation(250.0)) == pytest.approx(math.exp(-1.0), rel=1e-15)
        assert float(F.time_variation(10.0, k=5.0)) == pytest.approx(math.exp(-2.0), rel=1e-15)

    def test_no_change_counter_step(self) -> None:
        # unchanged input: d + 1; changed input: gamma_t * d.
        assert float(F.no_change_count_step(2.0, 1.0, 1.0)) == 3.0
        assert float(F.no_change_count_step(2.0, 1.0, 1.5)) == pytest.approx(1.98, abs=1e-15)
        got = F.no_change_count_step([2.0, 2.0], [1.0, 1.0], [1.0, 3.0], gamma_t=0.5)
        np.testing.assert_array_equal(got, [3.0, 1.0])

    def test_tolerance_a13(self) -> None:
        # A change of 5e-4 is a change under exact equality, none with tolerance 1e-3.
        assert float(F.no_change_count_step(2.0, 1.0, 1.0005)) == pytest.approx(1.98, abs=1e-15)
        assert float(F.no_change_count_step(2.0, 1.0, 1.0005, tolerance=1e-3)) == 3.0
        # The boundary counts as "no change" (|dpsi| <= tolerance).
        assert float(F.no_change_count_step(0.0, 0.0, 0.5, tolerance=0.5)) == 1.0
        assert float(F.no_change_count_step(4.0, 0.0, 0.75, tolerance=0.5, gamma_t=0.5)) == 2.0

    def test_counter_sequence(self) -> None:
        # psi = 1, 1, 1, 2, 2 from d = 0 (first input counted as a change elsewhere):
        d = 0.0
        psis = [1.0, 1.0, 1.0, 2.0, 2.0]
        out = []
        for prev, cur in itertools.pairwise(psis):
            d = float(F.no_change_count_step(d, prev, cur, gamma_t=0.5))
            out.append(d)
        assert out == [1.0, 2.0, 1.0, 2.0]


# -- Eq. 9: integration -----------------------------------------------------------------------
class TestIntegrate:
    def test_known_answers(self) -> None:
        # within an ulp: NumPy's cbrt is not exact for every exact cube on every CPU
        assert float(F.integrate(1.0, 0.125, 1.0)) == pytest.approx(0.5, rel=2.0**-52)
        assert float(F.integrate(0.8, 0.5, 0.2)) == pytest.approx(0.08 ** (1 / 3), rel=1e-15)
        assert float(F.integrate(0.0, 1.0, 1.0)) == 0.0
        assert float(F.integrate(1.0, 1.0, 1.0)) == 1.0

    def test_is_geometric_mean(self) -> None:
        es, ep, et = 0.9, 0.3, 0.6
        expected = math.exp((math.log(es) + math.log(ep) + math.log(et)) / 3)
        assert float(F.integrate(es, ep, et)) == pytest.approx(expected, rel=1e-14)


# -- Eqs. 10-11: evaluation mean (A10) and reward -----------------------------------------------
class TestEvaluationMeanAndReward:
    def test_plain_mean_default(self) -> None:
        np.testing.assert_array_equal(F.evaluation_mean([1.0, 0.0, 0.5]), [1.0, 0.5, 0.5])
        np.testing.assert_allclose(
            F.evaluation_mean([0.2, 0.4, 0.9, 0.1]), [0.2, 0.3, 0.5, 0.4], rtol=1e-15
        )

    def test_fixed_gamma_e_a10(self) -> None:
        # m1 = 1 (the first evaluation starts the average), m2 = 0.75 * 1 + 0.25 * 0 = 0.75,
        # m3 = 0.75 * 0.75 + 0.25 * 1 = 0.8125
        got = F.evaluation_mean([1.0, 0.0, 1.0], gamma_e=0.25)
        np.testing.assert_allclose(got, [1.0, 0.75, 0.8125], rtol=1e-15)

    def test_gamma_e_one_follows_the_last(self) -> None:
        np.testing.assert_array_equal(F.evaluation_mean([0.3, 0.8], gamma_e=1.0), [0.3, 0.8])

    def test_readings_differ(self) -> None:
        e = [1.0, 0.0, 1.0]
        assert float(F.evaluation_mean(e)[-1]) != float(F.evaluation_mean(e, gamma_e=0.25)[-1])

    def test_step(self) -> None:
        assert float(F.evaluation_mean_step(1.0, 0.0, gamma_e=0.25)) == 0.75
        assert float(F.evaluation_mean_step(0.4, 0.8, gamma_e=0.5)) == pytest.approx(0.6, abs=1e-15)

    def test_reward(self) -> None:
        np.testing.assert_array_equal(F.reward([0.0, 0.25, 0.5, 0.75, 1.0]), [-1, -0.5, 0, 0.5, 1])
