"""A test agent for ``python -m jaxsoccer.hfo_server``, written against HFO's Python API only (the
patterns of LARG/HFO's example agents: a random high-level attacker, a hand-coded defender, two
agents that talk). It plays until SERVER_DOWN and writes what it saw to ``--log`` as JSON.

    python tests/hfo_agents/agent.py --role random  --port 6000 --log a.json
    python tests/hfo_agents/agent.py --role talker  --port 6000 --log b.json
    python tests/hfo_agents/agent.py --role defense --port 6000 --log c.json [--goalie]
"""

from __future__ import annotations

import argparse
import json
import random

import numpy as np

from jaxsoccer.hfo import *  # noqa: F403 -- HFO's own import style: the API's names at module level

ROLES = ("random", "talker", "defense")


def choose(role: str, env, f, rng: random.Random):
    """The next (action, params...) of a role, from the high-level features ``f``."""
    if role == "defense":  # hand-coded, from the features (own frame, normalised to [-1, 1])
        T, O = env.getNumTeammates(), env.getNumOpponents()
        me, ball = np.asarray(f[0:2]), np.asarray(f[3:5])
        near_ball = float(np.hypot(*(ball - me))) < 0.2
        if env.getUnum() == 1:  # the goalie
            return (GO_TO_BALL,) if near_ball else (DEFEND_GOAL,)  # noqa: F405
        opps = [(np.asarray(f[b : b + 2]), int(f[b + 2])) for b in (10 + 6 * T + 3 * k for k in range(O))]
        opps = [(p, u) for p, u in opps if u > 0]
        if near_ball or not opps:
            return (GO_TO_BALL,) if near_ball else (REDUCE_ANGLE_TO_GOAL,)  # noqa: F405
        _, unum = min(opps, key=lambda pu: float(np.hypot(*(pu[0] - ball))))  # the opponent nearest the ball
        return (MARK_PLAYER, unum) if rng.random() < 0.5 else (REDUCE_ANGLE_TO_GOAL,)  # noqa: F405
    if int(f[5]) == 1:  # able to kick
        return (SHOOT,) if rng.random() < 0.5 else (DRIBBLE,)  # noqa: F405
    return (MOVE,)  # noqa: F405


def main(argv=None) -> dict:
    p = argparse.ArgumentParser()
    p.add_argument("--role", choices=ROLES, required=True)
    p.add_argument("--port", type=int, required=True)
    p.add_argument("--log", required=True)
    p.add_argument("--goalie", action="store_true")
    p.add_argument("--seed", type=int, default=0)
    args = p.parse_args(argv)
    rng = random.Random(args.seed)
    env = HFOEnvironment()  # noqa: F405
    team = "base_right" if args.role == "defense" else "base_left"
    env.connectToServer(HIGH_LEVEL_FEATURE_SET, "bin/teams/base/config/formations-dt", args.port, "localhost", team, args.goalie)  # noqa: F405
    log = {"unum": env.getUnum(), "teammates": env.getNumTeammates(), "opponents": env.getNumOpponents()}
    log.update(size=env.getStateSize(), statuses=[], lengths=[], ball=[], heard=[], on_ball=[])
    frame, start, status = 0, 0, IN_GAME  # noqa: F405
    while status != SERVER_DOWN:  # noqa: F405
        f = env.getState()
        log["ball"].append([float(f[3]), float(f[4])])
        log["heard"].append(env.hear())
        log["on_ball"].append(list(env.playerOnBall()))
        if args.role == "talker":
            env.say(f"unum {env.getUnum()} frame {frame}")
        env.act(*choose(args.role, env, f, rng))
        status = env.step()
        frame += 1
        if status != IN_GAME:  # noqa: F405
            log["statuses"].append(env.statusToString(status))
            log["lengths"].append(frame - start)
            start = frame
    env.act(QUIT)  # noqa: F405 -- as HFO's examples do after SERVER_DOWN
    env.step()
    with open(args.log, "w") as fh:
        json.dump(log, fh)
    return log


if __name__ == "__main__":
    main()
