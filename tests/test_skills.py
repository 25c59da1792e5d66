"""Behaviour primitives and HFO behaviours (jaxsoccer.behaviours) on hand-built worlds.

Each test builds a world, runs a behaviour for one player and the physics (deterministic unless
stated), and checks the spec's intent: go_to arrives, intercept meets a rolling ball, smart_kick
gives the requested ball velocity, the shot finder sees an empty goal and not a wall, passes,
the goalie catches, MOVE goes home, and HFO's success flags (spec 4.5)."""

import functools

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxsoccer import behaviours as sk
from jaxsoccer import physics as ph
from jaxsoccer.game.params import EnvConfig, EnvParams, make_layout

PARAMS = EnvParams()
PP = PARAMS.physics


@functools.lru_cache(maxsize=None)
def layout(n_off, n_def):
    return make_layout(EnvConfig(offense_agents=0, offense_npcs=n_off, defense_agents=0, defense_npcs=n_def))


def world(lay, pos, ball, ball_vel=(0.0, 0.0), body=None, vel=None):
    side, unum, goalie, _ = lay.arrays()
    P = lay.num_players
    w = ph.new_world(P, side=side, unum=unum, goalie=goalie, params=PP, dtype=jnp.float32)
    w = ph.place(
        w,
        jnp.asarray(pos, jnp.float32),
        ball_pos=jnp.asarray(ball, jnp.float32),
        ball_vel=jnp.asarray(ball_vel, jnp.float32),
        body=None if body is None else jnp.asarray(body, jnp.float32),
    )
    if vel is not None:
        w = w.replace(vel=jnp.asarray(vel, jnp.float32))
    return w


def ctx_of(lay, w):
    return sk.SkillContext.create(w, PARAMS, lay)


def stepper(lay, behaviour, key_noise=False):
    """jit(world[, key]) -> (next world, BodyCmd) with ``behaviour(ctx) -> BodyCmd`` for slot 0,
    everybody else idle."""

    @jax.jit
    def f(w, key=None):
        c = behaviour(ctx_of(lay, w))
        P = lay.num_players
        cmds = ph.Commands.make(
            jnp.zeros((P,), jnp.int32).at[c_slot(behaviour)].set(c.kind),
            jnp.zeros((P,)).at[c_slot(behaviour)].set(c.power),
            jnp.zeros((P,)).at[c_slot(behaviour)].set(c.angle),
        )
        return ph.step(w, cmds, PP, key), c

    return f


def c_slot(behaviour):
    return getattr(behaviour, "slot", 0)


def with_slot(fn, slot):
    fn.slot = slot
    return fn


# ------------------------------------------------------------------------------------ go_to


def test_go_to_reaches_point_and_then_stops():
    lay = layout(1, 1)
    target = jnp.array([30.0, 10.0])
    w = world(lay, [[20.0, -5.0], [52.5, 0.0]], [0.0, 0.0], body=[2.5, 0.0])
    f = stepper(lay, lambda c: sk.go_to(c, 0, target, 0.25, 100.0))
    oks = []
    for _ in range(45):
        w, cmd = f(w)
        oks.append(bool(cmd.ok))
    rest = np.asarray(w.pos[0] + w.vel[0] / (1 - PP.player_decay))
    assert np.linalg.norm(rest - np.asarray(target)) <= 0.3
    assert np.linalg.norm(np.asarray(w.pos[0]) - np.asarray(target)) <= 0.6
    assert oks[0] and not oks[-1]  # commands while travelling, none once the stopping point is there


def test_go_to_back_dash_when_allowed():
    lay = layout(1, 1)
    w = world(lay, [[20.0, 0.0], [52.5, 0.0]], [0.0, 0.0], body=[0.0, 0.0])
    c = jax.jit(lambda w: sk.go_to(ctx_of(lay, w), 0, jnp.array([17.0, 0.0]), 0.25, 100.0, back_ok=True))(w)
    assert int(c.kind) == ph.DASH and float(c.power) < 0  # v15: negative power = back dash
    c2 = jax.jit(lambda w: sk.go_to(ctx_of(lay, w), 0, jnp.array([17.0, 0.0]), 0.25, 100.0))(w)
    assert int(c2.kind) == ph.TURN


# ------------------------------------------------------------------------------------ intercept


def test_intercept_meets_rolling_ball():
    lay = layout(1, 1)
    # ball rolling across the player's front at 1.4 m/cycle
    w = world(lay, [[25.0, 6.0], [52.5, 0.0]], [15.0, -4.0], ball_vel=[1.4, 0.2], body=[-1.0, 0.0])
    f = stepper(lay, lambda c: sk.intercept(c, 0))
    got = None
    for t in range(30):
        d = float(jnp.linalg.norm(w.ball_pos - w.pos[0]))
        if d <= 1.03:
            got = t
            break
        w, _ = f(w)
    assert got is not None and got <= 15


def test_reach_table_orders_players():
    lay = layout(2, 2)
    # ball at rest; offense 7 next to it, offense 11 far; defenders farther still
    w = world(lay, [[10.0, 0.0], [20.5, 0.5], [40.0, 5.0], [52.5, 0.0]], [21.0, 0.0])
    c = jax.jit(lambda w: ctx_of(lay, w))(w)
    r = np.asarray(c.reach)
    assert r[1] == 0 and r[0] > r[1] and r[2] > r[0] and r[3] > r[1]
    self_min, mate_min, opp_min = jax.jit(lambda w: sk.team_reach(ctx_of(lay, w), 0))(w)
    assert int(self_min) == r[0] and int(mate_min) == 0 and int(opp_min) == min(r[2], r[3])


def test_librcsc_intercept_model_is_cautious_about_self_and_generous_about_others():
    """EnvConfig.intercept_model = 'librcsc': a ball rolling away just ahead of a chasing player
    (closing speed small, so the control-area margin costs whole cycles; here 5 cycles instead of
    4, the threshold of MOVE's near-goal tackle): the player's estimate of
    itself needs more cycles than the uniform 1.03 m model says and more than its teammate's
    estimate of it (the whole 1.085 m kickable area); the default keeps one estimate."""
    uni = layout(2, 1)
    lib = make_layout(EnvConfig(offense_agents=0, offense_npcs=2, defense_agents=0, defense_npcs=1, intercept_model="librcsc"))
    pos = [[10.0, 0.0], [-20.0, 10.0], [52.5, 0.0]]
    w = world(uni, pos, [11.5, 0.0], ball_vel=(1.0, 0.0), body=[0.0, 0.0, np.pi], vel=[[0.5, 0.0], [0.0, 0.0], [0.0, 0.0]])
    cu = jax.jit(lambda w: ctx_of(uni, w))(w)
    cl = jax.jit(lambda w: ctx_of(lib, w))(w)
    np.testing.assert_array_equal(np.asarray(cu.reach), np.asarray(cu.reach_other))
    self_u, self_l, other_l = int(cu.reach[0]), int(cl.reach[0]), int(cl.reach_other[0])
    assert 1 <= other_l <= self_u < self_l < sk.K_REACH, (other_l, self_u, self_l)
    # i's team_reach reads its own cautious estimate and its teammate's generous one
    s, m, _ = jax.jit(lambda w: sk.team_reach(ctx_of(lib, w), 1))(w)
    assert int(m) == other_l and int(s) == int(cl.reach[1])
    with pytest.raises(ValueError, match="intercept_model = 'agent2d' is not allowed; choose one of 'uniform', 'librcsc'"):
        EnvConfig(intercept_model="agent2d")


# ------------------------------------------------------------------------------------ smart_kick


@pytest.mark.parametrize("ball_vel", [(0.0, 0.0), (0.3, -0.4)])
def test_smart_kick_one_kick_velocity(ball_vel):
    lay = layout(1, 1)
    w = world(lay, [[20.0, 0.0], [52.5, 0.0]], [20.5, 0.1], ball_vel=ball_vel, body=[0.0, 0.0])
    target = jnp.array([40.0, 8.0])
    f = stepper(lay, lambda c: sk.smart_kick(c, 0, target, 2.0, 1.98, 3))
    w2, cmd = f(w)
    assert int(cmd.kind) == ph.KICK and bool(cmd.ok)
    v_pre = np.asarray(w2.ball_vel) / PP.ball_decay
    want = 2.0 * (np.asarray(target) - np.asarray(w.ball_pos)) / np.linalg.norm(np.asarray(target) - np.asarray(w.ball_pos))
    np.testing.assert_allclose(v_pre, want, atol=1e-3)


def test_smart_kick_two_kicks_reach_high_speed():
    lay = layout(1, 1)
    # ball behind-left: one kick cannot give 2.8 m/cycle, two can
    w = world(lay, [[20.0, 0.0], [52.5, 0.0]], [19.6, -0.7], body=[0.0, 0.0])
    target = jnp.array([45.0, 0.0])
    kick1, two1 = jax.jit(lambda w: sk.smart_kick_info(ctx_of(lay, w), 0, target, 2.8, 0.99 * 2.8, 3))(w)
    assert bool(kick1.ok) and bool(two1)
    f = stepper(lay, lambda c: sk.smart_kick(c, 0, target, 2.8, 0.99 * 2.8, 3))
    w, _ = f(w)
    assert float(jnp.linalg.norm(w.ball_pos - w.pos[0])) <= 1.03  # still kickable after kick 1
    w, cmd2 = f(w)
    speed = float(jnp.linalg.norm(w.ball_vel)) / PP.ball_decay
    assert bool(cmd2.ok) and speed >= 0.99 * 2.8 - 1e-3
    d = np.asarray(w.ball_vel) / np.linalg.norm(np.asarray(w.ball_vel))
    to_t = np.asarray(target - w.ball_pos)
    assert np.dot(d, to_t / np.linalg.norm(to_t)) > 0.999


def test_smart_kick_not_kickable_sends_nothing():
    lay = layout(1, 1)
    w = world(lay, [[20.0, 0.0], [52.5, 0.0]], [22.0, 0.0])
    c = jax.jit(lambda w: sk.smart_kick(ctx_of(lay, w), 0, jnp.array([40.0, 0.0]), 2.0, 1.9, 3))(w)
    assert int(c.kind) == ph.NONE and not bool(c.ok)


# ------------------------------------------------------------------------------------ shooting


def test_shot_plan_empty_goal_and_wall():
    lay1 = layout(1, 0)
    w = world(lay1, [[38.0, 3.0]], [38.6, 3.0], body=[0.0])
    plan = jax.jit(lambda w: sk.shot_plan(ctx_of(lay1, w), 0, 1))(w)
    assert bool(plan.found) and abs(float(plan.target[1])) <= 7.01 and float(plan.target[0]) == 52.5
    assert 1.5 <= float(plan.speed) <= 3.0
    # a wall of seven defenders on the goal line in front of the goal: no safe course
    lay7 = layout(1, 7)
    ys = np.linspace(-6.0, 6.0, 7)
    pos = [[38.0, 3.0]] + [[51.5, y] for y in ys]
    w7 = world(lay7, pos, [38.6, 3.0], body=[0.0] * 8)
    plan7 = jax.jit(lambda w: sk.shot_plan(ctx_of(lay7, w), 0, 1))(w7)
    assert not bool(plan7.found)
    # SHOOT still kicks (fallback: full speed into the largest opening)
    c = jax.jit(lambda w: sk.shoot(ctx_of(lay7, w), 0))(w7)
    assert int(c.kind) == ph.KICK


def test_shot_avoids_goalie_side():
    lay = layout(1, 1)
    w = world(lay, [[36.0, 0.0], [50.0, 4.0]], [36.6, 0.0], body=[0.0, 0.0])
    plan = jax.jit(lambda w: sk.shot_plan(ctx_of(lay, w), 0, 1))(w)
    assert bool(plan.found) and float(plan.target[1]) < 0  # away from the goalie at y = +4


# ------------------------------------------------------------------------------------ passing


def test_pass_evaluation_and_pass_to():
    lay = layout(2, 1)  # slots: 0 = unum 7, 1 = unum 11, 2 = goalie
    pos = [[20.0, 0.0], [30.0, 8.0], [52.5, 0.0]]
    w = world(lay, pos, [20.6, 0.0], body=[0.0, 0.0, 3.14])
    ps = jax.jit(lambda w: sk.pass_candidates(ctx_of(lay, w), 0, 1))(w)
    r = list(np.asarray(ps.receiver)).index(1)
    assert bool(ps.valid[r, 0])  # direct pass to the free teammate is safe
    assert not np.any(np.asarray(ps.valid)[list(np.asarray(ps.receiver)).index(0)])  # never to itself
    f = stepper(lay, lambda c: sk.pass_to(c, 0, 1))
    w2, cmd = f(w)
    assert int(cmd.kind) == ph.KICK and bool(cmd.ok)
    v = np.asarray(w2.ball_vel)
    to_mate = np.asarray(w.pos[1] - w.ball_pos)
    cosang = v @ to_mate / np.linalg.norm(v) / np.linalg.norm(to_mate)
    assert cosang > 0.9
    # an opponent right in the lane makes the direct pass unsafe
    lay2 = layout(2, 2)
    pos2 = [[20.0, 0.0], [30.0, 8.0], [25.0, 4.0], [52.5, 0.0]]
    w3 = world(lay2, pos2, [20.6, 0.0], body=[0.0, 0.0, 3.14, 3.14])
    ps2 = jax.jit(lambda w: sk.pass_candidates(ctx_of(lay2, w), 0, 1))(w3)
    r2 = list(np.asarray(ps2.receiver)).index(1)
    assert not bool(ps2.valid[r2, 0])
    # PASS to an opponent / to itself fails without a command
    bad = jax.jit(lambda w: sk.pass_to(ctx_of(lay2, w), 0, 2))(w3)
    assert not bool(bad.ok) and int(bad.kind) == ph.NONE


# ------------------------------------------------------------------------------------ goalie


def test_goalie_catches_rolling_ball():
    lay = layout(1, 1)
    w = world(lay, [[30.0, 10.0], [50.0, 0.5]], [40.0, 0.0], ball_vel=[1.3, 0.05], body=[0.0, 1.57])
    f = stepper(lay, with_slot(lambda c: sk.goalie(c, 1), 1))
    caught = False
    for _ in range(20):
        w, cmd = f(w)
        if bool(w.caught[1]) or float(jnp.linalg.norm(w.ball_pos - w.pos[1])) < 1.085:
            caught = True
            break
    assert caught


def test_goalie_tackles_a_held_ball_out_of_catch_reach_and_catches_within_it():
    """HFO's Bhv_GoalieChaseBall starts with agent2d's Bhv_BasicTackle(0.8): the attacker holds
    the ball 5 m in front of the goal, 1.4 m from the goalie facing it (tackle success 0.88, the
    catch reach 1.25 m): tackle, in a direction away from the goal; at 1.2 m: catch."""
    lay = layout(1, 1)
    cmd_of = jax.jit(lambda w: sk.goalie(ctx_of(lay, w), 1))
    w = world(lay, [[47.0, 0.0], [49.0, 0.0]], [47.6, 0.0], body=[0.0, np.pi])
    c = cmd_of(w)
    assert int(c.kind) == ph.TACKLE, int(c.kind)
    assert abs(float(c.angle)) <= 90.0  # relative to the body, which faces away from the goal
    w = world(lay, [[47.0, 0.0], [48.8, 0.0]], [47.6, 0.0], body=[0.0, np.pi])
    assert int(cmd_of(w).kind) == ph.CATCH


def test_goalie_positions_between_ball_and_goal():
    lay = layout(1, 1)
    w = world(lay, [[20.0, -20.0], [52.5, 0.0]], [21.0, -20.0], body=[0.0, 3.0])
    tgt = jax.jit(lambda w: sk.goalie_position(ctx_of(lay, w), 1))(w)
    # own frame of the defense: x' = -49.8, y' on the ball side (world y < 0 -> own y' > 0)
    assert abs(float(tgt[0]) + 49.8) < 1e-4 and 0 < float(tgt[1]) <= 6.51


# ------------------------------------------------------------------------------------ MOVE / formation


def test_move_returns_home():
    lay = layout(2, 2)
    pos = [[5.0, 25.0], [30.0, 0.0], [45.0, 10.0], [52.5, 0.0]]
    w = world(lay, pos, [30.5, 0.0], body=[0.0, 0.0, 3.14, 3.14])
    home = np.asarray(jax.jit(lambda w: sk.formation_home(ctx_of(lay, w), 0))(w))
    f = stepper(lay, lambda c: sk.move(c, 0))
    # agent2d's normal dash power here: 1.7 x stamina_inc, then 1.1 x once the teammate with the
    # ball is within 20 m (Strategy::get_normal_dash_power), so the run home takes about 65 cycles
    for _ in range(90):
        w, cmd = f(w)
    thr = max(1.0, 0.1 * float(jnp.linalg.norm(w.ball_pos - w.pos[0])))
    assert np.linalg.norm(np.asarray(w.pos[0]) - home) <= thr + 0.5


def test_defense_formation_is_in_own_half_of_hfo_area():
    lay = layout(1, 3)
    w = world(lay, [[20.0, 0.0], [52.5, 0.0], [45.0, 5.0], [45.0, -5.0]], [20.5, 0.0])
    homes = jax.jit(lambda w: jax.vmap(lambda i: sk.formation_home(ctx_of(lay, w), i))(jnp.arange(4)))(w)
    h = np.asarray(homes)
    assert np.all(h[2:, 0] > 20.5) and np.all(h[:, 0] <= 52.5)  # defenders between ball and goal
    assert h[2, 1] * h[3, 1] < 0  # unums 2 and 3 on opposite sides


# ------------------------------------------------------------------------------------ success flags (spec 4.5)


def test_success_flags():
    lay = layout(2, 2)
    pos = [[20.0, 0.0], [30.0, 8.0], [45.0, 3.0], [52.5, 0.0]]
    w = world(lay, pos, [20.6, 0.0], body=[0.0, 0.0, 3.14, 3.14])
    far = world(lay, pos, [35.0, -10.0], body=[0.0, 0.0, 3.14, 3.14])

    @jax.jit
    def flags(w):
        c = ctx_of(lay, w)
        out = {
            "noop": sk.noop(c, 0),
            "reorient": sk.reorient(c, 0),
            "go_to_ball": sk.go_to_ball(c, 0),
            "shoot": sk.shoot(c, 0),
            "dribble": sk.dribble_agent(c, 0, jnp.zeros((sk.INTENT_WIDTH,)))[0],
            "catch_field": sk.catch(c, 3),
            "catch_goalie": sk.catch(c, 2),
            "mark_bad": sk.mark_player(c, 2, 3),
            "kick_to": sk.kick_to(c, 0, jnp.array([40.0, 0.0]), 2.0),
            "move_to_here": sk.move_to(c, 1, jnp.array([30.0, 8.0])),
            "move_to_far": sk.move_to(c, 1, jnp.array([40.0, 8.0])),
        }
        return {k: (v.kind, v.ok) for k, v in out.items()}

    f = {k: (int(a), bool(b)) for k, (a, b) in flags(w).items()}
    g = {k: (int(a), bool(b)) for k, (a, b) in flags(far).items()}
    assert f["noop"] == (ph.NONE, False) and f["reorient"] == (ph.NONE, False)
    assert f["go_to_ball"][1] and g["go_to_ball"][1]  # 0.6 m away: more than go_to's 0.25 m
    at = world(lay, pos, [20.2, 0.0], body=[0.0, 0.0, 3.14, 3.14])
    assert not bool(jax.jit(lambda w: sk.go_to_ball(ctx_of(lay, w), 0).ok)(at))  # nothing to do
    # 32 m out, no safe course: the fallback wants 3.0 m/cycle, which three kicks through the kick
    # table reach from a ball at rest 0.6 m ahead (spec 4.1) -> the first kick, a success
    assert f["shoot"] == (ph.KICK, True) and g["shoot"] == (ph.NONE, False)
    lay1 = layout(1, 0)
    near = world(lay1, [[40.0, 0.0]], [40.6, 0.0], body=[0.0])
    c = jax.jit(lambda w: sk.shoot(ctx_of(lay1, w), 0))(near)
    assert int(c.kind) == ph.KICK and bool(c.ok)  # empty goal: a safe course within one kick
    assert f["dribble"][1] and not g["dribble"][1]
    assert f["catch_goalie"] == (ph.CATCH, True) and not f["catch_field"][1]
    assert f["kick_to"] == (ph.KICK, True) and not g["kick_to"][1]
    assert not f["move_to_here"][1] and f["move_to_far"][1]
    assert f["mark_bad"] == (ph.NONE, False)  # slot 3 is a teammate, not an opponent


def test_move_flag_false_at_home_facing_ball():
    lay = layout(2, 2)
    pos = [[20.0, 0.0], [30.0, 8.0], [45.0, 3.0], [52.5, 0.0]]
    w = world(lay, pos, [20.6, 0.0], body=[0.0, 0.0, 3.14, 3.14])
    home = jax.jit(lambda w: sk.formation_home(ctx_of(lay, w), 1))(w)
    ball_dir = float(jnp.arctan2(w.ball_pos[1] - home[1], w.ball_pos[0] - home[0]))
    w2 = ph.place(w, jnp.asarray(np.array(pos, np.float32)).at[1].set(home), ball_pos=w.ball_pos, body=jnp.array([0.0, ball_dir, 3.14, 3.14]))
    c = jax.jit(lambda w: sk.move(ctx_of(lay, w), 1))(w2)
    assert not bool(c.ok)  # teammate 7 has the ball, 11 stands at home facing it


def test_behaviours_vmap_over_players():
    lay = layout(2, 2)
    pos = [[20.0, 0.0], [30.0, 8.0], [45.0, 3.0], [52.5, 0.0]]
    w = world(lay, pos, [25.0, 3.0], body=[0.0, 0.0, 3.14, 3.14])
    out = jax.jit(lambda w: jax.vmap(lambda i: sk.move(ctx_of(lay, w), i))(jnp.arange(4)))(w)
    assert out.kind.shape == (4,)
    out2 = jax.jit(lambda w: jax.vmap(lambda i: sk.reduce_angle_to_goal(ctx_of(lay, w), i))(jnp.arange(2, 4)))(w)
    assert out2.kind.shape == (2,)


def test_smart_kick_three_kicks_pull_the_ball_back_first():
    """Spec 4.1: from a ball at rest in front of the body, a 3.0 m/cycle shot needs three kicks
    through the kick table, the first pulling the ball back (away from the target)."""
    lay = layout(1, 1)
    w = world(lay, [[20.0, 0.0], [52.5, 0.0]], [20.6, 0.0], body=[0.0, 0.0])
    target = jnp.array([50.0, 0.0])
    plan = lambda w: sk.smart_kick_info(ctx_of(lay, w), 0, target, 3.0, 0.99 * 3.0, 3)
    kick1, multi = jax.jit(plan)(w)
    assert bool(kick1.ok) and bool(multi)
    one_kick, _ = jax.jit(lambda w: sk.smart_kick_info(ctx_of(lay, w), 0, target, 3.0, 0.99 * 3.0, 1))(w)
    assert not bool(one_kick.ok)  # one kick cannot reach 3.0 from rest
    f = stepper(lay, lambda c: sk.smart_kick(c, 0, target, 3.0, 0.99 * 3.0, 3))
    w1, _ = f(w)
    assert float(w1.ball_pos[0]) < float(w.ball_pos[0]) - 0.3, "the first kick should pull the ball back, away from the target"
    # re-planned every cycle (as HFO's SHOOT does), the ball leaves at the wanted speed within 4 kicks
    speeds = []
    for _ in range(3):
        w1, cmd = f(w1)
        speeds.append(float(jnp.linalg.norm(w1.ball_vel)) / PP.ball_decay)
        assert bool(cmd.ok)
    assert max(speeds) >= 0.99 * 3.0 - 1e-3, speeds
