"""eval.json's statistics: unfinished episodes as failures, the across-seed interval, --compare."""

import json
import types

import numpy as np
import pytest
from scipy import stats

from jaxsoccer import evaluate
from jaxsoccer.algos import common
from jaxsoccer.algos import config as C
from jaxsoccer.util.stats import across_seeds, compare_samples


def test_across_seeds_is_the_student_t_interval_of_the_seed_means():
    rates = [0.8, 0.9, 0.85, 0.95]
    got = across_seeds(rates)
    m, sd = np.mean(rates), np.std(rates, ddof=1)
    half = stats.t.ppf(0.975, 3) * sd / 2.0
    assert got["mean"] == pytest.approx(m) and got["seeds"] == 4
    assert got["ci95"] == pytest.approx([m - half, m + half])
    assert across_seeds([0.7])["ci95"] is None  # one seed says nothing about seed-to-seed spread


def test_compare_samples_runs_both_two_sided_tests():
    a, b = [1, 1, 1, 0, 1, 1, 1, 1], [0, 0, 1, 0, 0, 1, 0, 0]
    got = compare_samples(a, b)
    assert got["mann_whitney_u"]["p_value"] == pytest.approx(stats.mannwhitneyu(a, b, alternative="two-sided").pvalue)
    assert got["welch_t"]["p_value"] == pytest.approx(stats.ttest_ind(a, b, equal_var=False).pvalue)
    assert compare_samples([1], [0, 1])["mann_whitney_u"] is None


def _fake_eval(status, finished, defense=False):
    """A report from hand-built per-episode arrays (S seeds x N episodes), as evaluate builds it."""
    S, N = status.shape
    o = {
        "finished": finished,
        "status": status,
        "untouched": np.zeros((S, N), bool),
        "return": np.zeros((S, N)),
        "length": np.ones((S, N)),
        "goals": np.zeros((S, N, 1)),
        "passes": np.zeros((S, N, 1)),
        "assists": np.zeros((S, N, 1)),
    }
    cfg = C.from_dict({"env": {"scenario": "defense_1v2" if defense else "1v0"}})
    return evaluate._report(cfg, o, {}, types.SimpleNamespace(num_agents=1))


def test_unfinished_episodes_count_as_failures():
    G, O = common.GOAL, common.STATUS_NAMES.index("OUT_OF_BOUNDS")
    status = np.array([[G, G, O, 0], [G, O, O, O]])
    finished = np.array([[True, True, True, False], [True, True, True, True]])
    rep = _fake_eval(status, finished)
    assert rep["episodes"] == 8 and rep["finished_episodes"] == 7 and rep["unfinished_episodes"] == 1
    assert rep["goal_rate"] == pytest.approx(3 / 8)  # the unfinished one is not a goal
    assert rep["status_counts"]["IN_GAME"] == 1 and sum(rep["status_counts"].values()) == 8
    assert rep["per_seed_goal_rate"] == [0.5, 0.25]
    assert rep["goal_rate_across_seeds"]["mean"] == pytest.approx(0.375)
    # defense: an unfinished trial is not defended either
    d = _fake_eval(status, finished, defense=True)
    assert d["defense_success_rate"] == pytest.approx(4 / 8)


def test_compare_runs_reads_two_eval_files(tmp_path):
    G, O = common.GOAL, common.STATUS_NAMES.index("OUT_OF_BOUNDS")
    rng = np.random.default_rng(0)
    runs = []
    for name, p in (("a", 0.9), ("b", 0.5)):
        status = np.where(rng.random((3, 200)) < p, G, O)
        rep = _fake_eval(status, np.ones((3, 200), bool))
        d = tmp_path / name
        d.mkdir()
        (d / "eval.json").write_text(json.dumps(rep))
        runs.append(str(d))
    out = tmp_path / "cmp.json"
    assert evaluate.main(["--compare", runs[0], runs[1], "--output", str(out)]) == 0
    res = json.loads(out.read_text())
    assert res["per_episode"]["n_a"] == 600 and res["per_seed"]["n_a"] == 3
    assert res["per_episode"]["mann_whitney_u"]["p_value"] < 1e-6 and res["per_episode"]["mean_a"] > res["per_episode"]["mean_b"]
    # a folder without eval.json: a clear error, exit 2
    assert evaluate.main(["--compare", runs[0], str(tmp_path)]) == 2
