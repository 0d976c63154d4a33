"""Sweep axes, configurations, objectives, ranking, Pareto fronts and sensitivity (no runs)."""

import itertools
import math

import numpy as np
import pandas as pd
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from dwatune.errors import UsageError
from dwatune.planners.dwa.params import DWAParams
from dwatune.profiles import resolve_profile
from dwatune.sweep.grid import configurations, parse_axis, set_value
from dwatune.sweep.rank import pareto_front, parse_objective, rank, sensitivity
from dwatune.sweep.report import report, text_table

SIM = "DWAPlannerROS.sim_time"


def test_lists_keep_their_yaml_types():
    assert parse_axis(f"{SIM}=1.0,1.5,2").values == (1.0, 1.5, 2)
    assert parse_axis("K=true,false").values == (True, False)
    assert parse_axis("K=a,b").values == ("a", "b")


def test_ranges_are_inclusive_without_float_drift():
    assert parse_axis("K=0.1:0.5:0.1").values == (0.1, 0.2, 0.3, 0.4, 0.5)
    assert parse_axis("K=1.0:3.0:0.5").values == (1.0, 1.5, 2.0, 2.5, 3.0)
    assert parse_axis("K=5:30:5").values == (5, 10, 15, 20, 25, 30)
    assert all(isinstance(v, int) for v in parse_axis("K=5:30:5").values)
    assert parse_axis("K=1.0:1.0:0.5").values == (1.0,)
    # The end is kept only when the steps land on it.
    assert parse_axis("K=0:1:0.3").values == (0.0, 0.3, 0.6, 0.9)


@given(st.integers(-1000, 1000), st.integers(0, 400), st.sampled_from(["0.1", "0.05", "0.25", "1"]))
@settings(max_examples=60, deadline=None)
def test_range_values_equal_their_decimal_text(lo, n, step):
    """Every value is the float of its exact decimal (no accumulated error), ends inclusive."""
    a = lo / 100
    b = a + n * float(step)
    values = parse_axis(f"K={a}:{b:.4f}:{step}").values
    assert len(values) == n + 1
    for i, v in enumerate(values):
        assert v == float(f"{a + i * float(step):.6f}")


def test_log_ranges_keep_both_ends():
    values = parse_axis("K=log:0.01:1:5").values
    assert values[0] == 0.01
    assert values[-1] == 1.0
    assert len(values) == 5
    np.testing.assert_allclose(np.diff(np.log(values)), math.log(10) / 2, rtol=1e-9)


@pytest.mark.parametrize(
    ("text", "needle"),
    [
        ("K=3:1:1", "reversed"),
        ("K=1:3:0", "step"),
        ("K=1:3:-1", "step"),
        ("K=log:1:0.1:3", "reversed"),
        ("K=log:0:1:3", "positive"),
        ("K=log:0.1:1:0", "count"),
        ("K=uniform:2:1", "reversed"),
        ("K=int:1.5:3", "whole"),
        ("K=a:b:c", "not a number"),
        ("K=", "KEY=SPEC"),
        ("=1,2", "KEY=SPEC"),
    ],
)
def test_malformed_specs_are_one_line_usage_errors(text, needle):
    with pytest.raises(UsageError, match=needle) as err:
        parse_axis(text)
    assert "\n" not in str(err.value)


def test_grids_multiply_and_zip_pairs():
    a, b = parse_axis("A=1,2,3"), parse_axis("B=10,20,30")
    grid = configurations([a, b])
    assert grid == [{"A": x, "B": y} for x, y in itertools.product((1, 2, 3), (10, 20, 30))]
    assert configurations([a, b], zip_=True) == [
        {"A": 1, "B": 10},
        {"A": 2, "B": 20},
        {"A": 3, "B": 30},
    ]
    with pytest.raises(UsageError, match="--zip"):
        configurations([a, parse_axis("B=1,2")], zip_=True)
    with pytest.raises(UsageError, match="--random"):
        configurations([parse_axis("A=uniform:0:1")])


def test_random_draws_are_seeded_and_stay_in_their_distributions():
    axes = [
        parse_axis("U=uniform:0.5:3"),
        parse_axis("L=loguniform:0.01:1"),
        parse_axis("I=int:5:30"),
        parse_axis("C=choice:true,false"),
        parse_axis("G=1,2,3"),
    ]
    draws = configurations(axes, random=40, seed=7)
    assert draws == configurations(axes, random=40, seed=7)
    assert draws != configurations(axes, random=40, seed=8)
    assert len(draws) == 40
    for d in draws:
        assert 0.5 <= d["U"] <= 3.0
        assert 0.01 <= d["L"] <= 1.0
        assert isinstance(d["I"], int)
        assert 5 <= d["I"] <= 30
        assert d["C"] in (True, False)
        assert d["G"] in (1, 2, 3)
    # A Latin hypercube puts one draw in each of the 40 strata of every axis.
    strata = sorted(int((d["U"] - 0.5) / 2.5 * 40) for d in draws)
    assert len(set(strata)) >= 38
    assert {d["C"] for d in draws} == {True, False}


@pytest.mark.parametrize("value", [1.5, 1e-05, 2, True, "x", 1.0e20])
def test_set_values_read_back_as_the_same_type(value):
    assert yaml.safe_load(set_value(value)) == value
    assert type(yaml.safe_load(set_value(value))) is type(value)


def test_a_written_value_resolves_in_a_profile():
    profile = resolve_profile(DWAParams, (), [f"{SIM}={set_value(1e-05)}"])
    assert profile.entry(SIM).value == 1e-05


def _results():
    rows = []
    for config, (sim, vx) in enumerate(itertools.product((1.0, 2.0), (3, 6))):
        for rec, scale in (("a", 1.0), ("b", 2.0)):
            rows.append(
                {
                    "config": config,
                    "planner": "dwa",
                    "recording": rec,
                    SIM: sim,
                    "vx": vx,
                    "predicted_collisions": float(sim == 2.0) * scale,
                    "no_valid_share": 0.0,
                    "agreement_rmse": 0.1 * sim + 0.01 * vx * scale,
                    "plan_ms_mean": float(vx),
                    "min_clearance_m": 0.5,
                    "status": "ok",
                    "error": "",
                }
            )
    rows.append({**rows[-1], "config": 4, "status": "error", "error": "boom"})
    return pd.DataFrame(rows)


def test_ranking_by_the_default_objective_mean_and_worst():
    results = _results()
    terms = parse_objective("predicted_collisions, no_valid_share, agreement_rmse", list(results))
    ranked = rank(results, terms, [SIM, "vx"])
    assert ranked["config"].tolist() == [0, 1, 2, 3, 4]
    best = ranked.iloc[0]
    assert best["agreement_rmse (mean)"] == pytest.approx(0.1 + 0.01 * 3 * 1.5)
    assert best["agreement_rmse (worst)"] == pytest.approx(0.1 + 0.01 * 3 * 2)
    assert ranked.iloc[2]["predicted_collisions (worst)"] == 2.0
    # The failed configuration ranks last, its objective infinite.
    assert math.isinf(ranked.iloc[-1]["predicted_collisions (mean)"])
    custom = rank(results, parse_objective("-plan_ms_mean", list(results)), [])
    assert custom["config"].iloc[0] in (1, 3)


def test_objectives_name_only_metrics():
    with pytest.raises(UsageError, match="did you mean predicted_collisions"):
        parse_objective("predicted_colisions", ["predicted_collisions"])
    with pytest.raises(UsageError, match="only arithmetic"):
        parse_objective("__import__('os')", ["x"])
    assert parse_objective("abs(x) + 2 * y, x", ["x", "y"]) == ["abs(x) + 2 * y", "x"]


def _dominated_brute(points, i):
    return any(
        all(points[j] <= points[i]) and any(points[j] < points[i])
        for j in range(len(points))
        if j != i
    )


@given(st.lists(st.tuples(st.integers(0, 5), st.integers(0, 5)), min_size=1, max_size=30))
@settings(max_examples=100, deadline=None)
def test_pareto_front_is_exactly_the_undominated_points(pts):
    points = np.array(pts, dtype=float)
    front = set(pareto_front(points).tolist())
    assert front == {i for i in range(len(points)) if not _dominated_brute(points, i)}


def test_sensitivity_main_effects_and_rank_correlation():
    results = _results()
    table = sensitivity(results, [SIM, "vx"], random=False)
    assert table.loc[SIM, "predicted_collisions"] == pytest.approx(1.5)
    assert table.loc["vx", "predicted_collisions"] == 0.0
    assert table.loc["vx", "plan_ms_mean"] == pytest.approx(3.0)
    corr = sensitivity(results, [SIM, "vx"], random=True)
    assert corr.loc["vx", "plan_ms_mean"] == pytest.approx(1.0)


def test_report_tables_are_plain_and_complete():
    manifest = {"axes": [{"key": SIM}, {"key": "vx"}], "definition": {}, "runs": 9}
    text = report(_results(), manifest)
    for needle in ("best configurations", "Pareto front", "sensitivity", "failed runs", "boom"):
        assert needle in text
    table = text_table(["a", "long header"], [[1, "x"], [22.5, "y"]])
    lines = table.splitlines()
    assert lines[0] == "   a  long header"
    assert lines[3] == "22.5  y"
