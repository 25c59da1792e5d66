"""Conformance against the real HFO server's recorded trajectories (all cases must PASS), and the
conformance tool's handling of tackles, catches, unknown scripted commands and trial resets."""

import copy
import json
import os
import subprocess
import sys

import pytest
from casegen import generate

from jaxsoccer.conformance import cli
from jaxsoccer.conformance import trajectories as cf

HERE = os.path.dirname(os.path.abspath(__file__))
VENDORED = os.path.join(HERE, "data", "conformance")
SHARED = os.environ.get("JAXSOCCER_CONFORMANCE_DIR", os.path.join(HERE, "..", "..", "shared", "conformance"))


def _cases():
    """Every trajectory case: the shared folder (when present) and the vendored copy, by name."""
    found = {}
    for d in (VENDORED, SHARED):
        if os.path.isdir(d):
            traj, _ = cli.collect([d])
            for t in traj:
                found[os.path.basename(t)] = t
    return sorted(found.values())


CASES = _cases()


def test_cases_found():
    assert len(CASES) >= 9


@pytest.mark.parametrize("path", CASES, ids=[os.path.basename(c) for c in CASES])
def test_recorded_case_passes(path):
    r = cf.judge_trajectory(path)
    assert r.steps > 0
    assert r.passed, r
    assert r.one_step_pos <= cf.POS_TOL and r.one_step_vel <= cf.VEL_TOL and r.one_step_ang <= cf.ANG_TOL  # no widening needed here
    # free-running replays stay within the README's expectation (refined start)
    assert min(r.free_pos, r.refined_free_pos) <= r.free_expect, r


def test_parse_body_commands():
    from jaxsoccer import physics as ph

    assert cf.parse_body_cmd("(dash 59.9 180)") == (ph.DASH, 59.9, 180.0, False)
    assert cf.parse_body_cmd("(dash 100)") == (ph.DASH, 100.0, 0.0, False)
    assert cf.parse_body_cmd("(turn -176.528)") == (ph.TURN, 0.0, -176.528, False)
    assert cf.parse_body_cmd("(kick 100 45)") == (ph.KICK, 100.0, 45.0, False)
    assert cf.parse_body_cmd("(tackle 30 on)") == (ph.TACKLE, 0.0, 30.0, True)
    assert cf.parse_body_cmd("(catch 22.6199)") == (ph.CATCH, 0.0, 22.6199, False)
    assert cf.parse_body_cmd(None)[0] == ph.NONE
    with pytest.raises(ValueError, match="unknown server body command"):
        cf.parse_body_cmd("(pointto 1 2)")


@pytest.fixture(scope="module")
def synthetic(tmp_path_factory):
    case = generate()
    d = tmp_path_factory.mktemp("synthetic")
    path = d / "synthetic.json"
    path.write_text(json.dumps(case))
    return case, str(path), d


def test_synthetic_case_exercises_the_rules(synthetic):
    case, path, _ = synthetic
    c = cf.load_case(path)
    assert c.reset_frames == {13}
    hid = cf._hidden_state(c)
    assert hid[3][("r", 2)][0] == 9  # tackle in cycle 2 -> countdown 9 in frame 3
    assert hid[14][("r", 1)][1] == 4  # catch in cycle 13 -> ban 4 in frame 14
    frames = {f["cycle"]: f for f in c.frames}
    assert cf._unknown_slots(c, frames[16], frames[17]) == {("r", 2)}
    assert cf._unknown_slots(c, frames[15], frames[16]) == set()
    g = {p["unum"]: int(p["state_hex"], 16) for p in frames[14]["players"] if p["side"] == "r"}
    assert g[1] & 0x10 and g[1] & 0x400 and not g[1] & 0x20  # successful catch, touch collision
    t = {p["unum"]: int(p["state_hex"], 16) for p in frames[3]["players"] if p["side"] == "r"}
    assert t[2] & 0x1000


def test_synthetic_case_passes(synthetic):
    _, path, _ = synthetic
    r = cf.judge_trajectory(path)
    assert r.passed, r
    assert r.skipped_steps == 1  # the step into the reset frame
    assert r.excluded_players == 1  # r2 in the step of its unknown command


def test_broken_case_fails(synthetic):
    """The tool can fail: a 1 mm error in one recorded ball position is caught."""
    case, _, d = synthetic
    bad = copy.deepcopy(case)
    bad["frames"][8]["ball"]["x"] += 1e-3
    p = d / "broken.json"
    p.write_text(json.dumps(bad))
    r = cf.judge_trajectory(str(p))
    assert not r.passed and r.one_step_pos > 5e-4


def test_cli_exit_status(synthetic, tmp_path):
    case, path, d = synthetic
    env = dict(os.environ, JAX_PLATFORMS="cpu")
    ok = subprocess.run([sys.executable, "-m", "jaxsoccer.conformance", path, "--json", str(tmp_path / "r.json")], capture_output=True, text=True, env=env)
    assert ok.returncode == 0, ok.stdout + ok.stderr
    assert "PASS" in ok.stdout and json.loads((tmp_path / "r.json").read_text())["trajectories"][0]["passed"]
    bad = subprocess.run([sys.executable, "-m", "jaxsoccer.conformance", str(d / "broken.json")], capture_output=True, text=True, env=env)
    assert bad.returncode == 1 and "FAIL" in bad.stdout
    missing = subprocess.run([sys.executable, "-m", "jaxsoccer.conformance", str(tmp_path / "nope")], capture_output=True, text=True, env=env)
    assert missing.returncode == 2 and "no such file" in missing.stderr
