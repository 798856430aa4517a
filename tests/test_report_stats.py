"""The report's statistics on synthetic groups whose answer is known."""

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from vasctk.report.stats import (
    across_seeds,
    iqm,
    outcomes_from_rates,
    probability_of_improvement,
    success_estimates,
    summary_table,
)


def test_groups_that_always_or_never_succeed_have_a_point_interval():
    for outcome in (1.0, 0.0):
        est = success_estimates([np.full(20, outcome)] * 3)
        for e in est.values():
            assert (e.value, e.low, e.high) == (outcome, outcome, outcome)
            assert (e.seeds, e.episodes) == (3, 60)


def test_the_interval_holds_the_true_rate_about_as_often_as_it_claims():
    rng = np.random.default_rng(0)
    true_rate, covered, trials = 0.7, 0, 60
    for i in range(trials):
        groups = [rng.random(40) < true_rate for _ in range(5)]  # 5 seeds × 40 episodes
        est = success_estimates(groups, seed=i)["mean"]
        assert est.low <= est.value <= est.high and est.high - est.low < 0.3
        covered += est.low <= true_rate <= est.high
    assert covered / trials >= 0.85, covered  # a 95 % interval, some slack for 60 trials


def test_the_iqm_ignores_the_outer_quarters():
    assert iqm(np.array([0.0, 0.9, 0.9, 0.9, 0.9, 0.9, 0.9, 1.0])) == 0.9
    est = success_estimates([np.ones(10), np.ones(10), np.ones(10), np.zeros(10)])
    assert est["mean"].value == 0.75 and est["iqm"].value == 1.0


def test_probability_of_improvement_of_a_dominating_and_of_an_equal_group():
    better, worse = np.array([1.0, 0.95, 0.9]), np.array([0.5, 0.6, 0.4])
    p = probability_of_improvement(better, worse)
    assert (p.value, p.low, p.high) == (1.0, 1.0, 1.0)
    assert probability_of_improvement(worse, better).value == 0.0
    same = probability_of_improvement(np.array([0.8, 0.9]), np.array([0.8, 0.9]))
    assert same.value == 0.5 and same.low <= 0.5 <= same.high
    x, y = np.array([0.7, 0.9, 0.8, 1.0]), np.array([0.75, 0.85, 0.6])
    total = probability_of_improvement(x, y).value + probability_of_improvement(y, x).value
    assert np.isclose(total, 1.0)


def test_a_group_of_one_seed_has_no_interval_for_its_improvement():
    """One seed cannot be resampled: the point stands, with no interval (not a certain one)."""
    p = probability_of_improvement(np.array([1.0]), np.array([0.5, 0.6, 0.4]))
    assert p.value == 1.0 and np.isnan(p.low) and np.isnan(p.high)
    one_episode = success_estimates([np.ones(1)])["mean"]
    assert one_episode.value == 1.0 and np.isnan(one_episode.low)


def test_runs_that_differ_only_in_how_they_compute_are_one_condition():
    from vasctk.report.runs import Run, _mark_swept

    runs = [
        Run(Path(f"r{i}"), [f"seed={i}", *extra], None, "complete", tags={"algo": "sac"})
        for i, extra in enumerate([[], [], ["train.learner_threads=1"], ["reward=dense"]])
    ]
    _mark_swept(runs)
    assert [r.swept for r in runs] == [{}, {}, {}, {"reward": "dense"}]


def test_rates_over_episodes_are_expanded_to_the_episodes_they_count():
    table = pd.DataFrame({
        "group": ["a", "a", "b"], "seed": [0, 1, 0], "split": "paper",
        "success": [0.9, 1.0, 0.25], "episodes": [20, 20, 4],
    })  # fmt: skip
    episodes = outcomes_from_rates(table, "20 held-out episodes")
    assert len(episodes) == 44 and episodes.success.sum() == 18 + 20 + 1
    stats_ = summary_table(episodes).set_index("group")
    assert stats_.loc["a", "seeds"] == 2 and stats_.loc["a", "episodes"] == 40
    assert stats_.loc["a", "mean"] == pytest.approx(0.95)
    with pytest.raises(ValueError, match=r"group b seed 0: success 0\.3 is not a count of 4"):
        outcomes_from_rates(table.assign(success=0.3)[2:], "x")


def test_curve_bands_are_the_means_confidence_interval_and_one_seed_has_none():
    seeds = np.array([[0.5, 1.0], [0.7, 1.0], [0.9, 1.0]])  # 3 seeds × 2 steps
    agg = across_seeds(seeds)
    half = 4.302653 * 0.2 / np.sqrt(3)  # t(0.975, 2) × sample std / √n
    assert np.allclose(agg["mean"], [0.7, 1.0]) and np.allclose(agg["std"], [0.2, 0.0])
    assert np.allclose(agg["low"], [0.7 - half, 1.0])
    assert np.allclose(agg["high"], [0.7 + half, 1.0])
    one = across_seeds(seeds[:1])
    assert np.array_equal(one["low"], one["high"]) and np.array_equal(one["low"], seeds[0])
