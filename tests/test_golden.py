"""Golden digests: fixed-key rollouts and short training runs are bit-identical to the recorded
ones (``tests/golden.py``). A refactor that moves code must leave every digest unchanged.

The default run checks two cases that between them reach the physics, every behaviour (HFO's
whole action vocabulary), the scripted players of both teams, the referee, rewards, features and
one learner; ``-m slow`` checks all of them. Each check runs in its own process so that XLA flags
set by other tests cannot change the bits.
"""

import os
import subprocess
import sys

import pytest

HERE = os.path.dirname(os.path.abspath(__file__))
DEFAULT_CASES = "2v2/any,dqn"


def _check(cases=None):
    cmd = [sys.executable, os.path.join(HERE, "golden.py"), "--check"]
    if cases:
        cmd += ["--cases", cases]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=3000, cwd=os.path.dirname(HERE))
    if p.returncode == 3:
        pytest.skip(p.stdout.strip().splitlines()[-1])  # no digests recorded for this platform
    assert p.returncode == 0, p.stdout[-4000:] + p.stderr[-4000:]
    assert "MISMATCH" not in p.stdout


def test_golden_digests_of_representative_cases():
    _check(DEFAULT_CASES)


@pytest.mark.slow
def test_golden_digests_of_every_scenario_mode_and_learner():
    _check()
