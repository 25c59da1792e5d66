"""Statistics of evaluation results (scipy.stats underneath)."""

from __future__ import annotations

from typing import Tuple

from scipy import stats


def wilson_interval(successes: int, n: int, confidence: float = 0.95) -> Tuple[float, float]:
    """Wilson score interval (lo, hi) of a binomial proportion; (0, 1) when n == 0."""
    if n <= 0:
        return 0.0, 1.0
    ci = stats.binomtest(int(successes), int(n)).proportion_ci(confidence_level=confidence, method="wilson")
    return float(ci.low), float(ci.high)


def across_seeds(rates, confidence: float = 0.95) -> dict:
    """The across-seed estimate of a rate: the mean of the per-seed rates with its Student-t
    interval ``mean +- t * sd / sqrt(S)`` (``ci95`` None with fewer than 2 seeds). This is the
    uncertainty of a claim about the algorithm (seeds vary); a pooled binomial interval over every
    episode of every seed is narrower and speaks only of the trained policies at hand."""
    import numpy as np

    r = np.asarray(list(rates), np.float64)
    S = int(r.size)
    out = {"mean": float(r.mean()) if S else float("nan"), "seeds": S, "sd": float(r.std(ddof=1)) if S > 1 else None, "ci95": None}
    if S > 1:
        half = float(stats.t.ppf(0.5 + confidence / 2, S - 1) * r.std(ddof=1) / np.sqrt(S))
        out["ci95"] = [out["mean"] - half, out["mean"] + half]
    return out


def compare_samples(a, b) -> dict:
    """Two-sided Mann-Whitney U and Welch's t-test of samples ``a`` against ``b`` (each needs >= 2
    values; a test that cannot be computed, e.g. both samples constant, reports NaN)."""
    import numpy as np

    a, b = np.asarray(list(a), np.float64), np.asarray(list(b), np.float64)
    res = {"n_a": int(a.size), "n_b": int(b.size), "mean_a": float(a.mean()) if a.size else float("nan"), "mean_b": float(b.mean()) if b.size else float("nan")}
    if a.size < 2 or b.size < 2:
        res["mann_whitney_u"] = res["welch_t"] = None
        res["note"] = "needs >= 2 values in each sample"
        return res
    mw = stats.mannwhitneyu(a, b, alternative="two-sided")
    with np.errstate(all="ignore"):
        wt = stats.ttest_ind(a, b, equal_var=False)
    res["mann_whitney_u"] = {"statistic": float(mw.statistic), "p_value": float(mw.pvalue)}
    res["welch_t"] = {"statistic": float(wt.statistic), "p_value": float(wt.pvalue)}
    return res
