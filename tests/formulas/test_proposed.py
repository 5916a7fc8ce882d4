"""Known answers for the proposed method (Eqs. 12-16) and the prototype (Eqs. 17-18).

Tables 1 and 2 of the paper are copied below as literal arrays.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from sgeval import formulas as F

# Table 1: curiosity, pC1 = pC2 = mC1 = mC2 = 1. Rows |dG| = 0, 1, 3, 6; columns |D| = 0, 1, 3, 6.
TABLE1_D = np.array([0.0, 1.0, 3.0, 6.0])
TABLE1_DG = np.array([0.0, 1.0, 3.0, 6.0])
TABLE1 = np.array(
    [
        [0.61, 0.80, 0.37, 0.30],
        [0.80, 1.00, 0.57, 0.50],
        [0.37, 0.57, 0.14, 0.07],
        [0.30, 0.50, 0.07, 0.00],
    ]
)

# Table 2: fear, pF = 0.75, mF1 = mF2 = 15. Rows dG = -6, -3, 0, 3, 6; columns D = -6, -3, 0, 3, 6.
TABLE2_D = np.array([-6.0, -3.0, 0.0, 3.0, 6.0])
TABLE2_DG = np.array([-6.0, -3.0, 0.0, 3.0, 6.0])
TABLE2 = np.array(
    [
        [0.00, 0.00, 0.03, 0.14, 0.25],
        [0.00, 0.09, 0.36, 0.32, 0.14],
        [0.03, 0.36, 1.00, 0.36, 0.03],
        [0.14, 0.32, 0.36, 0.09, 0.00],
        [0.25, 0.14, 0.03, 0.00, 0.00],
    ]
)
TABLE2_CONSTANTS = {"pF": 0.75, "mF1": 15.0, "mF2": 15.0}


def _table1() -> np.ndarray:
    D, dG = np.meshgrid(TABLE1_D, TABLE1_DG)  # rows follow dG, columns follow D
    return F.curiosity(D, dG, pC1=1.0, mC1=1.0, pC2=1.0, mC2=1.0)


def _table2(form: str) -> np.ndarray:
    D, dG = np.meshgrid(TABLE2_D, TABLE2_DG)
    return F.fear(D, dG, form=form, **TABLE2_CONSTANTS)  # type: ignore[arg-type]


# -- Table 1 and Table 2 -------------------------------------------------------------------
def test_curiosity_reproduces_table1() -> None:
    got = _table1()
    assert got.shape == (4, 4)
    np.testing.assert_allclose(got, TABLE1, rtol=0, atol=0.005)


@pytest.mark.parametrize(("row", "col"), [(r, c) for r in range(4) for c in range(4)])
def test_curiosity_table1_each_cell(row: int, col: int) -> None:
    got = float(F.curiosity(TABLE1_D[col], TABLE1_DG[row], pC1=1.0, mC1=1.0, pC2=1.0, mC2=1.0))
    assert abs(got - TABLE1[row, col]) <= 0.005


def test_curiosity_uses_magnitudes_of_D_and_dG() -> None:
    D, dG = np.meshgrid(TABLE1_D, TABLE1_DG)
    neg = F.curiosity(-D, -dG, pC1=1.0, mC1=1.0, pC2=1.0, mC2=1.0)
    np.testing.assert_array_equal(neg, _table1())


def test_fear_multiplicative_reproduces_table2() -> None:
    got = _table2("multiplicative")
    assert got.shape == (5, 5)
    np.testing.assert_allclose(got, TABLE2, rtol=0, atol=0.005)


@pytest.mark.parametrize(("row", "col"), [(r, c) for r in range(5) for c in range(5)])
def test_fear_table2_each_cell(row: int, col: int) -> None:
    got = float(F.fear(TABLE2_D[col], TABLE2_DG[row], **TABLE2_CONSTANTS))
    assert abs(got - TABLE2[row, col]) <= 0.005


def test_fear_default_form_is_multiplicative() -> None:
    np.testing.assert_array_equal(
        F.fear(TABLE2_D[None, :], TABLE2_DG[:, None], **TABLE2_CONSTANTS), _table2("multiplicative")
    )


def test_fear_literal_form_misses_table2_by_a_large_margin() -> None:
    miss = np.abs(_table2("literal") - TABLE2)
    # The literal reading is off by about 0.75 at D = dG = +-6 (0.75 against 0.00).
    assert miss.max() > 0.7
    assert miss.max() == pytest.approx(0.75, abs=0.005)
    # and misses more than a handful of cells, not one by accident
    assert int((miss > 0.005).sum()) >= 8


def test_fear_additive_equals_multiplicative_when_widths_agree() -> None:
    np.testing.assert_allclose(
        _table2("additive"), _table2("multiplicative"), rtol=1e-13, atol=1e-15
    )
    rng = np.random.default_rng(7)
    D, dG = rng.normal(0, 4, size=(2, 200))
    for m in (0.5, 3.0, 40.0):
        a = F.fear(D, dG, pF=0.35, mF1=m, mF2=m, form="additive")
        b = F.fear(D, dG, pF=0.35, mF1=m, mF2=m, form="multiplicative")
        np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-15)


def test_fear_additive_differs_when_widths_differ() -> None:
    a = F.fear(3.0, -1.0, pF=0.35, mF1=20.0, mF2=25.0, form="additive")
    b = F.fear(3.0, -1.0, pF=0.35, mF1=20.0, mF2=25.0, form="multiplicative")
    assert abs(float(a) - float(b)) > 1e-3


# -- Eq. 14 and 15 hand-computed ------------------------------------------------------------
def test_curiosity_hand_computed_defaults() -> None:
    # pC1 = mC1 = 1, pC2 = mC2 = 0.05 (A2 default reading):
    # 0.5 exp(-(2 - 1)^2 / 2) + 0.5 exp(-(0.1 - 0.05)^2 / (2 * 0.05^2)) = 0.5 e^-0.5 + 0.5 e^-0.5
    got = float(F.curiosity(-2.0, 0.1))
    assert got == pytest.approx(math.exp(-0.5), rel=1e-14)
    # Peak of both bumps.
    assert float(F.curiosity(1.0, -0.05)) == pytest.approx(1.0, rel=1e-15)


def test_curiosity_a2_literal_reading() -> None:
    # A2 "literal": pC1 = pC2 = 1, mC = 0.05 on both; at |D| = |dG| = 0 the index is about 0.
    got = float(F.curiosity(0.0, 0.0, pC1=1.0, mC1=0.05, pC2=1.0, mC2=0.05))
    assert got == pytest.approx(math.exp(-0.5 / 0.05**2), rel=1e-10)
    assert got < 1e-80


def test_fear_hand_computed() -> None:
    # D = 2, dG = -1, pF = 0.35, mF1 = 20, mF2 = 25:
    # (0.35 exp(-9 / 20) + 0.65) exp(-1 / 25)
    expected = (0.35 * math.exp(-9 / 20) + 0.65) * math.exp(-1 / 25)
    assert float(F.fear(2.0, -1.0)) == pytest.approx(expected, rel=1e-14)
    expected_add = 0.35 * math.exp(-(9 + 1) / 20) + 0.65 * math.exp(-1 / 25)
    assert float(F.fear(2.0, -1.0, form="additive")) == pytest.approx(expected_add, rel=1e-14)
    expected_lit = 0.35 * math.exp(-9 / 20) + 0.65 * math.exp(-1 / 25)
    assert float(F.fear(2.0, -1.0, form="literal")) == pytest.approx(expected_lit, rel=1e-14)


def test_fear_upper_bound_for_shrinking_error_is_one_minus_pF() -> None:
    # Large error of opposite sign to its change: fear tends to 1 - pF (the paper's remark).
    assert float(F.fear(50.0, -50.0, pF=0.75, mF1=15, mF2=15)) == pytest.approx(0.25, abs=1e-12)


# -- Eqs. 12-13 -------------------------------------------------------------------------------
class TestErrorWindow:
    def test_error_weights(self) -> None:
        np.testing.assert_array_equal(F.error_weights(3), [1.0, 2.0, 3.0])
        np.testing.assert_array_equal(F.error_weights(1), [1.0])
        np.testing.assert_array_equal(
            F.error_weights(3, scheme="exponential", decay=0.5), [0.25, 0.5, 1.0]
        )
        np.testing.assert_array_equal(
            F.error_weights(4, scheme="exponential", decay=1.0), [1.0, 1.0, 1.0, 1.0]
        )

    def test_average_linear(self) -> None:
        # (1 * 1 + 2 * 2 + 3 * 3) / (1 + 2 + 3) = 14 / 6
        assert float(F.average_prediction_error([1.0, 2.0, 3.0])) == pytest.approx(14 / 6)
        assert float(F.average_prediction_error([0.0, 3.0])) == 2.0
        assert float(F.average_prediction_error([-4.0])) == -4.0

    def test_average_exponential_a3(self) -> None:
        # weights 0.25, 0.5, 1: (0.25 + 1 + 3) / 1.75
        got = F.average_prediction_error([1.0, 2.0, 3.0], scheme="exponential", decay=0.5)
        assert float(got) == pytest.approx(4.25 / 1.75, rel=1e-15)

    def test_average_batched(self) -> None:
        got = F.average_prediction_error([[1.0, 2.0, 3.0], [3.0, 0.0, 0.0]])
        np.testing.assert_allclose(got, [14 / 6, 0.5], rtol=1e-15)

    def test_change(self) -> None:
        assert float(F.prediction_error_change(0.5, 0.25)) == 0.25
        np.testing.assert_array_equal(F.prediction_error_change([1.0, -1.0], 1.0), [0.0, -2.0])


def test_predictability_from_curiosity_fear() -> None:
    assert float(F.predictability_from_curiosity_fear(1.0, 0.5)) == 0.75
    np.testing.assert_array_equal(
        F.predictability_from_curiosity_fear([0.0, 0.2], [0.0, 0.6]), [0.0, 0.4]
    )


# -- Eqs. 17-18 (prototype) -------------------------------------------------------------------
class TestPrototype:
    def test_curiosity_prototype(self) -> None:
        assert float(F.curiosity_prototype(1.0)) == 1.0
        assert float(F.curiosity_prototype(0.0)) == pytest.approx(math.exp(-0.5), rel=1e-15)
        assert float(F.curiosity_prototype(-3.0)) == pytest.approx(math.exp(-2.0), rel=1e-15)
        # pC = 2, mC = 0.5: exp(-(1 - 2)^2 / (2 * 0.25)) = e^-2
        got = float(F.curiosity_prototype(1.0, pC=2.0, mC=0.5))
        assert got == pytest.approx(math.exp(-2.0), rel=1e-15)

    def test_fear_prototype(self) -> None:
        assert float(F.fear_prototype(2.0)) == 0.5
        # 1 - 1 / (1 + exp(-3 (3 - 2)))
        assert float(F.fear_prototype(3.0)) == pytest.approx(
            1 - 1 / (1 + math.exp(-3.0)), rel=1e-14
        )
        assert float(F.fear_prototype(-1.0)) == pytest.approx(
            1 - 1 / (1 + math.exp(3.0)), rel=1e-14
        )
        # pF = 1, mF = 0.5 at D = 0: 1 - 1 / (1 + exp(0.5))
        got = float(F.fear_prototype(0.0, pF=1.0, mF=0.5))
        assert got == pytest.approx(1 - 1 / (1 + math.exp(0.5)), rel=1e-14)

    def test_fear_prototype_falls_with_the_error(self) -> None:
        ef = F.fear_prototype(np.linspace(0.0, 6.0, 25))
        assert np.all(np.diff(ef) < 0)
