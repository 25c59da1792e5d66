"""Issue 16's statistical check (slow): five simple high-level policies on 1v0 and 1v1, 500 trials
each, against the real HFO server's figures. A cell passes when the goal share (and, where the
real figure is known, the out-of-bounds / out-of-time share) is within 5 points.

Cells still outside are marked ``xfail(strict=True)`` with the measured gap, so that a change
bringing one within tolerance turns it into a failure to remove the mark. The measured figures are
in ``benchmarks/results/highlevel_policies.md`` (``python -m benchmarks.highlevel_policies``)."""

import pytest

from benchmarks.highlevel_policies import REAL_GOAL, REAL_OTHER, measure

TOLERANCE = 5.0  # points
# measured on the development CPU (benchmarks/results/highlevel_policies.md): real vs ours
KNOWN_GAPS = {
    ("b", "1v0"): "goal 54.2 vs 48.2",
    ("d", "1v0"): "goal 29.0 vs 12.2, out of time 71 vs 87: the near-goal tackles score less often",
    ("d", "1v1"): "goal 21.6 vs 1.2: the goalie captures the held ball or tackles it away (out of bounds 19 %)",
    ("e", "1v0"): "goal 12.0 vs 4.6",
}


def _cells():
    for policy in "abcde":
        for scenario in ("1v0", "1v1"):
            gap = KNOWN_GAPS.get((policy, scenario))
            marks = [pytest.mark.slow] + ([pytest.mark.xfail(strict=True, reason=f"known gap (issue 16): {gap}")] if gap else [])
            yield pytest.param(policy, scenario, id=f"{policy}-{scenario}", marks=marks)


@pytest.mark.parametrize("policy,scenario", list(_cells()))
def test_policy_outcomes_match_the_real_server(policy, scenario):
    r = measure(scenario, policy, trials=500, seed=0)
    assert r["trials"] >= 500
    assert abs(r["goal"] - REAL_GOAL[policy][scenario]) <= TOLERANCE, f"goal {r['goal']:.1f} % vs real {REAL_GOAL[policy][scenario]:.1f} %"
    for name, real in REAL_OTHER.get((policy, scenario), {}).items():
        assert abs(r[name] - real) <= TOLERANCE, f"{name} {r[name]:.1f} % vs real {real:.1f} %"
