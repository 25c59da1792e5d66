"""HFO's ``example/high_level_random_agent.py`` on the jaxsoccer HFO facade (no server needed).

    python examples/hfo_agent.py                        # 1v1 against the goalie, 5 trials
    python examples/hfo_agent.py --scenario 2v2 --trials 20

The loop is HFO's own, line for line; the only edits are the import (``jaxsoccer.hfo`` instead of
``hfo``) and the constructor, which takes the scenario and the launcher's trial budget that the
HFO server would otherwise get from its command line (``bin/HFO --offense-agents 1
--defense-npcs 1 --trials 5``). Port, host and formations arguments are accepted and ignored.
"""

from __future__ import annotations

import argparse
import itertools
import random
from typing import List, Optional

from jaxsoccer import hfo


def main(argv: Optional[List[str]] = None) -> List[int]:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--port", type=int, default=6000, help="Server port (ignored)")
    parser.add_argument("--seed", type=int, default=None, help="Python randomization seed; uses python default if 0 or not given")
    parser.add_argument("--scenario", default="1v1", help="jaxsoccer scenario (replaces the server's launcher flags)")
    parser.add_argument("--trials", type=int, default=5, help="HFO --trials: SERVER_DOWN after this many")
    parser.add_argument("--frames-per-trial", type=int, default=1000, help="HFO --frames-per-trial")
    args = parser.parse_args(argv)
    if args.seed:
        random.seed(args.seed)
    # HFO: hfo_env = hfo.HFOEnvironment()
    hfo_env = hfo.HFOEnvironment(args.scenario, seed=args.seed or 0, trials=args.trials, frames_per_trial=args.frames_per_trial)
    # Connect to the server with the specified feature set. See feature sets in hfo.py/hfo.hpp.
    hfo_env.connectToServer(hfo.HIGH_LEVEL_FEATURE_SET, "bin/teams/base/config/formations-dt", args.port, "localhost", "base_left", False)
    statuses = []
    for episode in itertools.count():
        status = hfo.IN_GAME
        while status == hfo.IN_GAME:
            # Get the vector of state features for the current state
            state = hfo_env.getState()
            if int(state[5]) == 1:  # state[5] is 1 when the player can kick the ball
                if random.random() < 0.5:
                    hfo_env.act(hfo.SHOOT)
                else:
                    hfo_env.act(hfo.DRIBBLE)
            else:
                hfo_env.act(hfo.MOVE)
            # Advance the environment and get the game status
            status = hfo_env.step()
        statuses.append(status)
        # Check the outcome of the episode
        print(("Episode %d ended with %s" % (episode, hfo_env.statusToString(status))))
        # Quit if the server goes down
        if status == hfo.SERVER_DOWN:
            hfo_env.act(hfo.QUIT)
            break
    return statuses


if __name__ == "__main__":
    main()
