"""A random high-level attacker written against HFO's Python API, on jaxsoccer.

Against a served game, as with HFO (start the server with bin/HFO's flags, then the agent):

    python -m jaxsoccer.hfo_server --offense-agents 1 --defense-npcs 1 --trials 5 &
    python examples/hfo_agent.py

or in this process, with no server (a scenario name replaces the launcher's flags):

    python examples/hfo_agent.py --scenario 1v1 --trials 5

Only the import differs from an HFO agent (``from jaxsoccer import hfo`` instead of ``import
hfo``); with ``--scenario`` the constructor also takes the scenario and the trial budget.
"""

from __future__ import annotations

import argparse
import itertools
import random
from typing import List, Optional

from jaxsoccer import hfo


def main(argv: Optional[List[str]] = None) -> List[int]:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--port", type=int, default=6000, help="the server's port (default 6000)")
    parser.add_argument("--seed", type=int, default=None, help="seed of the agent's choices (and of an in-process game)")
    parser.add_argument("--scenario", default=None, help="play this jaxsoccer scenario in this process instead of connecting to a server")
    parser.add_argument("--trials", type=int, default=5, help="with --scenario: SERVER_DOWN after this many trials")
    parser.add_argument("--frames-per-trial", type=int, default=1000, help="with --scenario: HFO's --frames-per-trial")
    args = parser.parse_args(argv)
    rng = random.Random(args.seed)
    if args.scenario is None:
        env = hfo.HFOEnvironment()  # a game served by python -m jaxsoccer.hfo_server
    else:
        env = hfo.HFOEnvironment(args.scenario, seed=args.seed, trials=args.trials, frames_per_trial=args.frames_per_trial)
    env.connectToServer(hfo.HIGH_LEVEL_FEATURE_SET, "bin/teams/base/config/formations-dt", args.port, "localhost", "base_left", False)
    statuses = []
    for trial in itertools.count(1):
        status = hfo.IN_GAME
        while status == hfo.IN_GAME:
            features = env.getState()
            can_kick = int(features[5]) == 1  # high-level feature 5: the ball is kickable
            env.act(rng.choice((hfo.SHOOT, hfo.DRIBBLE)) if can_kick else hfo.MOVE)
            status = env.step()
        statuses.append(status)
        print(f"Episode {trial} ended with {env.statusToString(status)}")
        if status == hfo.SERVER_DOWN:
            env.act(hfo.QUIT)
            return statuses


if __name__ == "__main__":
    main()
