"""Smaller rules of issue 16 on hand-built states: agent2d's normal dash power in its branch
order, HFO's hand-coded and random defence scripts, the first-kickable bonus of each source and
seed 002's goal reward for the agent's own goal only."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxsoccer
from jaxsoccer import behaviours as sk
from jaxsoccer import physics as ph
from jaxsoccer.game import rewards, scripted
from jaxsoccer.game.params import EnvConfig, EnvParams, make_layout
from jaxsoccer.game.state import GOAL, IN_GAME

PARAMS = EnvParams()


def _ctx(cfg, pos, ball, ball_vel=(0.0, 0.0), stamina=None, memory=None):
    lay = make_layout(cfg)
    from jaxsoccer.game import referee

    st = referee.new_state(jax.random.PRNGKey(0), PARAMS, lay)
    w = ph.place(st.world, jnp.asarray(pos, jnp.float32), ball_pos=jnp.asarray(ball, jnp.float32), ball_vel=jnp.asarray(ball_vel, jnp.float32))
    w = w.replace(vel=jnp.zeros_like(w.vel), body=jnp.zeros_like(w.body))
    if stamina is not None:
        w = w.replace(stamina=jnp.asarray(stamina, w.stamina.dtype))
    return sk.SkillContext.create(w, PARAMS, lay, memory), lay


def _same(a, b):
    return all(np.allclose(np.asarray(x), np.asarray(y)) for x, y in zip(jax.tree.leaves(a), jax.tree.leaves(b)))


# ------------------------------------------------------------------------ normal dash power

CFG_2V1 = EnvConfig(offense_agents=0, offense_npcs=2, defense_npcs=1)


def test_normal_dash_power_defense_line_rule_comes_before_recovery():
    # librcsc's own defense line is the second-deepest player of the team (goalie included), or
    # the deepest one when the team has no goalie: a player is behind it only when it is deeper
    # than everybody but... nobody else, i.e. deeper than its goalie. Defence (own frame x' = -x):
    # field defender at x' = -51, goalie at -50, ball at -40 (less than 20 m in front of the
    # line): full power even in recovery mode.
    cfg = EnvConfig(offense_agents=0, offense_npcs=1, defense_npcs=2)
    lay = make_layout(cfg)
    g = lay.goalie_slot
    f = [s for s in lay.defense_slots if s != g][0]
    pos = [None] * 3
    pos[0], pos[f], pos[g] = (20.0, 0.0), (51.0, 3.0), (50.0, 0.0)
    stamina = [8000.0] * 3
    stamina[f] = 3000.0
    ctx, _ = _ctx(cfg, pos, (40.0, 0.0), stamina=stamina)
    assert bool(sk.recovery_mode(ctx, f))
    assert float(sk.our_defense_line(ctx, f)) == pytest.approx(-50.0)
    assert float(sk.normal_dash_power(ctx, f)) == 100.0
    # in front of its goalie the tired defender gets the recovery power max(0, inc - 25)
    pos[f] = (45.0, 3.0)
    ctx, _ = _ctx(cfg, pos, (40.0, 0.0), stamina=stamina)
    inc = float(ctx.world.recovery[f]) * 45.0
    assert float(sk.normal_dash_power(ctx, f)) == pytest.approx(max(0.0, inc - 25.0))


def test_normal_dash_power_full_beyond_the_offside_line_else_normal():
    # player 1 beyond the offside line (the lone defender's goalie at x = 40; the line is then at
    # most the second-deepest defender, 0): full power; player 0 behind it and in front of its own
    # line gets the normal min(1.7 inc, 100)
    ctx, _ = _ctx(CFG_2V1, [(10.0, 0.0), (30.0, 5.0), (40.0, 0.0)], (12.0, -3.0))
    assert float(sk.normal_dash_power(ctx, 1)) == 100.0
    line = float(sk.their_defense_line(ctx, 0))
    assert line == pytest.approx(12.0)  # the ball is deeper than the second defender (none: 0)
    inc = float(ctx.world.recovery[0]) * 45.0
    assert float(sk.normal_dash_power(ctx, 0)) == pytest.approx(min(1.7 * inc, 100.0))


# ------------------------------------------------------------------------ defence scripts

CFG_2V2 = EnvConfig(offense_agents=0, offense_npcs=2, defense_npcs=2)


def test_handcoded_defender_branches():
    # Defender slot 3 (field player; slot 2 is the goalie) at world (20, 0); the defence's own frame is x' = -x, y' = -y.
    # Attacker 0 holds the ball at (2.5, 8): Xn 0.754; attacker 1 at (1, 0.5): Xn 0.802. Both are
    # in the script's open area (Xn >= 0.747), attacker 1 is the nearest to its GOAL_POS (0.9, 0)
    # and the ball opponent is within LOW_KICK_DIST of the ball: MARK_PLAYER(attacker 1).
    ctx, lay = _ctx(CFG_2V2, [(2.5, 8.0), (1.0, 0.5), (50.0, 0.0), (20.0, 0.0)], (3.0, 8.0))
    i = [s for s in lay.defense_slots if not lay.goalie[s]][0]
    assert i == 3
    assert _same(scripted.handcoded_defender(ctx, i), sk.mark_player(ctx, i, 1))
    # Both attackers deep in our half (not open); the ball opponent (0) is within TACKLE_DIST of
    # the defender: MOVE (the script's tackle attempt).
    ctx, _ = _ctx(CFG_2V2, [(40.0, 0.0), (38.0, 10.0), (50.0, 0.0), (44.0, 2.0)], (40.6, 0.0))
    assert _same(scripted.handcoded_defender(ctx, i), sk.move(ctx, i))
    # One attacker with the ball near the halfway line (it is also the goal opponent), the
    # defender far from both: the one-opponent open-area branch, REDUCE_ANGLE_TO_GOAL.
    ctx, _ = _ctx(CFG_2V2, [(1.5, 0.0), (30.0, -20.0), (50.0, 0.0), (35.0, 0.0)], (2.0, 0.0))
    assert _same(scripted.handcoded_defender(ctx, i), sk.reduce_angle_to_goal(ctx, i))


def test_random_defender_is_hfo_mix():
    ctx, lay = _ctx(CFG_2V2, [(20.0, 0.0), (15.0, 10.0), (50.0, 0.0), (30.0, 2.0)], (21.0, 0.0))
    i = [s for s in lay.defense_slots if not lay.goalie[s]][0]
    move, reduce = sk.move(ctx, i), sk.reduce_angle_to_goal(ctx, i)
    assert _same(scripted.random_defender(ctx, i, jnp.float32(0.1)), reduce)
    assert _same(scripted.random_defender(ctx, i, jnp.float32(0.6)), move)
    # with the ball kickable: MOVE whatever the draw
    ctx, lay = _ctx(CFG_2V2, [(10.0, 0.0), (15.0, 10.0), (50.0, 0.0), (30.0, 2.0)], (30.5, 2.0))
    assert bool(ctx.kickable[i])
    assert _same(scripted.random_defender(ctx, i, jnp.float32(0.1)), sk.move(ctx, i))


# ------------------------------------------------------------------------ rewards


def _world_at(env, params, agent_xy, ball_xy):
    _, state = env.reset(jax.random.PRNGKey(0), params)
    w = ph.place(state.world, jnp.asarray([agent_xy], jnp.float32), ball_pos=jnp.asarray(ball_xy, jnp.float32))
    return w.replace(vel=jnp.zeros_like(w.vel), ball_vel=jnp.zeros_like(w.ball_vel))


@pytest.mark.parametrize("name,paid_at", [("hausknecht", [0, 0, 0, 1, 0]), ("gym_soccer", [0, 1, 0, 0, 0])])
def test_first_kickable_bonus_when_the_trial_starts_kickable(name, paid_at):
    """A trial that starts with the ball kickable: Hausknecht's bonus comes with the first rise of
    the kickable flag (here when the agent regains the ball), gym-soccer's at the first step after
    the trial's first one with the ball kickable; each is paid once."""
    env, params = jaxsoccer.make("1v0", reward=name)
    near = _world_at(env, params, (30.0, 0.0), (30.5, 0.0))
    far = _world_at(env, params, (30.0, 0.0), (35.0, 0.0))
    mem = rewards.memory_from(near, env.layout.agent_slots, [1], first_step=True, physics=params.physics)
    got = []
    for w in (near, near, far, near, near):
        terms, mem = rewards.compute(name, mem, w, jnp.int32(IN_GAME), env.layout.agent_slots, [1], physics=params.physics)
        got.append(int(terms["first_kickable"][0]))
    assert got == paid_at


def test_seed002_pays_the_goal_to_the_agent_that_scored():
    env, params = jaxsoccer.make("2v1", reward="seed002")  # one agent (slot 0) and a scripted mate
    w = _world_at(env, params, (30.0, 0.0), (53.0, 0.0))
    mem = rewards.memory_from(w, env.layout.agent_slots, [1], physics=params.physics)
    agent = env.layout.agent_slots[0]
    mate = [s for s in env.layout.offense_slots if s != agent][0]
    out = {}
    for who, scorer in (("agent", agent), ("mate", mate), ("any", None)):
        terms, _ = rewards.compute("seed002", mem, w, jnp.int32(GOAL), env.layout.agent_slots, [1], physics=params.physics, scorer=scorer)
        out[who] = float(terms["outcome"][0])
    assert out == {"agent": 1000.0, "mate": 0.0, "any": 1000.0}
