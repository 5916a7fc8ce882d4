"""Fuzz: every public formula takes hostile data and constants and only raises
sgeval errors; finite data gives no NaN."""

from __future__ import annotations

import inspect
from typing import Any

import numpy as np
import pytest
from hypothesis import example, given
from hypothesis import strategies as st

import sgeval.formulas as F
from _support.fuzz import FUZZ, in_bound, junk, junk_scalar, no_nan, run_clean
from sgeval.errors import ConfigError, InputError
from sgeval.evaluators import ProposedConstants

NAMES = sorted(F.__all__)


def _split(fn: Any) -> tuple[list[str], dict[str, Any]]:
    params = inspect.signature(fn).parameters.values()
    data = [p.name for p in params if p.kind is p.POSITIONAL_OR_KEYWORD]
    consts = {p.name: p.default for p in params if p.kind is p.KEYWORD_ONLY}
    return data, consts


@pytest.mark.parametrize("name", NAMES)
@FUZZ
@given(data=st.data())
def test_hostile_arguments_raise_only_sgeval_errors(name: str, data: st.DataObject) -> None:
    fn = getattr(F, name)
    args, consts = _split(fn)
    values = [data.draw(junk, label=a) for a in args]
    kwargs = {}
    for key, default in consts.items():
        if data.draw(st.booleans(), label=f"replace {key}"):
            kwargs[key] = data.draw(junk_scalar, label=key)
        elif default is not inspect.Parameter.empty:
            kwargs[key] = default
        else:
            kwargs[key] = 0.5
    ok, out = run_clean(lambda: fn(*values, **kwargs))
    if ok:
        assert isinstance(out, np.ndarray)


@st.composite
def _valid_data(draw: st.DrawFn, n_args: int, name: str) -> list[Any]:
    shape = draw(st.sampled_from([(), (1,), (4,), (2, 3)]))
    if name in ("action_mean", "habituation", "evaluation_mean", "average_prediction_error"):
        shape = draw(st.sampled_from([(1,), (5,)]))
    size = int(np.prod(shape)) if shape else 1
    out = []
    for _ in range(n_args):
        flat = draw(st.lists(in_bound, min_size=size, max_size=size))
        out.append(np.reshape(np.asarray(flat, dtype=np.float64), shape))
    return out


@pytest.mark.parametrize("name", [n for n in NAMES if n != "error_weights"])
@FUZZ
@given(data=st.data())
def test_finite_data_within_the_bound_never_gives_nan(name: str, data: st.DataObject) -> None:
    fn = getattr(F, name)
    args, consts = _split(fn)
    kwargs = {k: (0.5 if v is inspect.Parameter.empty else v) for k, v in consts.items()}
    values = data.draw(_valid_data(len(args), name))
    try:
        out = fn(*values, **kwargs)
    except (InputError, ConfigError) as exc:
        # the documented data constraints: d >= 0 (Eq. 7), delta <= max_value (Eq. 1)
        assert name in ("time_variation", "magnitude"), exc
        return
    assert no_nan(out), (name, values)


@given(value=st.just(10**400))
@example(value=10**400)
@FUZZ
def test_reproducer_huge_int_constant(value: int) -> None:
    with pytest.raises(ConfigError, match="N"):
        ProposedConstants(N=value)


def test_reproducers_formula_data() -> None:
    with pytest.raises(InputError, match="mu"):
        F.magnitude(np.nan, 5.0)
    with pytest.raises(InputError, match="psis"):
        F.action_mean(3.0)
    with pytest.raises(InputError, match="broadcast"):
        F.fear(np.zeros(2), np.zeros(3))
    assert float(F.integrate(1e308, 1e308, 0.0)) == 0.0  # inf * 0 is not NaN
