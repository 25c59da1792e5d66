"""HFO referee semantics on constructed states (spec hfo.md section 1): check order, the one-cycle
out-of-bounds lag, the two-touch capture and the goalie's immediate capture, the time limits,
spawn rules and the episode statistics."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxsoccer import physics as ph
from jaxsoccer.game import referee
from jaxsoccer.game.params import EnvConfig, EnvParams
from jaxsoccer.game.state import CAPTURED_BY_DEFENSE, GOAL, IN_GAME, OUT_OF_BOUNDS, OUT_OF_TIME

CFG = EnvConfig(offense_agents=1, offense_npcs=1, defense_npcs=2)  # slots: l7, l11, r1 (goalie), r2
LAY = CFG.layout()
PARAMS = EnvParams()
ANALYSE = jax.jit(lambda s, w: referee.analyse(s, w, PARAMS, LAY))


def base_state(ball=(30.0, 0.0), players=((10.0, 10.0), (10.0, -10.0), (52.5, 0.0), (45.0, 20.0))):
    s = referee.new_state(jax.random.PRNGKey(0), PARAMS, LAY)
    w = ph.place(s.world, jnp.asarray(players, jnp.float32), ball_pos=jnp.asarray(ball, jnp.float32))
    return s.replace(world=w, ball_prev=w.ball_pos)


def with_ball(state, ball, prev=None):
    w = state.world.replace(ball_pos=jnp.asarray(ball, jnp.float32))
    if prev is not None:
        state = state.replace(ball_prev=jnp.asarray(prev, jnp.float32))
    return w, state


def test_layout_unums_and_goalie():
    assert LAY.unum == (7, 11, 1, 2)
    assert LAY.is_agent == (False, True, False, False)  # the single offense agent is unum 11
    assert LAY.goalie_slot == 2 and LAY.agent_slots == (1,)
    d = EnvConfig(offense_agents=0, offense_npcs=1, defense_agents=1, defense_npcs=2).layout()
    assert d.unum == (11, 1, 2, 3) and d.is_agent == (False, False, False, True)  # highest defense unum
    g = EnvConfig(offense_agents=0, offense_npcs=1, defense_agents=1, defense_npcs=1, agent_play_goalie=True).layout()
    assert g.is_agent == (False, True, False) and g.goalie[1]


def test_in_game_and_untouched_counter():
    s = base_state()
    st, s1 = ANALYSE(s, s.world)
    assert int(st) == IN_GAME and int(s1.untouched) == 1 and int(s1.holder) == -1


def test_goal_then_precedence_over_out_of_bounds():
    s = base_state(ball=(52.0, 6.0))
    w, s = with_ball(s, (53.0, 6.5), prev=(52.0, 6.0))
    st, _ = ANALYSE(s, w)
    assert int(st) == GOAL
    # wide of the post: no goal now; out of bounds is reported one cycle later (previous position)
    s = base_state(ball=(52.0, 8.0))
    w, s = with_ball(s, (53.0, 8.5), prev=(52.0, 8.0))
    st, s1 = ANALYSE(s, w)
    assert int(st) == IN_GAME
    st2, _ = ANALYSE(s1, w)
    assert int(st2) == OUT_OF_BOUNDS


def test_out_of_bounds_lags_one_cycle():
    s = base_state(ball=(0.5, 0.0))
    w, s = with_ball(s, (-0.5, 0.0), prev=(0.5, 0.0))  # crosses the half-way line now
    st, s1 = ANALYSE(s, w)
    assert int(st) == IN_GAME
    st, _ = ANALYSE(s1, w)
    assert int(st) == OUT_OF_BOUNDS
    s = base_state(ball=(20.0, 33.9))
    w, s = with_ball(s, (20.0, 34.2), prev=(20.0, 33.9))
    st, s1 = ANALYSE(s, w)
    assert int(st) == IN_GAME and int(ANALYSE(s1, w)[0]) == OUT_OF_BOUNDS


def test_defender_captures_after_two_touches_goalie_at_once():
    # field defender r2 (slot 3) within 1.085 m: first cycle take = 1, second take = 2, captured the cycle after
    s = base_state(ball=(45.5, 20.0))
    st, s1 = ANALYSE(s, s.world)
    assert int(st) == IN_GAME and int(s1.take_time) == 1 and int(s1.holder) == 3
    st, s2 = ANALYSE(s1, s1.world)
    assert int(st) == IN_GAME and int(s2.take_time) == 2
    st, _ = ANALYSE(s2, s2.world)
    assert int(st) == CAPTURED_BY_DEFENSE
    # an offense touch in between resets take; no touch leaves it unchanged
    s = base_state(ball=(45.5, 20.0))
    _, s1 = ANALYSE(s, s.world)
    w, s1 = with_ball(s1, (30.0, 0.0), prev=(45.5, 20.0))
    _, s2 = ANALYSE(s1, w)
    assert int(s2.take_time) == 1  # nobody near: unchanged
    w = s2.world.replace(pos=s2.world.pos.at[1].set(jnp.array([30.5, 0.0])))
    _, s3 = ANALYSE(s2, w)
    assert int(s3.take_time) == 0 and int(s3.holder) == 1
    # the goalie captures on its first cycle in range
    s = base_state(ball=(51.8, 0.3))
    st, _ = ANALYSE(s, s.world)
    assert int(st) == CAPTURED_BY_DEFENSE
    # a defender in range wins over an offense player in range
    s = base_state(ball=(45.5, 20.0), players=((10.0, 10.0), (46.0, 20.3), (52.5, 0.0), (45.0, 20.0)))
    _, s1 = ANALYSE(s, s.world)
    assert int(s1.holder) == 3 and int(s1.take_time) == 1


def test_out_of_time_trial_and_untouched_limits():
    s = base_state().replace(untouched=jnp.asarray(100, jnp.int32))
    st, _ = ANALYSE(s, s.world)
    assert int(st) == IN_GAME  # 100 > 100 is false
    s = base_state().replace(untouched=jnp.asarray(101, jnp.int32))
    assert int(ANALYSE(s, s.world)[0]) == OUT_OF_TIME
    s = base_state().replace(trial_time=jnp.asarray(999, jnp.int32))
    assert int(ANALYSE(s, s.world)[0]) == IN_GAME
    s = base_state().replace(trial_time=jnp.asarray(1000, jnp.int32))
    assert int(ANALYSE(s, s.world)[0]) == OUT_OF_TIME
    # negative limits: unlimited
    p = EnvParams(frames_per_trial=-1, untouched_time=-1)
    s = base_state().replace(trial_time=jnp.asarray(5000, jnp.int32), untouched=jnp.asarray(5000, jnp.int32))
    assert int(referee.analyse(s, s.world, p, LAY)[0]) == IN_GAME


def test_untouched_counts_101_cycles_then_out_of_time():
    s = base_state()
    for t in range(101):
        st, s = ANALYSE(s, s.world)
        assert int(st) == IN_GAME, t
    st, _ = ANALYSE(s, s.world)
    assert int(st) == OUT_OF_TIME


@pytest.mark.parametrize("on_ball", [0, 1, 2, 5])
def test_spawn_rules(on_ball):
    p = EnvParams(offense_on_ball=on_ball)
    keys = jax.random.split(jax.random.PRNGKey(on_ball), 512)
    s0 = referee.new_state(jax.random.PRNGKey(9), p, LAY)
    ws = jax.jit(jax.vmap(lambda k: referee.spawn(k, s0.world, p, LAY)))(keys)
    b = np.asarray(ws.ball_pos)
    pos = np.asarray(ws.pos)
    assert np.all((b[:, 0] >= 0) & (b[:, 0] <= 10.5)) and np.all(np.abs(b[:, 1]) <= 27.2)
    np.testing.assert_allclose(pos[:, 2], [[52.5, 0.0]] * 512)  # goalie on the goal line centre
    assert np.all((pos[:, 3, 0] >= 42) & (pos[:, 3, 0] <= 52.5)) and np.all(np.abs(pos[:, 3, 1]) <= 27.2)
    off = pos[:, :2]
    assert np.all((off[..., 0] >= -0.1) & (off[..., 0] <= 52.5)) and np.all(np.abs(off[..., 1]) <= 27.2 + 1e-5)
    on = np.all(np.isclose(off, np.stack([b[:, 0] - 0.1, b[:, 1]], -1)[:, None, :], atol=1e-5), -1)  # (B, 2)
    if on_ball == 0:
        assert not on.any()
    elif on_ball <= 2:
        assert on[:, on_ball - 1].all() and not on[:, 2 - on_ball].any()
    else:  # k > N_off: a random offense player
        assert on.any(1).all() and 0.3 < on[:, 0].mean() < 0.7
    np.testing.assert_array_equal(np.asarray(ws.vel), 0.0)
    np.testing.assert_array_equal(np.asarray(ws.stamina), 8000.0)
    np.testing.assert_array_equal(np.asarray(ws.body), np.broadcast_to(np.asarray(s0.world.body), (512, 4)))  # kept


def test_start_trial_resets_counters_keeps_countdowns():
    s = base_state().replace(take_time=jnp.asarray(1, jnp.int32), untouched=jnp.asarray(50, jnp.int32), holder=jnp.asarray(3, jnp.int32))
    s = s.replace(world=s.world.replace(tackle_cycles=s.world.tackle_cycles.at[0].set(4)))
    n = referee.start_trial(jax.random.PRNGKey(1), s, PARAMS, LAY)
    assert int(n.take_time) == 0 and int(n.untouched) == 0 and int(n.holder) == -1 and int(n.trial_time) == 0
    assert int(n.world.tackle_cycles[0]) == 4 and int(n.trials) == int(s.trials) + 1 and bool(n.first_obs)
    np.testing.assert_array_equal(np.asarray(n.ball_prev), np.asarray(n.world.ball_pos))


def test_pass_and_assist_statistics():
    # l7 (slot 0) holds and kicks, l11 (slot 1) receives, then scores: a pass for l7, an assist for l7
    s = base_state(ball=(40.0, 0.0), players=((39.5, 0.0), (20.0, 5.0), (52.5, 0.0), (45.0, 20.0)))
    _, s = ANALYSE(s, s.world)
    assert int(s.holder) == 0
    w = s.world.replace(kicked=s.world.kicked.at[0].set(True), ball_pos=jnp.array([42.0, 0.0]))
    _, s = ANALYSE(s, w)
    w = s.world.replace(kicked=jnp.zeros(4, bool), pos=s.world.pos.at[1].set(jnp.array([44.5, 0.0])), ball_pos=jnp.array([44.0, 0.0]))
    _, s = ANALYSE(s, w)
    assert int(s.holder) == 1 and int(s.stats.passes[0]) == 1 and int(s.stats.pass_from) == 0
    w = s.world.replace(ball_pos=jnp.array([52.0, 1.0]))
    _, s = ANALYSE(s, w)
    w = s.world.replace(ball_pos=jnp.array([53.0, 1.2]))
    st, s = ANALYSE(s, w)
    assert int(st) == GOAL
    assert int(s.stats.goals[1]) == 1 and int(s.stats.assists[0]) == 1 and int(s.stats.goals[0]) == 0
