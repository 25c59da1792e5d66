"""Simple high-level policies against the real HFO server (issue 16): how the agent's MOVE / SHOOT /
DRIBBLE / GO_TO_BALL behave, measured by the trial outcomes they lead to.

One controlled attacker (fullstate, HFO's defaults: 1000 frames per trial, 100 untouched cycles,
the server's noise) plays B independent games, each its first K trials (no length bias), under
five policies that read only HFO's "able to kick" feature (high-level feature 5):

* ``a``: LARG/HFO ``example/high_level_random_agent.py``: kickable -> SHOOT or DRIBBLE (p = 1/2),
  else MOVE;
* ``b``: uniformly random over MOVE / SHOOT / DRIBBLE every cycle;
* ``c``: kickable -> SHOOT, else MOVE;
* ``d``: kickable -> DRIBBLE, else MOVE;
* ``e``: kickable -> DRIBBLE, else GO_TO_BALL.

Scenarios: ``1v0`` (empty goal), ``1v1`` (against the scripted goalie), ``2v1`` (with a scripted
agent2d teammate). The real-server goal rates (500 trials each, from issue 16) are printed beside
ours; the results go to ``benchmarks/results/highlevel_policies.json`` and ``.md``.

    python -m benchmarks.highlevel_policies [--trials 500] [--scenarios 1v0,1v1,2v1] [--policies abcde]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import time

import jax
import jax.numpy as jnp
import numpy as np

import jaxsoccer
from jaxsoccer.game.actions import DRIBBLE, GO_TO_BALL, MOVE, SHOOT
from jaxsoccer.game.state import CAPTURED_BY_DEFENSE, GOAL, IN_GAME, OUT_OF_BOUNDS, OUT_OF_TIME
from jaxsoccer.util.files import atomic_write_text
from jaxsoccer.util.stats import wilson_interval

HERE = os.path.dirname(os.path.abspath(__file__))
POLICIES = "abcde"
SCENARIOS = ("1v0", "1v1", "2v1")
# real HFO server, fullstate, 500 trials per cell (issue 16): goal rate in percent
REAL_GOAL = {
    "a": {"1v0": 90.6, "1v1": 5.0, "2v1": 26.8},
    "b": {"1v0": 54.2, "1v1": 5.6, "2v1": 53.0},
    "c": {"1v0": 92.8, "1v1": 0.2, "2v1": 21.6},
    "d": {"1v0": 29.0, "1v1": 21.6, "2v1": 39.0},
    "e": {"1v0": 12.0, "1v1": 1.0, "2v1": 31.6},
}
# the other shares the issue gives (percent)
REAL_OTHER = {("c", "1v0"): {"out_of_bounds": 7.0}, ("b", "1v0"): {"out_of_bounds": 23.0}, ("d", "1v0"): {"out_of_time": 71.0}}
OUTCOMES = {"goal": GOAL, "captured": CAPTURED_BY_DEFENSE, "out_of_bounds": OUT_OF_BOUNDS, "out_of_time": OUT_OF_TIME}


def choose(policy: str, kickable, u):
    """HFO action id of ``policy`` for one agent (``kickable`` bool, ``u`` a uniform draw)."""
    if policy == "a":
        return jnp.where(kickable, jnp.where(u < 0.5, SHOOT, DRIBBLE), MOVE)
    if policy == "b":
        return jnp.asarray([MOVE, SHOOT, DRIBBLE])[jnp.minimum((u * 3).astype(jnp.int32), 2)]
    if policy == "c":
        return jnp.where(kickable, SHOOT, MOVE)
    if policy == "d":
        return jnp.where(kickable, DRIBBLE, MOVE)
    if policy == "e":
        return jnp.where(kickable, DRIBBLE, GO_TO_BALL)
    raise ValueError(f"policy {policy!r}: allowed {', '.join(POLICIES)}")


def make_runner(scenario: str, policy, batch: int, chunk: int, intercept_model: str = "uniform"):
    """``policy``: a name of :data:`POLICIES`, or a function (kickable, u, ball_to_goal) -> HFO
    action ids (ball_to_goal: the ball's distance from the centre of the goal the agents attack);
    ``intercept_model``: EnvConfig's."""
    env, params = jaxsoccer.make(scenario, actions="any", action_mask=False, intercept_model=intercept_model)
    rule = policy if callable(policy) else (lambda kickable, u, _d: choose(policy, kickable, u))

    def act(obs, state, key):
        kickable = obs[:, 5] > 0  # HFO's high-level feature 5: able to kick
        to_goal = jnp.linalg.norm(state.world.ball_pos - jnp.asarray([52.5, 0.0]))
        aid = rule(kickable, jax.random.uniform(key, kickable.shape), to_goal)
        return aid.astype(jnp.int32), jnp.zeros((env.num_agents, 3), jnp.float32)

    def one(carry, key):
        obs, state = carry
        ka, ks = jax.random.split(key)
        obs, state, _, term, trunc, info = env.step(ks, state, act(obs, state, ka), params)
        return (obs, state), jnp.where(term | trunc, info["status"], IN_GAME)

    @jax.jit
    def init(key):
        return jax.vmap(lambda k: env.reset(k, params))(jax.random.split(key, batch))

    @jax.jit
    def run(carry, key):
        def body(c, k):
            c, status = jax.vmap(one)(c, jax.random.split(k, batch))
            return c, status

        return jax.lax.scan(body, carry, jax.random.split(key, chunk))

    return init, run


def measure(
    scenario: str, policy: str, trials: int = 500, batch: int = None, chunk: int = 250, seed: int = 0, max_chunks: int = 200, intercept_model: str = "uniform"
):
    """Outcome shares of ``policy`` over the first trials of B games (B x K >= ``trials``)."""
    batch = batch or min(trials, 500)
    per = int(math.ceil(trials / batch))
    init, run = make_runner(scenario, policy, batch, chunk, intercept_model)
    key = jax.random.PRNGKey(seed)
    k0, key = jax.random.split(key)
    carry = init(k0)
    outcomes = [[] for _ in range(batch)]
    t0 = time.perf_counter()
    for _ in range(max_chunks):
        key, kc = jax.random.split(key)
        carry, status = run(carry, kc)
        status = np.asarray(status)
        tt, bb = np.nonzero(status != IN_GAME)
        for t, b in sorted(zip(tt, bb), key=lambda x: (x[1], x[0])):
            if len(outcomes[b]) < per:
                outcomes[b].append(int(status[t, b]))
        if min(len(o) for o in outcomes) >= per:
            break
    flat = [x for o in outcomes for x in o]
    n = len(flat)
    res = {"trials": n, "wall_s": round(time.perf_counter() - t0, 1)}
    for name, code in OUTCOMES.items():
        k = sum(1 for x in flat if x == code)
        res[name] = 100.0 * k / max(n, 1)
        if name == "goal":
            lo, hi = wilson_interval(k, n)
            res["goal_ci95"] = [100.0 * lo, 100.0 * hi]
    res["real_goal"] = REAL_GOAL[policy][scenario]
    res.update({f"real_{k}": v for k, v in REAL_OTHER.get((policy, scenario), {}).items()})
    return res


def table(results) -> str:
    scen = sorted({s for p in results.values() for s in p}, key=SCENARIOS.index)
    lines = ["| policy | " + " | ".join(f"{s} goal: real vs ours (OOB / time)" for s in scen) + " |", "|---|" + "---|" * len(scen)]
    for p, row in results.items():
        cells = []
        for s in scen:
            r = row.get(s)
            cells.append("" if r is None else f"{r['real_goal']:.1f} vs {r['goal']:.1f} ({r['out_of_bounds']:.1f} / {r['out_of_time']:.1f})")
        lines.append(f"| {p} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser(allow_abbrev=False, description=__doc__.split("\n")[0])
    ap.add_argument("--trials", type=int, default=500)
    ap.add_argument("--scenarios", default=",".join(SCENARIOS))
    ap.add_argument("--policies", default=POLICIES)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default=None, help="results path without extension (default results/highlevel_policies, + _librcsc for that model)")
    ap.add_argument(
        "--intercept-model", default="uniform", choices=("uniform", "librcsc"), help="EnvConfig.intercept_model (the default writes the committed files)"
    )
    args = ap.parse_args(argv)
    scen = [s.strip() for s in args.scenarios.split(",") if s.strip()]
    for s in scen:
        if s not in SCENARIOS:
            ap.error(f"--scenarios: {s!r} is not one of {', '.join(SCENARIOS)}")
    for p in args.policies:
        if p not in POLICIES:
            ap.error(f"--policies: {p!r} is not one of {POLICIES}")
    if not 1 <= args.trials <= 100_000:
        ap.error(f"--trials {args.trials}: allowed 1..100000")
    if args.out is None:
        args.out = os.path.join(HERE, "results", "highlevel_policies" + ("" if args.intercept_model == "uniform" else "_" + args.intercept_model))
    results = {}
    for p in args.policies:
        for s in scen:
            r = measure(s, p, args.trials, seed=args.seed, intercept_model=args.intercept_model)
            results.setdefault(p, {})[s] = r
            print(
                f"policy {p} {s}: goal {r['goal']:.1f} % (real {r['real_goal']:.1f}), OOB {r['out_of_bounds']:.1f}, time {r['out_of_time']:.1f}, captured {r['captured']:.1f} [{r['wall_s']} s]",
                flush=True,
            )
    doc = {"machine": jax.devices()[0].device_kind, "jax": jax.__version__, "trials": args.trials, "intercept_model": args.intercept_model, "results": results}
    atomic_write_text(args.out + ".json", json.dumps(doc, indent=2) + "\n")
    model = "" if args.intercept_model == "uniform" else f", intercept_model {args.intercept_model}"
    atomic_write_text(args.out + ".md", f"# High-level policies: real HFO vs jaxsoccer (percent of trials{model})\n\n" + table(results) + "\n")
    print(table(results))


if __name__ == "__main__":
    main()
