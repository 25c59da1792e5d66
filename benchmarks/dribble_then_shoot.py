"""How well a simple scripted use of seed 002's actions can do on 1v0: with the ball, DRIBBLE while
the ball is more than R metres from the goal centre, then SHOOT; without it, MOVE. It tells what
the DQN target on 1v0 (>= 95 % greedy goals) asks of a learner in this env: R = infinity is HFO's
SHOOT-when-kickable policy (policy c of ``benchmarks.highlevel_policies``), R = 0 its
DRIBBLE-when-kickable policy (d). Also the expected discounted goal, E[gamma^T 1{goal}] over the
trials (T: the trial's length in cycles), which a learner with that gamma maximises.

    python -m benchmarks.dribble_then_shoot [--radii 0,18,30,40,inf] [--trials 500] [--scenario 1v0]

Writes ``benchmarks/results/dribble_then_shoot.json``.
"""

from __future__ import annotations

import argparse
import json
import math
import os

import jax
import jax.numpy as jnp
import numpy as np

import jaxsoccer
from benchmarks.highlevel_policies import OUTCOMES, SCENARIOS, make_runner
from jaxsoccer.game.actions import DRIBBLE, MOVE, SHOOT
from jaxsoccer.game.state import GOAL, IN_GAME
from jaxsoccer.util.files import atomic_write_text
from jaxsoccer.util.stats import wilson_interval

HERE = os.path.dirname(os.path.abspath(__file__))
GAMMAS = (0.99, 0.995, 0.999)


def rule(radius: float):
    def choose(kickable, u, to_goal):
        return jnp.where(kickable, jnp.where(to_goal > radius, DRIBBLE, SHOOT), MOVE)

    return choose


def first_trials(scenario: str, radius: float, trials: int, seed: int, cycles: int = 1200):
    """(status, length in cycles) of the first trial of each of ``trials`` games."""
    init, run = make_runner(scenario, rule(radius), trials, cycles)
    k0, k1 = jax.random.split(jax.random.PRNGKey(seed))
    _, status = run(init(k0), k1)
    status = np.asarray(status)
    ended = status != IN_GAME
    if not ended.any(0).all():
        raise RuntimeError(f"R = {radius}: {int((~ended.any(0)).sum())} games did not end a trial in {cycles} cycles")
    t = ended.argmax(0)
    return status[t, np.arange(trials)], t + 1


def main(argv=None):
    ap = argparse.ArgumentParser(allow_abbrev=False, description=__doc__.split("\n")[0])
    ap.add_argument("--radii", default="0,18,30,40,inf", help="comma-separated distances R (m); inf = SHOOT whenever kickable")
    ap.add_argument("--trials", type=int, default=500)
    ap.add_argument("--scenario", default="1v0")
    ap.add_argument("--seed", type=int, default=3)
    ap.add_argument("--out", default=os.path.join(HERE, "results", "dribble_then_shoot.json"))
    a = ap.parse_args(argv)
    if a.scenario not in SCENARIOS:
        ap.error(f"--scenario {a.scenario!r}: allowed {', '.join(SCENARIOS)}")
    if not 1 <= a.trials <= 10_000:
        ap.error(f"--trials {a.trials}: allowed 1..10000")
    try:
        radii = [float(x) for x in a.radii.split(",") if x.strip()]
    except ValueError:
        ap.error(f"--radii {a.radii!r}: expected comma-separated numbers (inf allowed)")
    if not radii or any(r < 0 or math.isnan(r) for r in radii):
        ap.error(f"--radii {a.radii!r}: expected distances >= 0")
    rows = []
    for r in radii:
        status, length = first_trials(a.scenario, r, a.trials, a.seed)
        goal = status == GOAL
        row = {"radius_m": r if math.isfinite(r) else "inf", "trials": int(len(status))}
        row.update({name: round(100.0 * float(np.mean(status == code)), 1) for name, code in OUTCOMES.items()})
        row["goal_ci95"] = [round(100.0 * x, 1) for x in wilson_interval(int(goal.sum()), len(status))]
        row["mean_goal_length"] = round(float(length[goal].mean()), 1) if goal.any() else None
        row["discounted_goal"] = {str(g): round(float(np.mean(np.where(goal, g ** length.astype(float), 0.0))), 4) for g in GAMMAS}
        rows.append(row)
        print(
            f"R = {r:g} m: goal {row['goal']:.1f} % {row['goal_ci95']}, out of bounds {row['out_of_bounds']:.1f} %, E[gamma^T goal] {row['discounted_goal']}",
            flush=True,
        )
    doc = {"benchmark": "dribble_then_shoot", "scenario": a.scenario, "jax": jax.__version__, "jaxsoccer": jaxsoccer.__version__, "rows": rows}
    atomic_write_text(a.out, json.dumps(doc, indent=1) + "\n")


if __name__ == "__main__":
    main()
