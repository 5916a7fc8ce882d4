"""The Table 5 audit: verdicts against bounds computed by hand, tables built from known
distributions, the certificates, the JSON output and the command line."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sgeval.audit import (
    MOMENTS,
    AuditSettings,
    audit_case,
    audit_readings,
    format_audit,
    moment_bounds,
)
from sgeval.audit import table5 as T
from sgeval.audit.bounds import ZONE_AMPLITUDES, dg_band
from sgeval.audit.cells import ep_points
from sgeval.cli.main import main
from sgeval.errors import ConfigError
from sgeval.evaluators import PreviousConstants, ProposedConstants, PrototypeConstants
from sgeval.paper.published import PAPER_RESULTS
from sgeval.paper.readings import describe_register

PAPER = PAPER_RESULTS["table5"]
CONSTANTS = {
    "previous": PreviousConstants(),
    "prototype": PrototypeConstants(),
    "proposed": ProposedConstants(),
}


def _table_from(atoms: list[tuple[float, float, float]], mass: list[float], zone: str) -> dict:
    """The Table 5 rows (rounded to 4 decimals, population std) of a known distribution
    over (|D|, sign(D) dG, ES*ET), under A15 = E and the default readings."""
    a, g, eset = (np.array(v, dtype=float) for v in zip(*atoms, strict=True))
    w = np.asarray(mass, dtype=float) / np.sum(mass)
    table: dict = {}
    for m, c in CONSTANTS.items():
        x = np.cbrt(eset * ep_points(m, a, g, c))
        mean = float(w @ x)
        std = math.sqrt(max(float(w @ x**2) - mean**2, 0.0))
        table[m] = {zone: {"mean": round(mean, 4), "std": round(std, 4)}}
    return table


def _check_certificate(result, zone: str, table=PAPER, n: int = 4001) -> None:
    """Re-check a certificate without the audit's cells: sample the domain densely and
    evaluate the combination with the formulas, then the table's side by hand."""
    cert = result.certificate
    lam = cert["multipliers"]
    d_max = AuditSettings().error_bound * ZONE_AMPLITUDES[zone]
    a = np.linspace(0.0, d_max, n)
    eset = np.linspace(0.0, 1.0, 41) if result.assumptions == "free" else np.array([1.0])
    A, C = np.meshgrid(a, eset, indexing="ij")
    A, C = A.ravel(), C.ravel()
    g = dg_band(50) * A  # a point of the band (the mean of the earlier errors is 0)
    avg = result.reading.get("A15", "E")
    total = np.zeros_like(A)
    for name, value in lam.items():
        method, kind = name.split(".")
        ep = ep_points(method, A, g, CONSTANTS[method])
        x = ep if avg == "EP" else np.cbrt(C * ep)
        total += value * (x if kind == "mean" else x**2)
    assert np.max(total) <= cert["pointwise_max"] + 1e-9
    # an outlier's moments lie in [0, 1]: the combination is at most the positive part
    out_max = sum(max(v, 0.0) for v in lam.values())
    assert out_max == pytest.approx(cert["outlier_max"])
    share = cert["outlier_share"]
    mean_max = cert["pointwise_max"] + share * max(out_max - cert["pointwise_max"], 0.0)
    assert mean_max == pytest.approx(cert["mean_max"], abs=1e-12)
    L, U = moment_bounds(table, zone, AuditSettings())
    needed = sum(v * (L if v > 0 else U)[MOMENTS.index(k)] for k, v in lam.items())
    assert needed == pytest.approx(cert["table_min"], abs=1e-12)
    assert needed > mean_max
    assert cert["verified"] is True


# -- verdicts against hand-computed bounds ---------------------------------------------
def test_small_zone_with_es_et_one_is_infeasible_by_the_hand_bound() -> None:
    # |D| <= 2.25 * 0.5 gives E_prev = exp(-D^2/60) >= exp(-1.125^2/60) > the paper's mean.
    floor = math.exp(-(1.125**2) / 60.0)
    assert floor == pytest.approx(0.97913, abs=1e-5)
    assert floor > PAPER["previous"]["small"]["mean"] + 5e-5
    strict = AuditSettings(outlier_share=0.0)
    result = audit_case({"A15": "E"}, "ES=ET=1", "small", settings=strict)
    assert result.feasible is False
    _check_certificate(result, "small")
    # With 1% outliers allowed the previous row alone no longer decides (0.99 * floor is
    # below the mean), but E_proto = EP_proto^(1/3) >= (e^-0.5 + expit(6))/2)^(1/3) on
    # [0, 1.125], so E[proto^2] >= 0.99 * 0.8632 > 0.8219^2 + 0.0890^2 still does.
    assert 0.99 * floor < PAPER["previous"]["small"]["mean"]
    low = ((math.exp(-0.5) + 1 / (1 + math.exp(-6))) / 2) ** (2 / 3)
    assert 0.99 * low > (0.8219 + 5e-5) ** 2 + (0.0890 + 5e-5) ** 2
    result = audit_case({"A15": "E"}, "ES=ET=1", "small")
    assert result.feasible is False
    _check_certificate(result, "small")


def test_small_zone_with_free_es_et_is_infeasible_by_the_ratio_bound() -> None:
    # E_proto / E_prev = EP_proto^(1/3) / exp(-a^2/60) for the same ES*ET: its minimum on
    # [0, 1.125] is at a = 0, (e^-0.5 + expit(6))^(1/3) / 2^(1/3) = 0.9291.
    a = np.linspace(0.0, 1.125, 100001)
    proto = ep_points("prototype", a, a, CONSTANTS["prototype"])
    ratio = np.cbrt(proto) / np.exp(-(a**2) / 60.0)
    assert float(ratio.min()) == pytest.approx(0.92911, abs=1e-5)
    assert float(ratio.min()) * (PAPER["previous"]["small"]["mean"] - 5e-5) > (
        PAPER["prototype"]["small"]["mean"] + 5e-5
    )
    result = audit_case({"A15": "E"}, "free", "small")
    assert result.feasible is False
    assert set(result.certificate["multipliers"]) <= {
        "previous.mean",
        "previous.sq",
        "prototype.mean",
        "prototype.sq",
    }
    _check_certificate(result, "small")


def test_small_zone_under_ep_fails_on_the_std_by_hand() -> None:
    # EP_prev in [exp(-1.125^2/20), 1]: a std of at most half that range, far below 0.0732.
    span = 1.0 - math.exp(-(1.125**2) / 20.0)
    assert span / 2 < PAPER["previous"]["small"]["std"] - 1e-3
    result = audit_case({"A15": "EP"}, "ES=ET=1", "small")
    assert result.feasible is False
    _check_certificate(result, "small")


def test_a_table_made_from_a_known_distribution_is_feasible_and_recovered() -> None:
    zone = "medium"
    k = dg_band(50)
    atoms = [
        (0.3, 0.3 * k, 1.0),
        (1.2, 1.2 * k - 0.05, 1.0),
        (2.5, 2.5 * k + 0.1, 1.0),
        (4.0, 4.0 * k, 1.0),
    ]
    mass = [0.4, 0.3, 0.2, 0.1]
    table = _table_from(atoms, mass, zone)
    result = audit_case({"A15": "E"}, "ES=ET=1", zone, table=table)
    assert result.feasible is True
    d = result.distribution
    L, U = moment_bounds(table, zone, AuditSettings())
    got = np.array([d["moments"][m] for m in MOMENTS])
    assert np.all(got >= L - 1e-8) and np.all(got <= U + 1e-8)
    true_mean = float(np.dot([x[0] for x in atoms], mass))
    lo, hi = d["mean_abs_D_range"]
    assert lo - 1e-9 <= true_mean <= hi + 1e-9
    assert sum(atom["mass"] for atom in d["atoms"]) <= 1.0 + 1e-9


@settings(max_examples=8, deadline=None)
@given(
    st.lists(
        st.tuples(st.floats(0.0, 1.1), st.floats(-1.0, 1.0), st.floats(0.05, 1.0)),
        min_size=1,
        max_size=4,
    ),
    st.sampled_from(["ES=ET=1", "free"]),
)
def test_tables_from_real_distributions_are_never_called_infeasible(atoms, assumptions) -> None:
    # Soundness: the audit may leave a case open, but a table that a distribution on the
    # physical domain produced must never get a certificate.
    zone, d_max, k = "small", 1.125, dg_band(50)
    pts = [(a, k * a + k * d_max * s, c if assumptions == "free" else 1.0) for a, s, c in atoms]
    table = _table_from(pts, [1.0] * len(pts), zone)
    result = audit_case({"A15": "E"}, assumptions, zone, table=table)
    assert result.feasible is not False


def test_moment_bounds_cover_the_rounding_box() -> None:
    s = AuditSettings(min_inputs=None)
    L, U = moment_bounds(PAPER, "large", s)
    m, sd = PAPER["previous"]["large"]["mean"], PAPER["previous"]["large"]["std"]
    assert L[0] == pytest.approx(m - 5e-5) and U[0] == pytest.approx(m + 5e-5)
    assert L[1] == pytest.approx((sd - 5e-5) ** 2 + (m - 5e-5) ** 2)
    assert U[1] == pytest.approx((sd + 5e-5) ** 2 + (m + 5e-5) ** 2)
    L100, _ = moment_bounds(PAPER, "large", AuditSettings())
    assert L100[1] < L[1]  # the ddof allowance only widens


def test_audit_is_deterministic() -> None:
    a = audit_case({"A15": "E", "A16": "mC"}, "ES=ET=1", "large").to_dict()
    b = audit_case({"A15": "E", "A16": "mC"}, "ES=ET=1", "large").to_dict()
    assert a == b


def test_readings_cover_the_scope() -> None:
    cases = audit_readings()
    for rid in ("A15", "A2", "A1", "A16"):
        assert {r[rid] for r, _ in cases} == set(T.AUDIT_IDS[rid])
    assert {r["A6"] for r, _ in cases if "A6" in r} == {"divide", "multiply"}
    assert {a for _, a in cases} == {"ES=ET=1", "free"}
    assert "A16" in describe_register()


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"zone": "huge"}, "zone"),
        ({"assumptions": "some"}, "assumptions"),
        ({"reading": {"A7": "ar-1"}}, "A7"),
        ({"reading": {"A1": "bogus"}}, "A1"),
        ({"table": {"previous": {}}}, "previous"),
    ],
)
def test_bad_arguments_raise_config_errors(kwargs, field) -> None:
    args = {"reading": {}, "assumptions": "ES=ET=1", "zone": "small", **kwargs}
    with pytest.raises(ConfigError, match=field):
        audit_case(args.pop("reading"), args.pop("assumptions"), args.pop("zone"), **args)


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("tolerance", 0.0),
        ("min_inputs", 1),
        ("error_bound", -1.0),
        ("dg_domain", "disc"),
        ("et_min", 2.0),
        ("grid", 2),
        ("max_refinements", -1),
        ("max_cells", 0),
        ("outlier_share", 1.0),
    ],
)
def test_settings_validate(field, value) -> None:
    with pytest.raises(ConfigError, match=field):
        AuditSettings(**{field: value})


# -- the command line -------------------------------------------------------------------
def test_cli_json_schema(capsys) -> None:
    assert main(["audit", "table5", "--json", "--zone", "small"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert len(rows) == len(audit_readings())
    for row in rows:
        assert {"reading", "assumptions", "zone", "feasible"} <= set(row)
        assert row["assumptions"] in ("ES=ET=1", "free") and row["zone"] == "small"
        assert isinstance(row["reading"], dict) and row["reading"]["A15"] in ("E", "EP")
        assert row["feasible"] in (True, False, None)
        if row["feasible"] is False:
            assert row["certificate"]["verified"] is True and "distribution" not in row
        if row["feasible"] is True:
            assert "mean_abs_D" in row["distribution"] and "certificate" not in row


def test_cli_table(capsys) -> None:
    assert main(["audit", "table5", "--zone", "small"]) == 0
    out = capsys.readouterr().out
    assert "Table 5 audit" in out and "A15=E A2=split A1=multiplicative A16=2mC^2" in out
    assert "<=" in out and "cases in" in out


@pytest.mark.parametrize(
    "argv",
    [
        ["audit"],
        ["audit", "table9"],
        ["audit", "table5", "--x"],
        ["audit", "table5", "--zone", "x"],
    ],
)
def test_cli_bad_arguments_give_one_line(argv, capsys) -> None:
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1].startswith("sgeval") and "error" in err[-1]


def test_run_audit_command_refuses_an_unknown_zone() -> None:
    from sgeval.audit import run_audit_command

    with pytest.raises(ConfigError, match="zone"):
        run_audit_command(zones=["huge"])


def test_format_audit_marks() -> None:
    results = [audit_case({"A15": "E"}, "ES=ET=1", "small")]
    text = format_audit(results)
    assert "NO" in text and "for every input within the bounds" in text
