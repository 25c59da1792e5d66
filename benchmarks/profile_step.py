"""Where the time of one env step goes: each stage of ``SoccerEnv.step`` timed on its own, jitted
and vmapped over a batch of mid-game states (one device), next to the whole step.

Stages, in the order ``step`` runs them: key splitting, the controlled agents' action ->
command compilation (``actions.agent_commands``), the scripted players' decisions
(``npc.npc_commands``), the physics cycle (``physics.step`` with its noise draws; the default
counter-based uniforms and, for comparison, ``jax.random`` threefry draws), the referee
(``referee.analyse``), rewards, the observation features and the info dict (action masks), and
the autoreset branch (the whole ``step`` minus ``step_env``). Each stage alone writes its outputs
to memory, which inside the fused step it need not, so the stages add up to more than the step;
the shares still say where the work is. Results: benchmarks/results/profile.json.

``--planners`` also times each behaviour planner of the agent (slot of the first agent) on its own,
in chunks of 64 games (every game of a chunk runs it, as inside ``sparse_cond``), in us per call: what
one game that chose SHOOT, DRIBBLE or PASS costs on top of the step. Results: planners.json.

    python -m benchmarks.profile_step [--scenarios 1v1,2v2] [--batch 8192] [--quick] [--planners]
"""

from __future__ import annotations

import argparse

import jax
import jax.numpy as jnp

import jaxsoccer
from benchmarks.common import machine_info, time_compiled, write_json
from jaxsoccer import behaviours as sk
from jaxsoccer import physics as ph
from jaxsoccer.behaviours import SkillContext
from jaxsoccer.game import actions as act
from jaxsoccer.game import referee, rewards
from jaxsoccer.game import scripted as npc
from jaxsoccer.sim import sparse
from jaxsoccer.sim.fastrng import uniforms


def _mid_game(env, params, B, warm_steps=30):
    """B env states after ``warm_steps`` random legal actions (so ball, players and counters are
    spread as in play), with a batch of next actions and keys."""
    space = env.action_space(params)
    masked = env.action_spec.mode == "high_level"

    def sample(k, s):
        return space.sample(k, mask=env.action_mask(s)) if masked else space.sample(k)

    def one(key):
        k0, key = jax.random.split(key)
        _, st = env.reset(k0, params)

        def body(c, _):
            st, key = c
            key, ka, ks = jax.random.split(key, 3)
            _, st, *_ = env.step(ks, st, sample(ka, st), params)
            return (st, key), None

        (st, key), _ = jax.lax.scan(body, (st, key), None, length=warm_steps)
        ka, ks = jax.random.split(key)
        return st, sample(ka, st), ks

    return jax.jit(jax.vmap(one))(jax.random.split(jax.random.PRNGKey(0), B))


def stages(env, params):
    """name -> (function of one env's inputs, names of its inputs), in step order."""
    lay, cfg = env.layout, env.cfg
    dense = cfg.differentiable
    is_agent = jnp.asarray(lay.is_agent)
    sides = [lay.side[s] for s in lay.agent_slots]

    def keys(key):
        k_step, k_reset = jax.random.split(key)
        return jax.random.split(k_step, 3), k_reset

    def context(state):
        return SkillContext.create(state.world, params, lay, state.npc_memory)

    def agents(state, action, key, ctx):
        return act.agent_commands(env.action_spec, state, action, params, lay, key, dense=dense, ctx=ctx)

    def npcs(state, key, ctx):
        return npc.npc_commands(state, params, lay, cfg.offense_team, cfg.defense_team, key, dense=dense, ctx=ctx)

    def physics_fast(state, cmd, key):
        u = uniforms(key, (lay.num_players + 1, ph.N_DRAWS), state.world.pos.dtype)
        return ph.step(state.world, cmd, params.physics, uniforms=u, collision_iters=cfg.collision_iters, differentiable=dense)

    def physics_threefry(state, cmd, key):
        return ph.step(state.world, cmd, params.physics, key, collision_iters=cfg.collision_iters, differentiable=dense)

    def physics_nonoise(state, cmd):
        return ph.step(state.world, cmd, params.physics, collision_iters=cfg.collision_iters, differentiable=dense)

    def ref(state, world):
        return referee.analyse(state, world, params, lay)

    def rew(state, world, status):
        return rewards.compute(cfg.reward, state.reward_mem, world, status, lay.agent_slots, sides)

    def obs(new):
        return env.observe(new, params)

    def info(new, status, o):
        return env._info(new, status, o, {}, jnp.ones((env.num_agents,), bool), params)

    def step_env(state, action, key):
        return env.step_env(key, state, action, params)

    def step(state, action, key):
        return env.step(key, state, action, params)

    return {
        "keys": (keys, ("key",)),
        "skill context (once per cycle)": (context, ("state",)),
        "agent_commands (given the context)": (agents, ("state", "action", "key", "ctx")),
        "npc_commands (given the context)": (npcs, ("state", "key", "ctx")),
        "physics (fast uniforms)": (physics_fast, ("state", "cmd", "key")),
        "physics (threefry)": (physics_threefry, ("state", "cmd", "key")),
        "physics (no noise)": (physics_nonoise, ("state", "cmd")),
        "referee": (ref, ("state", "world")),
        "rewards": (rew, ("state", "world", "status")),
        "features": (obs, ("new",)),
        "info (masks)": (info, ("new", "status", "obs")),
        "step_env": (step_env, ("state", "action", "key")),
        "step": (step, ("state", "action", "key")),
    }, is_agent


def planner_table(env):
    """name -> function of one game's SkillContext: the agent's planners (first agent slot)."""
    i = env.layout.agent_slots[0]
    mates = [s for s in env.layout.offense_slots if s != i]
    mate = mates[0] if mates else None
    intent = lambda ctx: ctx.memory[i, act.INTENT_COLUMNS]
    goal = jnp.asarray([52.5, 0.0])
    t = {
        "shot_plan (25 targets x 6 speeds)": lambda ctx: sk.shot_plan(ctx, i),
        "smart_kick (3 kicks)": lambda ctx: sk.smart_kick(ctx, i, goal, 2.7, 2.6, 3),
        "smart_kick (2 kicks)": lambda ctx: sk.smart_kick(ctx, i, goal, 2.7, 2.6, 2),
        "smart_kick (1 kick)": lambda ctx: sk.smart_kick(ctx, i, goal, 2.7, 2.6, 1),
        "SHOOT (plan + kick)": lambda ctx: sk.shoot(ctx, i),
        "dribble_search": lambda ctx: sk.dribble_search(ctx, i),
        "DRIBBLE (agent)": lambda ctx: sk.dribble_agent(ctx, i, intent(ctx)),
        "hold_ball": lambda ctx: sk.hold_ball(ctx, i),
        "MOVE": lambda ctx: sk.move(ctx, i),
    }
    if mate is not None:
        t["PASS (to the first teammate)"] = lambda ctx: sk.pass_to(ctx, i, mate)
        t["pass_candidates"] = lambda ctx: sk.pass_candidates(ctx, i)
    return t


def profile_planners(scenario, B, reps, rng="fast"):
    """us per call of each planner over B mid-game contexts (one device), in chunks of
    ``sparse.DEFAULT_CHUNK`` games as ``sparse_cond`` runs them."""
    env, params = jaxsoccer.make(scenario, rng=rng)
    state, _, _ = _mid_game(env, params, B)
    ctx = jax.jit(jax.vmap(lambda s: SkillContext.create(s.world, params, env.layout, s.npc_memory)))(state)
    rows = []
    for name, f in planner_table(env).items():
        t = time_compiled(jax.jit(lambda c, f=f: jax.lax.map(f, c, batch_size=sparse.DEFAULT_CHUNK)), ctx, reps=reps)
        rows.append({"scenario": scenario, "planner": name, "batch": B, "median_us_per_call": 1e6 * t["median_s"] / B, "compile_s": t["compile_s"]})
    return rows


def profile(scenario, B, reps, rng="fast"):
    env, params = jaxsoccer.make(scenario, rng=rng)
    state, action, key = _mid_game(env, params, B)
    table, is_agent = stages(env, params)
    v = lambda f: jax.jit(jax.vmap(f))
    ctx = v(table["skill context (once per cycle)"][0])(state)
    cmd_a = v(table["agent_commands (given the context)"][0])(state, action, key, ctx)[0]
    cmd_n, _ = v(table["npc_commands (given the context)"][0])(state, key, ctx)
    cmd = jax.tree.map(lambda a, n: jnp.where(is_agent, a, n), cmd_a, cmd_n)
    world = v(table["physics (fast uniforms)"][0])(state, cmd, key)
    status, new = v(table["referee"][0])(state, world)
    obs = v(table["features"][0])(new)
    inputs = dict(key=key, state=state, action=action, cmd=cmd, world=world, status=status, new=new, obs=obs, ctx=ctx)
    rows = []
    for name, (f, args) in table.items():
        t = time_compiled(v(f), *[inputs[a] for a in args], reps=reps)
        rows.append(
            {
                "scenario": scenario,
                "stage": name,
                "batch": B,
                "median_us_per_env_step": 1e6 * t["median_s"] / B,
                "min_us": 1e6 * t["min_s"] / B,
                "max_us": 1e6 * t["max_s"] / B,
                "compile_s": t["compile_s"],
            }
        )
    step_us = next(r["median_us_per_env_step"] for r in rows if r["stage"] == "step")
    env_us = next(r["median_us_per_env_step"] for r in rows if r["stage"] == "step_env")
    rows.append({"scenario": scenario, "stage": "autoreset (step - step_env)", "batch": B, "median_us_per_env_step": step_us - env_us})
    for r in rows:
        r["share_of_step"] = r["median_us_per_env_step"] / step_us
    return rows


def _report(fn, scen, B, reps, key, value, what, name, quick):
    """Run ``fn`` for every scenario, print its rows and write ``name``.json (``name``_quick.json
    with ``quick``)."""
    rows = []
    for sc in scen:
        rs = fn(sc, B, reps)
        rows += rs
        print(f"\n{sc}, batch {B}, one device ({what})")
        for r in rs:
            share = f"  {100 * r['share_of_step']:5.1f} %" if "share_of_step" in r else ""
            print(f"  {r[key]:<36} {r[value]:8.3f} us{share}")
    path = write_json(f"{name}_quick.json" if quick else f"{name}.json", {"benchmark": f"profile_step ({name})", "machine": machine_info(), "results": rows})
    print(f"\nwrote {path}")


def main(argv=None):
    ap = argparse.ArgumentParser(allow_abbrev=False, description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scenarios", default="1v1,2v2")
    ap.add_argument("--batch", type=int, default=8192)
    ap.add_argument("--reps", type=int, default=5)
    ap.add_argument("--quick", action="store_true", help="1v1 only, batch 1024")
    ap.add_argument("--planners", action="store_true", help="also time each agent planner alone (planners.json)")
    a = ap.parse_args(argv)
    scen = ["1v1"] if a.quick else a.scenarios.split(",")
    B = 1024 if a.quick else a.batch
    _report(profile, scen, B, a.reps, "stage", "median_us_per_env_step", "us per env step, median", "profile", a.quick)
    if a.planners:
        _report(
            profile_planners, scen, B, a.reps, "planner", "median_us_per_call", "each planner alone in chunks of 64, us per call, median", "planners", a.quick
        )


if __name__ == "__main__":
    main()
