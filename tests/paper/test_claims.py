"""The pre-registered Table 9 claim tests (sgeval.paper.claims)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from _support.paper_configs import tiny9
from sgeval.errors import ConfigError
from sgeval.paper import run_experiment
from sgeval.paper.claims import (
    CONVERGED,
    NEVER_CONVERGED,
    claim_tests,
    claim_windows,
    claims_by_option_set,
    claims_markdown,
)


def test_windows_of_the_paper_protocol() -> None:
    assert claim_windows(800, 400) == ((301, 400), (701, 800))
    assert claim_windows(8, 4) == ((4, 4), (8, 8))
    assert claim_windows(3, 5) == ((3, 3),)


def _acts(prev: float, proto: float, prop: float, *, seeds: int = 3) -> dict:  # type: ignore[type-arg]
    return {
        m: np.full((seeds, 800), v)
        for m, v in zip(("previous", "prototype", "proposed"), (prev, proto, prop), strict=True)
    }


def test_the_paper_s_own_picture_passes_c1_and_c2() -> None:
    # Table 9's means per trial: 99.7 / 25.3 / 25.1
    out = claim_tests(_acts(99.7, 25.3, 25.1), trials=800, switch_after=400)
    assert out["C1"] and out["C2a"] and out["C2b"] and out["C2"]
    assert out["windows"]["prototype"] == [pytest.approx(25.3), pytest.approx(25.3)]
    assert out["totals"]["previous"]["mean"] == pytest.approx(79_760.0)


def test_thresholds_are_inclusive_and_each_window_counts() -> None:
    assert claim_tests(_acts(NEVER_CONVERGED, CONVERGED, CONVERGED), trials=800, switch_after=400)[
        "C2"
    ]
    acts = _acts(100, 20, 20)
    acts["proposed"][:, 700:] = 31  # converged before the switch, not after
    out = claim_tests(acts, trials=800, switch_after=400)
    assert out["C2a"] and not out["C2b"] and not out["C2"]
    acts["previous"][:, 300:400] = 80  # previous converged in W1 only
    assert not claim_tests(acts, trials=800, switch_after=400)["C1"]


def test_c3_needs_both_a_lower_mean_and_a_lower_std() -> None:
    acts = _acts(100, 25, 25)
    acts["prototype"][0, 0] += 1  # prototype: a higher mean and a little spread
    acts["proposed"][:, 0] = [10, 20, 30]  # proposed: lower mean but more spread
    out = claim_tests(acts, trials=800, switch_after=400)
    tot_q, tot_p = acts["prototype"].sum(axis=1), acts["proposed"].sum(axis=1)
    assert tot_p.mean() < tot_q.mean() and tot_p.std(ddof=1) > tot_q.std(ddof=1)
    assert out["C3"] is False
    acts["proposed"][:, 0] = [24, 24, 24]
    assert claim_tests(acts, trials=800, switch_after=400)["C3"] is True


def test_missing_methods_or_no_switch_give_none() -> None:
    acts = {"previous": np.full((2, 10), 100.0)}
    out = claim_tests(acts, trials=10, switch_after=10)
    assert out["C1"] is None and out["C2"] is None and out["C3"] is None
    one_seed = _acts(100, 20, 20, seeds=1)
    assert claim_tests(one_seed, trials=800, switch_after=400)["C3"] is None


def test_bad_shapes_are_rejected() -> None:
    with pytest.raises(ConfigError, match="shape"):
        claim_tests({"previous": np.zeros((2, 5))}, trials=8, switch_after=4)


@settings(max_examples=30, deadline=None)
@given(
    st.lists(st.integers(1, 100), min_size=16, max_size=16),
    st.lists(st.integers(1, 100), min_size=16, max_size=16),
)
def test_c2_matches_a_direct_reading(proto: list[int], prop: list[int]) -> None:
    acts = {"prototype": np.array(proto).reshape(2, 8), "proposed": np.array(prop).reshape(2, 8)}
    out = claim_tests(acts, trials=8, switch_after=4)
    w = {m: (a[:, 3].mean(), a[:, 7].mean()) for m, a in acts.items()}
    assert out["C2a"] == all(v[0] <= CONVERGED for v in w.values())
    assert out["C2b"] == all(v[1] <= CONVERGED for v in w.values())


def test_claims_of_a_real_run_match_its_trials(tmp_path) -> None:  # type: ignore[no-untyped-def]
    cfg = tiny9()
    result = run_experiment(cfg, tmp_path / "run", jobs=1, progress=False)
    claims = claims_by_option_set(
        result.table("trials"),
        trials=cfg.trials,
        switch_after=cfg.switch_after,
        methods=cfg.methods,
    )
    assert list(claims) == ["base"]
    for method in cfg.methods:
        acts = np.vstack(
            [result.result(method, s).tables["trials"]["actions"] for s in cfg.seed_list]
        )
        expected = [acts[:, 3].mean(), acts[:, 7].mean()]  # W1 = trial 4, W2 = trial 8
        assert claims["base"]["windows"][method] == pytest.approx(expected)
        assert claims["base"]["totals"][method]["mean"] == pytest.approx(acts.sum(1).mean())
    text = claims_markdown(claims)
    assert "| base |" in text and "C3 holds on" in text
