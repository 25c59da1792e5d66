"""The agent's high-level actions as the real HFO executes them (issue 16, hfo.md 4.3): DRIBBLE
never shoots and holds the ball when no dribble improves the field evaluation, a dribble's queued
dashes continue on the next DRIBBLE, and MOVE tackles the ball towards the goal near it."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxsoccer
from jaxsoccer import behaviours as sk
from jaxsoccer import physics as ph
from jaxsoccer.game import actions as act
from jaxsoccer.game.state import IN_GAME


@pytest.fixture(scope="module")
def one_v_zero():
    env, params = jaxsoccer.make("1v0", actions="any", action_mask=False, deterministic=True)
    step = jax.jit(env.step_env)
    return env, params, step


def _state_with(env, params, player, body_deg, ball, ball_vel=(0.0, 0.0)):
    _, state = env.reset(jax.random.PRNGKey(0), params)
    w = ph.place(state.world, jnp.asarray([player], jnp.float32), ball_pos=jnp.asarray(ball, jnp.float32), ball_vel=jnp.asarray(ball_vel, jnp.float32))
    w = w.replace(body=jnp.asarray([np.deg2rad(body_deg)], jnp.float32), vel=jnp.zeros_like(w.vel))
    return state.replace(world=w, ball_prev=w.ball_pos)


def _act(aid):
    return jnp.asarray([aid], jnp.int32), jnp.zeros((1, 3), jnp.float32)


def test_dribble_holds_the_ball_in_front_of_an_empty_goal(one_v_zero):
    env, params, step = one_v_zero
    state = _state_with(env, params, (50.8, 0.0), 0.0, (51.5, 0.0))
    key = jax.random.PRNGKey(1)
    for t in range(60):
        key, k = jax.random.split(key)
        _, state, _, term, trunc, info = step(k, state, _act(act.DRIBBLE), params)
        assert int(info["status"]) == IN_GAME, f"cycle {t}: the trial ended ({int(info['status'])}); HFO's DRIBBLE holds the ball"
        gap = float(jnp.linalg.norm(state.world.ball_pos - state.world.pos[0]))
        assert gap < 1.3, f"cycle {t}: the ball got {gap:.2f} m away from the holder"
        assert float(jnp.linalg.norm(state.world.ball_vel)) < 1.5, f"cycle {t}: a kick at shot speed"
    assert 49.0 < float(state.world.ball_pos[0]) < 52.5


def test_dribble_never_shoots_and_queues_its_dashes(one_v_zero):
    env, params, step = one_v_zero
    # open field ahead: the best short dribble beats holding; the ball moves a short way
    state = _state_with(env, params, (20.0, 5.0), 0.0, (20.7, 5.0))
    _, s1, _, _, _, info = step(jax.random.PRNGKey(2), state, _act(act.DRIBBLE), params)
    assert bool(info["last_action_ok"][0])
    assert 0.05 < float(jnp.linalg.norm(s1.world.ball_vel)) < 1.5, "a dribble kick, not a shot"
    intent = np.asarray(s1.npc_memory[0, act.INTENT_COLUMNS])
    assert intent[0] + intent[1] >= 1, f"no queued turns / dashes after the dribble kick: {intent}"
    # the next DRIBBLE without the ball continues the queue (a dash or a turn, not nothing)
    kickable = sk.SkillContext.create(s1.world, params, env.layout, s1.npc_memory).kickable[0]
    if not bool(kickable):
        cmd, _, new, _ = act.agent_commands(env.action_spec, s1, _act(act.DRIBBLE), params, env.layout, jax.random.PRNGKey(3))
        assert int(cmd.kind[0]) in (ph.DASH, ph.TURN)
        assert float(new[0, 0] + new[0, 1]) == float(intent[0] + intent[1]) - 1
    # any other action drops the queue, as HFO's intention expires when not continued
    _, s2, _, _, _, _ = step(jax.random.PRNGKey(4), s1, _act(act.MOVE), params)
    assert float(jnp.sum(jnp.abs(s2.npc_memory[0, act.INTENT_COLUMNS]))) == 0.0


# slow (~1.5 min of rollouts); the hand-built DRIBBLE tests above stay in the default run
@pytest.mark.slow
def test_dribble_never_kicks_at_shot_speed_over_many_trials():
    env, params = jaxsoccer.make("1v0", actions="any", action_mask=False)
    B, T = 32, 150

    def one(carry, key):
        obs, state = carry
        kick = obs[:, 5] > 0
        a = (jnp.where(kick, act.DRIBBLE, act.MOVE).astype(jnp.int32), jnp.zeros((1, 3)))
        obs, state, _, _, _, _ = env.step(key, state, a, params)
        return (obs, state), (kick[0], jnp.linalg.norm(state.world.ball_vel))

    @jax.jit
    def run(key):
        carry = jax.vmap(lambda k: env.reset(k, params))(jax.random.split(key, B))
        return jax.lax.scan(lambda c, k: jax.vmap(one)(c, jax.random.split(k, B)), carry, jax.random.split(key, T))[1]

    kick, speed = run(jax.random.PRNGKey(5))
    after_dribble = np.asarray(speed)[np.asarray(kick)]
    assert after_dribble.size > 1000
    assert after_dribble.max() < 1.5, f"a DRIBBLE produced a ball speed of {after_dribble.max():.2f} m/cycle (HFO: none of 325,847 did)"


def test_move_tackles_a_ball_rolling_towards_the_goal(one_v_zero):
    env, params, step = one_v_zero
    # the ball 1.2 m ahead, rolling on towards the goal: out of reach for 5+ cycles, within 10 m
    # of the goal, the player facing it -> agent2d's fourth tackle trigger
    state = _state_with(env, params, (44.0, 0.0), 0.0, (45.2, 0.0), ball_vel=(1.6, 0.0))
    ctx = sk.SkillContext.create(state.world, params, env.layout, state.npc_memory)
    self_min, _, _ = sk.team_reach(ctx, 0)
    prob, tdir, found = sk.tackle_v12(ctx, 0)
    assert int(self_min) >= 5 and float(prob) >= 0.8 and bool(found), (int(self_min), float(prob))
    cmd = sk.move(ctx, 0)
    assert int(cmd.kind) == ph.TACKLE
    _, after, _, _, _, _ = step(jax.random.PRNGKey(6), state, _act(act.MOVE), params)
    b, v = np.asarray(after.world.ball_pos), np.asarray(after.world.ball_vel)
    y = b[1] + v[1] * (52.5 - b[0]) / v[0]
    assert v[0] > 0 and abs(y) < 7.01 - 3.0, f"the tackle should send the ball at the goal: ball {b}, velocity {v}"
    # facing away from the goal: no tackle
    away = state.replace(world=state.world.replace(body=jnp.asarray([np.pi], jnp.float32)))
    ctx2 = sk.SkillContext.create(away.world, params, env.layout, away.npc_memory)
    assert int(sk.move(ctx2, 0).kind) != ph.TACKLE


def test_tackle_v12_skips_backward_directions_and_prefers_the_goal(one_v_zero):
    env, params, _ = one_v_zero
    state = _state_with(env, params, (40.0, 6.0), -30.0, (40.8, 5.6))
    ctx = sk.SkillContext.create(state.world, params, env.layout, state.npc_memory)
    _, tdir, found = sk.tackle_v12(ctx, 0)
    absolute = np.deg2rad(float(tdir) - 30.0)
    assert bool(found) and np.cos(absolute) > 0.0, "the tackle must send the ball forwards"
    # the ray of the chosen direction crosses the goal line inside |y| < 7.01 - 3
    y = 5.6 + np.tan(absolute) * (52.5 - 40.8)
    assert abs(y) < 4.01, f"the tackle aims at y = {y:.1f} on the goal line"


def test_move_judges_the_tackle_by_the_foul_probability_outside_the_own_penalty_area(one_v_zero):
    env, params, _ = one_v_zero
    pp = params.physics
    # the ball 1.6 m straight ahead: tackle 1 - 0.8^6 = 0.74 < 0.8, foul 1 - 0.8^10 = 0.89
    for x, foul_expected in ((10.0, True), (-45.0, False)):
        state = _state_with(env, params, (x, 0.0), 0.0, (x + 1.6, 0.0))
        ctx = sk.SkillContext.create(state.world, params, env.layout, state.npc_memory)
        prob, foul = sk.tackle_or_foul_prob(ctx, 0)
        tackle = 1.0 - (1.6 / pp.tackle_dist) ** pp.tackle_exponent
        foul_p = 1.0 - (1.6 / pp.tackle_dist) ** pp.foul_exponent
        assert bool(foul) == foul_expected
        np.testing.assert_allclose(float(prob), foul_p if foul_expected else tackle, rtol=1e-5)
    # a foul tackle travels to the server as the foul flag
    c = sk.commands_of(jnp.asarray([ph.TACKLE, ph.TACKLE, ph.DASH]), jnp.asarray([1.0, 0.0, 80.0]), jnp.asarray([10.0, 10.0, 0.0]))
    assert np.asarray(c.foul).tolist() == [True, False, False]
    np.testing.assert_allclose(np.asarray(c.power), [0.0, 0.0, 80.0])
    assert int(sk.cmd_tackle(5.0, True, True).power) == 1 and float(sk.cmd_tackle(5.0).power) == 0.0


def _two_v_one(agent_xy, mate_xy, ball, ball_vel=(0.0, 0.0), **make_kw):
    """2v1 (the agent, an agent2d mate, the goalie at (50, 0)) with the players and the ball
    placed, bodies along +x, players at rest: (env, params, agent slot, mate slot, state)."""
    env, params = jaxsoccer.make("2v1", actions="any", action_mask=False, **make_kw)
    lay = env.layout
    agent = lay.agent_slots[0]
    mate = [s for s in lay.offense_slots if s != agent][0]
    _, state = env.reset(jax.random.PRNGKey(0), params)
    pos = np.zeros((lay.num_players, 2), np.float32)
    pos[agent], pos[mate], pos[lay.goalie_slot] = agent_xy, mate_xy, (50.0, 0.0)
    w = ph.place(state.world, jnp.asarray(pos), ball_pos=jnp.asarray(ball, jnp.float32), ball_vel=jnp.asarray(ball_vel, jnp.float32))
    w = w.replace(body=jnp.zeros_like(w.body), vel=jnp.zeros_like(w.vel))
    return env, params, agent, mate, state.replace(world=w, ball_prev=w.ball_pos)


def test_agent_pass_is_heard_and_received_by_the_scripted_mate():
    """HFO's Force_Pass announces the pass; the agent2d mate hears it the next cycle, runs to the
    ball (doHeardPassReceive, then IntentionReceive for up to five cycles) and receives it."""
    env, params, agent, mate, state = _two_v_one((10.0, 0.0), (22.0, 8.0), (10.7, 0.0), deterministic=True)
    lay = env.layout
    step = jax.jit(env.step_env)
    act_pass = (jnp.asarray([act.PASS], jnp.int32), jnp.asarray([[float(lay.unum[mate]), 0.0, 0.0]], jnp.float32))
    _, state, _, _, _, info = step(jax.random.PRNGKey(1), state, act_pass, params)
    assert bool(info["last_action_ok"][0]) and int(state.world.kicked[agent]) == 1
    row = np.asarray(state.npc_memory[mate, sk.RECEIVE_COLUMNS])
    assert row[0] == sk.HEARD, f"the mate did not hear the pass: {row}"
    assert np.linalg.norm(row[1:3] - np.asarray([22.0, 8.0])) < 14.0  # a direct, lead or through pass point (+1 m)
    # the next cycles: the mate runs the receive behaviour (its row counts down) until it has the ball
    noop = (jnp.asarray([act.NOOP], jnp.int32), jnp.zeros((1, 3), jnp.float32))
    seen, got = [], False
    for t in range(25):
        _, state, _, _, _, info = step(jax.random.PRNGKey(2 + t), state, noop, params)
        seen.append(float(state.npc_memory[mate, 4]))
        if float(jnp.linalg.norm(state.world.ball_pos - state.world.pos[mate])) < 1.03:
            got = True
            break
    assert seen[0] == sk.RECEIVE_STEPS, seen
    assert got, f"the mate never reached the pass (receive rows {seen})"


@pytest.mark.parametrize("aid", [act.SHOOT, act.PASS, act.DRIBBLE, act.KICK_TO])
def test_ball_actions_without_the_ball_skip_the_planner_and_give_its_result(aid):
    """The ball-needing behaviours are gated before their planners (issue 17): without the ball
    their cheap result must be exactly what the full behaviour returns (command, success flag,
    queued intention, pass message), whatever the queued intention and collisions."""
    env, params, agent, mate, state = _two_v_one((20.0, 0.0), (30.0, 5.0), (23.0, 1.0), (0.3, 0.0))
    lay = env.layout
    w = state.world.replace(coll_ball=state.world.coll_ball.at[agent].set(True))
    mem = state.npc_memory.at[agent, act.INTENT_COLUMNS].set(jnp.asarray([1.0, 2.0, 24.0, 1.0]))
    ctx = sk.SkillContext.create(w, params, lay, mem)
    assert not bool(ctx.kickable[agent])
    args = (jnp.int32(mate), jnp.int32(lay.goalie_slot), jnp.asarray([40.0, 0.0]), jnp.float32(2.0))
    full = act._behaviour(sk, aid, ctx, agent, *args)
    cheap = act._no_ball(sk, aid, ctx, agent)
    assert not bool(act._can_play(sk, aid, ctx, agent, args[0]))
    for f, c in zip(jax.tree.leaves(full), jax.tree.leaves(cheap)):
        np.testing.assert_array_equal(np.asarray(f), np.asarray(c))
