"""``python -m jaxsoccer.hfo_server`` with HFO's launcher flags, and agents in HFO's example patterns
(tests/hfo_agents/agent.py, HFO's Python API only) connecting to it as separate processes."""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys

import imageio.v2 as imageio
import numpy as np
import pytest

from jaxsoccer import hfo, viz
from jaxsoccer.hfo import replay
from jaxsoccer.hfo import server as srv

AGENT = os.path.join(os.path.dirname(__file__), "hfo_agents", "agent.py")
STATUSES = {"Goal", "CapturedByDefense", "OutOfBounds", "OutOfTime"}


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("localhost", 0))
        return s.getsockname()[1]


def _server(port, *flags):
    cmd = [sys.executable, "-m", "jaxsoccer.hfo_server", "--port", str(port), "--headless", "--fullstate", *flags]
    return subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


def _agent(port, role, log, *extra):
    cmd = [sys.executable, AGENT, "--role", role, "--port", str(port), "--log", str(log), *extra]
    return subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


def _finish(procs, timeout=600):
    outs = []
    for p in procs:
        out, _ = p.communicate(timeout=timeout)
        outs.append(out)
        assert p.returncode == 0, out
    return outs


def test_random_high_level_agent_plays_the_trials_then_gets_server_down(tmp_path):
    port = _free_port()
    server = _server(port, "--offense-agents", "1", "--defense-npcs", "1", "--trials", "3", "--seed", "5", "--frames-per-trial", "200")
    env = hfo.HFOEnvironment()
    # the server has one offense agent: a defense agent is refused with the reason, before the game starts
    with pytest.raises(ValueError, match="no free player for team 'base_right'"):
        env.connectToServer(hfo.HIGH_LEVEL_FEATURE_SET, server_port=port, team_name="base_right")
    agent = _agent(port, "random", tmp_path / "a.json")
    out_agent, out_server = _finish([agent, server])
    log = json.loads((tmp_path / "a.json").read_text())
    assert log["statuses"][:-1] and set(log["statuses"][:-1]) <= STATUSES, log["statuses"]
    assert len(log["statuses"]) == 4 and log["statuses"][-1] == "ServerDown"
    assert (log["unum"], log["teammates"], log["opponents"], log["size"]) == (11, 0, 1, 15)
    assert "seed 5" in out_server and "Trials = 3" in out_server, out_server
    assert all(m == "" for m in log["heard"])  # no teammate agent: nothing heard


# slow (~3 min: five processes each compile a 2v2 game); the one-agent server game stays in the default run
@pytest.mark.slow
def test_two_offense_and_two_defense_agents_share_one_game(tmp_path):
    """Four agent processes (two talking attackers; a hand-coded goalie and defender) in one game:
    one ball for all, messages heard by the teammate one cycle later, trials recorded."""
    port = _free_port()
    flags = ["--offense-agents", "2", "--defense-agents", "2", "--agent-play-goalie", "--trials", "2", "--seed", "11"]
    server = _server(port, *flags, "--frames-per-trial", "150", "--record", "--log-dir", str(tmp_path / "rec"), "--verbose")
    agents = [
        _agent(port, "talker", tmp_path / "t1.json", "--seed", "1"),
        _agent(port, "talker", tmp_path / "t2.json", "--seed", "2"),
        _agent(port, "defense", tmp_path / "d.json", "--goalie", "--seed", "3"),
        _agent(port, "defense", tmp_path / "d2.json", "--seed", "4"),
    ]
    outs = _finish(agents + [server])
    t1, t2, d, d2 = (json.loads((tmp_path / n).read_text()) for n in ("t1.json", "t2.json", "d.json", "d2.json"))
    for log in (t1, t2, d, d2):
        assert len(log["statuses"]) == 3 and log["statuses"][-1] == "ServerDown" and set(log["statuses"][:2]) <= STATUSES
    assert t1["statuses"] == t2["statuses"] == d["statuses"] == d2["statuses"]  # the same trials ended for everyone
    assert sorted([t1["unum"], t2["unum"]]) == [7, 11] and d["unum"] == 1 and d2["unum"] > 1  # HFO's unums; the goalie is 1
    assert (t1["teammates"], t1["opponents"], d["teammates"], d["opponents"]) == (1, 2, 1, 2)
    # one ball: the attackers see the same position, the defender the same one in its rotated frame
    b1, b2, bd, bd2 = (np.asarray(x["ball"]) for x in (t1, t2, d, d2))
    assert b1.shape == b2.shape == bd.shape == bd2.shape and len(b1) > 10
    np.testing.assert_allclose(b1, b2, atol=1e-6)
    np.testing.assert_allclose(b1, -bd, atol=1e-6)
    np.testing.assert_allclose(bd, bd2, atol=1e-6)
    assert t1["on_ball"] == t2["on_ball"] == d["on_ball"] == d2["on_ball"]
    # say() reaches the teammate with the next state; the defender (another team) hears nothing
    for me, mate in ((t1, t2), (t2, t1)):
        assert me["heard"][0] == ""
        assert me["heard"][1:] == [f"unum {mate['unum']} frame {k}" for k in range(len(me["heard"]) - 1)]
    assert all(m == "" for m in d["heard"] + d2["heard"])  # the defenders said nothing
    # --record: one replay per trial, its frames the game's (viewable with python -m jaxsoccer.viz --replay)
    files = sorted((tmp_path / "rec").glob("trial_*.npz"))
    assert [f.name for f in files] == ["trial_00001.npz", "trial_00002.npz"], outs[-1]
    env, frames = replay.load_replay(str(files[0]))
    assert env.cfg.offense_agents == 2 and env.cfg.defense_agents == 2 and frames[0][1] == hfo.IN_GAME and frames[-1][1] != hfo.IN_GAME
    assert len(frames) == t1["lengths"][0] + 1  # the trial's first state and one per cycle
    assert "EndOfTrial: 2 / 2" in outs[-1]
    gif = tmp_path / "trials.gif"
    assert viz.main(["--replay", *map(str, files), "--out", str(gif), "--hold", "0"]) == 0
    assert len(imageio.mimread(gif)) == sum(t1["lengths"][:2]) + 2  # each trial: its first state + its cycles
    with pytest.raises(ValueError, match="not a jaxsoccer replay"):
        replay.load_replay(str(tmp_path / "t1.json"))


def test_launcher_flags_are_checked_as_bin_hfo_does(capsys):
    with pytest.raises(SystemExit):
        srv.main(["--offense-agentz", "1"])
    assert "--offense-agentz" in capsys.readouterr().err
    p = srv.build_parser()
    for argv, message in (
        (["--offense-agents", "12"], "--offense-agents: invalid choice: 12"),
        (["--defense-npcs", "1"], "offense players (--offense-agents + --offense-npcs) = 0"),
        (["--offense-agents", "1", "--agent-play-goalie"], "--agent-play-goalie needs --defense-agents >= 1"),
        (["--offense-agents", "1", "--offense-team", "helios"], "--offense-team 'helios': unknown team"),
    ):
        with pytest.raises(SystemExit):
            srv.game_config(p.parse_args(argv), p)
        assert message in capsys.readouterr().err, argv
    cfg, over, seed = srv.game_config(p.parse_args(["--offense-agents", "2", "--defense-npcs", "3", "--trials", "7", "--seed", "4"]), p)
    assert (cfg.offense_agents, cfg.defense_npcs, cfg.trials, seed, cfg.name) == (2, 3, 7, 4, "2v3")
    assert over["frames_per_trial"] == 1000 and over["untouched_time"] == 100
    assert srv.game_config(p.parse_args(["--offense-agents", "1"]), p)[2] >= 0  # random seed when absent


def test_an_agent_without_a_server_is_told_how_to_start_one(monkeypatch):
    monkeypatch.setenv("JAXSOCCER_HFO_CONNECT_WAIT", "0")
    env = hfo.HFOEnvironment()
    with pytest.raises(ConnectionError, match="python -m jaxsoccer.hfo_server --offense-agents 1"):
        env.connectToServer(hfo.HIGH_LEVEL_FEATURE_SET, server_port=_free_port())
    with pytest.raises(ValueError, match="in-process game"):
        hfo.HFOEnvironment(seed=3)
