"""NPC baseline benchmark: scripted offense against scripted defense, batched, HFO defaults.

For each scenario NvM (N scripted offense players, M scripted defenders, the first defender the
goalie) the game loop is referee.new_state / start_trial / analyse + npc.npc_commands +
physics.step with the server's default noise (a key every step), HFO's default spawn (ball
x in [0, 0.2] x 52.5, y in [-0.8, 0.8] x 34, offense-on-ball 0), 1000 frames per trial and 100
untouched cycles. Episodes are sampled without length bias: B independent games each play their
first K trials (B x K >= the requested number), run in chunks until every game has finished K.

Writes benchmarks/results/npc.json ({"machine", "scenarios": {"1v1": {"goal_rate", "goal_rate_ci95",
"captured_rate", "out_of_bounds_rate", "out_of_time_rate", "episodes", "mean_length",
"real_hfo_goal_rate", ...}}, "step_cost": ...}) and prints the table next to the real agent2d
numbers (spec hfo.md section 6; fullstate figures where given).

    python -m benchmarks.npc_baselines [--episodes 2000] [--scenarios 1v0,1v1,...] [--quick]
"""

from __future__ import annotations

import argparse
import math
import time

import jax
import jax.numpy as jnp
import numpy as np

from jaxsoccer import physics as ph
from jaxsoccer.game import referee
from jaxsoccer.game import scripted as npc
from jaxsoccer.game.params import EnvConfig, EnvParams, make_layout
from jaxsoccer.game.state import CAPTURED_BY_DEFENSE, GOAL, IN_GAME, OUT_OF_BOUNDS, OUT_OF_TIME
from jaxsoccer.util.stats import wilson_interval

# Real HFO, agent2d base teams, 1000 episodes each (spec section 6); fullstate where measured.
REAL_HFO = {"1v0": 99.1, "1v1": 80.0, "1v2": 49.9, "2v1": 80.6, "2v2": 63.5}
REAL_HFO_NOTE = {"1v1": "fullstate (81.3 without)", "2v1": "fullstate (84.1 without)"}


def scenario(name):
    n, m = name.split("v")
    return int(n), int(m)


def make_game(n_off, n_def, offense_style="agent2d", defense_style="agent2d", params=None, intercept_model="uniform"):
    """(layout, params, init(key) -> state, step(state, key) -> (state, status, length)) for one
    all-scripted game with same-step autoreset (``intercept_model``: EnvConfig's)."""
    cfg = EnvConfig(
        offense_agents=0,
        offense_npcs=n_off,
        defense_agents=0,
        defense_npcs=n_def,
        offense_team=offense_style if isinstance(offense_style, str) and "," not in offense_style else "agent2d",
        defense_team=defense_style if isinstance(defense_style, str) and "," not in defense_style else "agent2d",
        intercept_model=intercept_model,
    )
    lay = make_layout(cfg)
    prm = EnvParams() if params is None else params

    def init(key):
        return referee.new_state(key, prm, lay)

    def step(state, key):
        k_npc, k_phys, k_reset = jax.random.split(key, 3)
        cmds, mem = npc.npc_commands(state, prm, lay, offense_style, defense_style, k_npc)
        world = ph.step(state.world, cmds, prm.physics, k_phys)
        status, new = referee.analyse(state, world, prm, lay)
        new = new.replace(npc_memory=mem)
        length = new.trial_time
        done = status != IN_GAME
        fresh = referee.start_trial(k_reset, new, prm, lay)
        nxt = jax.tree_util.tree_map(lambda a, b: jnp.where(done, a, b), fresh, new)
        return nxt, status, length

    return lay, prm, init, step


def make_runner(n_off, n_def, batch, chunk, offense_style="agent2d", defense_style="agent2d", intercept_model="uniform"):
    lay, prm, init, step = make_game(n_off, n_def, offense_style, defense_style, intercept_model=intercept_model)
    vstep = jax.vmap(step)

    @jax.jit
    def init_b(key):
        return jax.vmap(init)(jax.random.split(key, batch))

    @jax.jit
    def run_chunk(states, key):
        def body(s, k):
            s, status, length = vstep(s, jax.random.split(k, batch))
            return s, (status, length)

        states, (status, length) = jax.lax.scan(body, states, jax.random.split(key, chunk))
        return states, status, length

    return init_b, run_chunk


def run_scenario(
    name, episodes, batch=None, chunk=100, seed=0, offense_style="agent2d", defense_style="agent2d", max_chunks=400, verbose=True, intercept_model="uniform"
):
    n_off, n_def = scenario(name)
    batch = batch or min(episodes, 1000)
    per = int(math.ceil(episodes / batch))
    init_b, run_chunk = make_runner(n_off, n_def, batch, chunk, offense_style, defense_style, intercept_model)
    key = jax.random.PRNGKey(seed)
    k0, key = jax.random.split(key)
    states = init_b(k0)
    jax.block_until_ready(states)
    outcomes = [[] for _ in range(batch)]
    lengths = [[] for _ in range(batch)]
    steps = 0
    t_compile = None
    t_run = 0.0
    for _c in range(max_chunks):
        key, kc = jax.random.split(key)
        t1 = time.perf_counter()
        states, status, length = run_chunk(states, kc)
        status = np.asarray(status)
        length = np.asarray(length)
        dt = time.perf_counter() - t1
        if t_compile is None:
            t_compile = dt
        else:
            t_run += dt
            steps += chunk
        tt, bb = np.nonzero(status != IN_GAME)
        order = np.lexsort((tt, bb))
        for t, b in zip(tt[order], bb[order]):
            if len(outcomes[b]) < per:
                outcomes[b].append(int(status[t, b]))
                lengths[b].append(int(length[t, b]))
        if min(len(o) for o in outcomes) >= per:
            break
    done = [o for o in outcomes]
    flat = [x for o in done for x in o]
    flat_len = [x for o in lengths for x in o]
    n = len(flat)
    cnt = {s: sum(1 for x in flat if x == s) for s in (GOAL, CAPTURED_BY_DEFENSE, OUT_OF_BOUNDS, OUT_OF_TIME)}
    lo, hi = wilson_interval(cnt[GOAL], n)
    res = {
        "goal_rate": cnt[GOAL] / n,
        "goal_rate_ci95": [lo, hi],
        "captured_rate": cnt[CAPTURED_BY_DEFENSE] / n,
        "out_of_bounds_rate": cnt[OUT_OF_BOUNDS] / n,
        "out_of_time_rate": cnt[OUT_OF_TIME] / n,
        "episodes": n,
        "mean_length": float(np.mean(flat_len)) if flat_len else 0.0,
        "real_hfo_goal_rate": REAL_HFO.get(name, None) and REAL_HFO[name] / 100.0,
        "batch": batch,
        "offense_style": offense_style,
        "defense_style": defense_style,
        "compile_plus_first_chunk_s": t_compile,
        "game_steps_per_s": (batch * steps / t_run) if t_run > 0 else None,
        "incomplete_games": sum(1 for o in outcomes if len(o) < per),
    }
    if name in REAL_HFO_NOTE:
        res["real_hfo_note"] = REAL_HFO_NOTE[name]
    if verbose:
        print(
            f"{name}: {n} episodes, goal {100 * res['goal_rate']:.1f}% [{100 * lo:.1f}, {100 * hi:.1f}], captured {100 * res['captured_rate']:.1f}%, oob {100 * res['out_of_bounds_rate']:.1f}%, time {100 * res['out_of_time_rate']:.1f}%, mean length {res['mean_length']:.1f}; {res['game_steps_per_s'] or 0:,.0f} game-steps/s",
            flush=True,
        )
    return res


def step_cost(name="2v2", batch=1024, steps=50, seed=0, stages=3):
    """games/s of one batched step, jitted scan of ``steps`` cycles: npc_commands alone (on a
    freshly jittered state each cycle), physics.step alone, and the whole all-NPC game step
    (npc_commands + physics + referee + autoreset); ``stages=1``: the whole step only. Median of 3
    timed runs after compilation."""
    n_off, n_def = scenario(name)
    lay, prm, init, step = make_game(n_off, n_def)
    states = jax.jit(jax.vmap(init))(jax.random.split(jax.random.PRNGKey(seed), batch))

    def jitter(states, k):
        # a different state every step (tiny ball / player shifts), so that XLA cannot hoist the
        # key-independent scripted-player computation out of the timing loop
        d = jax.random.uniform(k, (batch, 2), states.world.pos.dtype, -0.3, 0.3)
        w = states.world
        return states.replace(world=w.replace(ball_pos=w.ball_pos + d, pos=w.pos + d[:, None, :]))

    @jax.jit
    def npc_only(states, key):
        def body(carry, k):
            k1, k2 = jax.random.split(k)
            c, _ = jax.vmap(lambda s, kk: npc.npc_commands(s, prm, lay, "agent2d", "agent2d", kk))(jitter(states, k1), jax.random.split(k2, batch))
            return carry + jnp.sum(c.power), None

        out, _ = jax.lax.scan(body, jnp.zeros(()), jax.random.split(key, steps))
        return out

    @jax.jit
    def physics_only(states, key):
        def body(s, k):
            k1, k2 = jax.random.split(k)
            cmds = ph.Commands.make(ph.DASH, 50.0, 0.0, num_players=lay.num_players, dtype=s.world.pos.dtype)
            w = jax.vmap(lambda w, kk: ph.step(w, cmds, prm.physics, kk))(s.world, jax.random.split(k2, batch))
            return s.replace(world=w), None

        s, _ = jax.lax.scan(body, states, jax.random.split(key, steps))
        return jnp.sum(s.world.pos)

    @jax.jit
    def full(states, key):
        def body(s, k):
            s, _, _ = jax.vmap(step)(s, jax.random.split(k, batch))
            return s, None

        s, _ = jax.lax.scan(body, states, jax.random.split(key, steps))
        return jnp.sum(s.world.pos)

    out = {}
    for nm, fn in (("npc_commands", npc_only), ("physics_step", physics_only), ("game_step", full))[3 - stages :]:
        t0 = time.perf_counter()
        jax.block_until_ready(fn(states, jax.random.PRNGKey(1)))
        comp = time.perf_counter() - t0
        runs = []
        for r in range(3):
            t0 = time.perf_counter()
            jax.block_until_ready(fn(states, jax.random.PRNGKey(2 + r)))
            runs.append(time.perf_counter() - t0)
        med = float(np.median(runs))
        out[nm] = {"games_per_s": batch * steps / med, "batch": batch, "steps": steps, "compile_plus_first_s": comp, "median_s": med}
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(allow_abbrev=False)
    ap.add_argument("--episodes", type=int, default=2000)
    ap.add_argument("--scenarios", default="1v0,1v1,1v2,2v1,2v2")
    ap.add_argument("--batch", type=int, default=None)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--quick", action="store_true", help="200 episodes, no step-cost measurement")
    ap.add_argument("--no-write", action="store_true")
    ap.add_argument(
        "--intercept-model",
        default="uniform",
        choices=("uniform", "librcsc"),
        help="EnvConfig.intercept_model; anything but the default only prints (no write)",
    )
    ap.add_argument("--cost", action="store_true", help="also measure the batched NPC step cost (2v2, batch 1024)")
    ap.add_argument("--cost-only", action="store_true", help="only measure the step cost and update it in results/npc.json")
    a = ap.parse_args(argv)
    if a.cost_only:
        import json
        import os

        from benchmarks.common import RESULTS, machine_info, write_json

        path = os.path.join(RESULTS, "npc.json")
        payload = json.load(open(path)) if os.path.exists(path) else {"benchmark": "npc_baselines", "scenarios": {}}
        cost = step_cost(stages=1 if a.quick else 3)
        if a.quick:  # a smoke check: print, keep the committed figures
            print("step cost (2v2, batch 1024):", {k: f"{v['games_per_s']:,.0f} games/s" for k, v in cost.items()})
            return
        payload["step_cost"] = cost
        payload["step_cost_machine"] = machine_info()
        print("step cost (2v2, batch 1024):", {k: f"{v['games_per_s']:,.0f} games/s" for k, v in payload["step_cost"].items()})
        print("wrote", write_json("npc.json", payload))
        return
    eps = 200 if a.quick else a.episodes
    from benchmarks.common import machine_info, write_json

    res = {}
    for name in a.scenarios.split(","):
        res[name] = run_scenario(name, eps, a.batch, seed=a.seed, intercept_model=a.intercept_model)
    print()
    print(f"{'scenario':>8} {'jaxsoccer goal %':>22} {'real agent2d %':>15} {'gap':>6}  captured  oob   time  length")
    for name, r in res.items():
        real = REAL_HFO.get(name)
        g = 100 * r["goal_rate"]
        lo, hi = (100 * x for x in r["goal_rate_ci95"])
        gap = f"{g - real:+.1f}" if real is not None else "  -"
        print(
            f"{name:>8} {g:6.1f} [{lo:5.1f}, {hi:5.1f}] {('%.1f' % real) if real is not None else '-':>15} {gap:>6}  {100 * r['captured_rate']:7.1f} {100 * r['out_of_bounds_rate']:5.1f} {100 * r['out_of_time_rate']:5.1f} {r['mean_length']:7.1f}"
        )
    import json
    import os

    from benchmarks.common import RESULTS

    # the scenarios not measured now, the step cost and the notes of the committed file are kept
    path = os.path.join(RESULTS, "npc.json")
    payload = json.load(open(path)) if os.path.exists(path) else {}
    machine = machine_info()
    scenarios = payload.get("scenarios", {})
    for name, r in res.items():
        scenarios[name] = dict(r, measured=machine["date"])
    payload.update(
        benchmark="npc_baselines",
        machine=machine,
        settings={"physics_noise": True, "spawn": "HFO defaults", "frames_per_trial": 1000, "untouched_time": 100, "styles": "agent2d vs agent2d"},
        scenarios=scenarios,
    )
    if a.cost:
        payload["step_cost"] = step_cost()
        print("step cost (2v2, batch 1024):", {k: f"{v['games_per_s']:,.0f} games/s" for k, v in payload["step_cost"].items()})
    if not a.no_write and not a.quick and a.intercept_model == "uniform":
        print("wrote", write_json("npc.json", payload))


if __name__ == "__main__":
    main()
