"""Scripted players (jaxsoccer.game.scripted): jit / vmap contract, agent slots, styles, and a short batched
all-NPC 1v1 run that produces goals and captures."""

import chex
import jax
import jax.numpy as jnp
import numpy as np
import pytest

from benchmarks.npc_baselines import make_game
from jaxsoccer import behaviours as sk
from jaxsoccer import physics as ph
from jaxsoccer.game import referee
from jaxsoccer.game import scripted as npc
from jaxsoccer.game.params import EnvConfig, EnvParams, make_layout
from jaxsoccer.game.state import CAPTURED_BY_DEFENSE, GOAL, IN_GAME
from jaxsoccer.util.stats import wilson_interval

PARAMS = EnvParams()


@pytest.fixture(scope="module")
def game_1v1():
    """A compiled batched 1v1 all-NPC game step (shared by the tests below)."""
    lay, prm, init, step = make_game(1, 1)
    init_b = jax.jit(jax.vmap(init))
    step_b = jax.jit(jax.vmap(step))
    return lay, init_b, step_b


def test_npc_commands_traces_once_and_vmaps():
    lay = make_layout(EnvConfig(offense_agents=0, offense_npcs=1, defense_npcs=1))

    @jax.jit
    @chex.assert_max_traces(n=1)
    def f(states, keys):
        return jax.vmap(lambda s, k: npc.npc_commands(s, PARAMS, lay, "agent2d", "agent2d", k))(states, keys)

    B = 256
    s1 = jax.vmap(lambda k: referee.new_state(k, PARAMS, lay))(jax.random.split(jax.random.PRNGKey(0), B))
    s2 = jax.vmap(lambda k: referee.new_state(k, PARAMS, lay))(jax.random.split(jax.random.PRNGKey(1), B))
    c1, m1 = f(s1, jax.random.split(jax.random.PRNGKey(2), B))
    c2, m2 = f(s2, jax.random.split(jax.random.PRNGKey(3), B))
    assert c1.kind.shape == (B, 2) and m1.shape == (B, 2, sk.MEMORY_WIDTH)
    assert isinstance(c1, ph.Commands)
    assert np.all(np.isin(np.asarray(c2.kind), [ph.NONE, ph.DASH, ph.TURN, ph.KICK, ph.TACKLE, ph.CATCH]))
    assert np.all(np.isfinite(np.asarray(c2.power))) and np.all(np.isfinite(np.asarray(c2.angle)))


def test_agent_slots_get_none_and_passive_stands_still():
    cfg = EnvConfig(offense_agents=0, offense_npcs=1, defense_agents=1, defense_npcs=1)
    lay = make_layout(cfg)
    st = referee.new_state(jax.random.PRNGKey(4), PARAMS, lay)
    f = jax.jit(lambda s, k: npc.npc_commands(s, PARAMS, lay, "passive", "agent2d", k))
    c, _ = f(st, jax.random.PRNGKey(5))
    kind = np.asarray(c.kind)
    assert kind[lay.agent_slots[0]] == ph.NONE  # the defense agent
    assert np.all(kind[list(lay.offense_slots)] == ph.NONE)  # passive offense
    assert kind[lay.goalie_slot] != ph.NONE  # the scripted goalie acts (moves to its position)


def test_bad_style_names():
    lay = make_layout(EnvConfig(offense_agents=0, offense_npcs=2, defense_npcs=1))
    st = referee.new_state(jax.random.PRNGKey(0), PARAMS, lay)
    with pytest.raises(ValueError, match="helios2013"):
        npc.npc_commands(st, PARAMS, lay, "helios2013", "agent2d", None)
    with pytest.raises(ValueError, match="need 1 or 2"):
        npc.npc_commands(st, PARAMS, lay, ("agent2d", "agent2d", "random"), "agent2d", None)


# slow (~1 min of batched games; benchmarks.npc_baselines measures the rates); the recorded-goalie tests stay
@pytest.mark.slow
def test_short_batched_1v1_run_scores_and_captures(game_1v1):
    lay, init_b, step_b = game_1v1
    B, T = 96, 160
    s = init_b(jax.random.split(jax.random.PRNGKey(7), B))
    key = jax.random.PRNGKey(8)
    statuses = []
    for _t in range(T):
        key, k = jax.random.split(key)
        s, status, _ = step_b(s, jax.random.split(k, B))
        statuses.append(np.asarray(status))
    st = np.stack(statuses)
    assert np.sum(st == GOAL) > 0 and np.sum(st == CAPTURED_BY_DEFENSE) > 0
    assert np.sum(st != IN_GAME) >= B // 2  # most games finished at least one trial


def test_npc_memory_keeps_pending_kick_and_recovery_flag():
    lay = make_layout(EnvConfig(offense_agents=0, offense_npcs=1, defense_npcs=1))
    st = referee.new_state(jax.random.PRNGKey(0), PARAMS, lay)
    w = st.world
    # tired player: stamina below half -> recovery mode flag set in column 3
    w = w.replace(stamina=w.stamina.at[0].set(3000.0))
    st = st.replace(world=w)
    _, mem = jax.jit(lambda s: npc.npc_commands(s, PARAMS, lay, "passive", "passive", None))(st)
    assert float(mem[0, 3]) == 1.0 and float(mem[1, 3]) == 0.0
    assert np.all(np.asarray(mem[:, :3]) == 0.0)


def test_wilson_interval():
    lo, hi = wilson_interval(800, 1000)
    assert lo < 0.8 < hi and abs((hi - lo) - 0.0496) < 0.002


@pytest.mark.slow
@pytest.mark.parametrize("off,dfn", [("handcoded", "handcoded"), ("random", "random"), ("agent2d,handcoded", "agent2d")])
def test_styles_run_2v2(off, dfn):
    lay, prm, init, step = make_game(2, 2, off, dfn)
    B = 32
    init_b = jax.jit(jax.vmap(init))
    step_b = jax.jit(jax.vmap(step))
    s = init_b(jax.random.split(jax.random.PRNGKey(0), B))
    key = jax.random.PRNGKey(1)
    done = 0
    for _ in range(120):
        key, k = jax.random.split(key)
        s, status, _ = step_b(s, jax.random.split(k, B))
        done += int(np.sum(np.asarray(status) != IN_GAME))
    assert done > 0
    assert np.all(np.isfinite(np.asarray(s.world.pos)))


def _records(name):
    import json
    import os

    path = os.path.join(os.path.dirname(__file__), "data", "conformance", "features", name)
    return [json.loads(line) for line in open(path)]


@pytest.mark.parametrize(
    "fname,episode,start,checks", [("high_level_1v1_npc_goalie.jsonl", 0, 115, (117, 119, 121)), ("low_level_1v1_npc_goalie.jsonl", 0, 75, (77, 79, 81))]
)
def test_goalie_follows_recorded_hfo_goalie(fname, episode, start, checks):
    """Replays a shot recorded from the real HFO (agent2d goalie, 1v1): from the recorded state
    after the kick our goalie (noise off) must move like the real one (a lateral back-dash slide
    along its line), within 0.35 m at the recorded cycles."""
    recs = {(r["episode"], r["cycle"]): r for r in _records(fname)}

    def split(r):
        a = [p for p in r["players"] if p["is_agent"]][0]
        g = [p for p in r["players"] if p["goalie"]][0]
        return a, g

    r0 = recs[(episode, start)]
    a, g = split(r0)
    lay = make_layout(EnvConfig(offense_agents=0, offense_npcs=1, defense_npcs=1))
    side, unum, goalie, _ = lay.arrays()
    w = ph.new_world(2, side=side, unum=unum, goalie=goalie, dtype=np.float32)
    w = ph.place(
        w,
        np.array([[a["x"], a["y"]], [g["x"], g["y"]]], np.float32),
        ball_pos=np.array([r0["ball"]["x"], r0["ball"]["y"]], np.float32),
        ball_vel=np.array([r0["ball"]["vx"], r0["ball"]["vy"]], np.float32),
        body=np.radians([a["body_deg"], g["body_deg"]]).astype(np.float32),
    )
    w = w.replace(vel=np.array([[a["vx"], a["vy"]], [g["vx"], g["vy"]]], np.float32))

    @jax.jit
    def step(w):
        from jaxsoccer import behaviours as sk

        c = sk.goalie(sk.SkillContext.create(w, PARAMS, lay), 1)
        cmds = ph.Commands.make(np.array([0, 0]), 0.0, 0.0, dtype=np.float32)
        cmds = cmds.replace(kind=cmds.kind.at[1].set(c.kind), power=cmds.power.at[1].set(c.power), angle=cmds.angle.at[1].set(c.angle))
        return ph.step(w, cmds, PARAMS.physics)

    for t in range(start, max(checks) + 1):
        if t in checks:
            _, g = split(recs[(episode, t)])
            err = float(np.hypot(float(w.pos[1, 0]) - g["x"], float(w.pos[1, 1]) - g["y"]))
            assert err < 0.35, (t, err)
        w = step(w)


# slow (two compiles of the 2v1 scripted step); sparse_cond == dense stays in the default run through
# test_perf_equivalence (collisions) and test_highlevel_fidelity (the agent's ball-needing actions)
@pytest.mark.slow
def test_sparse_onball_planning_equals_dense():
    """sparse_cond runs the on-ball planners only where a scripted player has the ball; the
    commands must equal the dense computation exactly, over a batch of mid-game states."""
    import jaxsoccer
    from jaxsoccer.game import scripted as npc_mod

    env, params = jaxsoccer.make("2v1", offense_on_ball=1)  # the scripted teammate (unum 7) starts on the ball
    keys = jax.random.split(jax.random.PRNGKey(5), 32)
    _, s = jax.vmap(env.reset, in_axes=(0, None))(keys, params)
    # half the games keep the ball at the scripted player's feet, the other half move it away
    away = jnp.arange(32) % 2 == 1
    ball = jnp.where(away[:, None], s.world.ball_pos + jnp.array([6.0, 3.0]), s.world.ball_pos)
    s = s.replace(world=s.world.replace(ball_pos=ball))
    lay = env.layout
    f = lambda dense: jax.jit(jax.vmap(lambda st, k: npc_mod.npc_commands(st, params, lay, "agent2d", "agent2d", k, dense=dense)))(s, keys)
    (cs, ms), (cd, md) = f(False), f(True)
    on = jax.vmap(lambda st: npc_mod.onball_slot(npc_mod.sk.SkillContext.create(st.world, params, lay, st.npc_memory))[1])(s)
    assert int(jnp.sum(on)) > 0 and int(jnp.sum(~on)) > 0  # both kinds of games are in the batch
    for a, b in zip(jax.tree.leaves((cs, ms)), jax.tree.leaves((cd, md))):
        np.testing.assert_array_equal(np.asarray(a), np.asarray(b))
