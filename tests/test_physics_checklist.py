"""The 15-item conformance checklist of shared/spec/physics.md section 15, one assertion per number.

All cases: type-0 players, noise off (no key), full stamina, body angle 0, unless stated.
Runs in float32 by default and in float64 under JAX_ENABLE_X64=1 (tolerances adapt).
"""

import math

import jax
import jax.numpy as jnp
import numpy as np

from jaxsoccer import physics as ph
from jaxsoccer.game.referee import goal_crossed

X64 = jax.config.jax_enable_x64
TOL = 1e-9 if X64 else 2e-5  # metres / m per cycle
STEP = jax.jit(lambda w, c, p: ph.step(w, c, p))


def world(n, pos=None, body=None, ball=(20.0, 20.0), ball_vel=(0.0, 0.0), **kw):
    w = ph.new_world(n, **kw)
    if pos is not None:
        w = ph.place(w, jnp.asarray(pos, w.pos.dtype))
    if body is not None:
        w = w.replace(body=jnp.asarray(np.radians(body), w.body.dtype))
    return ph.place(w, ball_pos=jnp.asarray(ball, w.pos.dtype), ball_vel=jnp.asarray(ball_vel, w.pos.dtype))


def cmd(kind, power=0.0, angle=0.0, **kw):
    return ph.Commands.make(np.atleast_1d(kind), np.atleast_1d(power), np.atleast_1d(angle), **kw)


P15 = ph.PhysicsParams()
P19 = ph.PhysicsParams.v19()


def close(a, b, tol=TOL):
    np.testing.assert_allclose(np.asarray(a, np.float64), np.asarray(b, np.float64), atol=tol, rtol=0)


def test_01_dash_from_rest():
    w = STEP(world(1, [[0.0, 0.0]]), cmd(ph.DASH, 100.0), P15)
    close(w.pos[0], [0.6, 0.0])
    close(w.vel[0], [0.24, 0.0])
    close(w.stamina[0], 7945.0, 1e-3)
    close(w.capacity[0], 130555.0, 1e-2)
    close(w.effort[0], 1.0)


def test_02_second_dash():
    w = STEP(world(1, [[0.0, 0.0]]), cmd(ph.DASH, 100.0), P15)
    w = STEP(w, cmd(ph.DASH, 100.0), P15)
    close(w.pos[0, 0], 1.44)
    close(w.vel[0, 0], 0.336)
    close(w.stamina[0], 7890.0, 1e-3)


def test_03_terminal_dash_speed():
    w = world(1, [[0.0, 0.0]])
    for i in range(101):
        x0 = w.pos[0, 0]
        w = STEP(w, cmd(ph.DASH, 100.0), P15)
        if i == 19:
            close(w.pos[0, 0] - x0, 1.0, 1e-7 if X64 else 2e-5)  # pre-decay speed 1.0
            close(w.vel[0, 0], 0.4, 1e-8 if X64 else 2e-6)
    # the 101st dash from full stamina is the first to lower effort
    close(w.effort[0], 0.995, 1e-7)
    close(w.recovery[0], 0.998, 1e-7)
    close(w.vel[0, 0], 0.4, 1e-8 if X64 else 2e-6)  # speed held through the 101st dash


def test_04_side_dash():
    for p in (P15, P19):
        w = STEP(world(1, [[0.0, 0.0]]), cmd(ph.DASH, 100.0, 90.0), p)
        close(w.pos[0], [0.0, 0.24])
        close(w.vel[0], [0.0, 0.096])


def test_05_backward_dash():
    w = STEP(world(1, [[0.0, 0.0]]), cmd(ph.DASH, 100.0, 180.0), P19)
    close(w.pos[0, 0], -0.42)
    close(w.vel[0, 0], -0.168)
    close(w.stamina[0], 8000.0 - 100.0 + 45.0, 1e-3)
    w = STEP(world(1, [[0.0, 0.0]]), cmd(ph.DASH, 100.0, 180.0), P15)
    close(w.pos[0, 0], -0.36)
    w = STEP(world(1, [[0.0, 0.0]]), cmd(ph.DASH, -100.0), P15)
    close(w.pos[0, 0], -0.6)
    close(w.stamina[0], 7845.0, 1e-3)
    w = STEP(world(1, [[0.0, 0.0]]), cmd(ph.DASH, -100.0), P19)
    close(w.pos[0], [0.0, 0.0])
    close(w.stamina[0], 8000.0, 1e-3)


def test_06_dash_direction_quantisation():
    w = STEP(world(1, [[0.0, 0.0]]), cmd(ph.DASH, 100.0, 30.0), P15)
    close(w.pos[0], [0.29698, 0.29698], 1e-5)
    w = STEP(world(1, [[0.0, 0.0]]), cmd(ph.DASH, 100.0, 30.0), P19)
    close(w.pos[0], [0.41569, 0.24000], 1e-5)
    # rint is round-half-to-even: 22.5 -> 0, 67.5 -> 90
    w = STEP(world(1, [[0.0, 0.0]]), cmd(ph.DASH, 100.0, 22.5), P15)
    close(w.pos[0], [0.6, 0.0])
    w = STEP(world(1, [[0.0, 0.0]]), cmd(ph.DASH, 100.0, 67.5), P15)
    close(w.pos[0], [0.0, 0.24])


def test_07_exhausted_dash():
    w = world(1, [[0.0, 0.0]]).replace(stamina=jnp.asarray([20.0], jnp.zeros(()).dtype if X64 else jnp.float32))
    w = STEP(w, cmd(ph.DASH, 100.0), P15)
    close(w.pos[0, 0], 0.42)
    close(w.recovery[0], 0.998, 1e-7)
    close(w.effort[0], 0.995, 1e-7)
    close(w.stamina[0], 44.91, 1e-3)
    close(w.capacity[0], 130555.09, 2e-2)


def test_08_turn_with_inertia():
    w = STEP(world(1, [[0.0, 0.0]]), cmd(ph.DASH, 100.0), P15)  # speed 0.24
    w2 = STEP(w, cmd(ph.TURN, 0.0, 90.0), P15)
    close(math.degrees(float(w2.body[0])), 40.909, 1e-3)
    w3 = STEP(world(1, [[0.0, 0.0]]), cmd(ph.TURN, 0.0, 90.0), P15)
    close(math.degrees(float(w3.body[0])), 90.0, 1e-4)
    w4 = world(1, [[0.0, 0.0]]).replace(vel=jnp.asarray([[0.4, 0.0]], w.vel.dtype))
    w4 = STEP(w4, cmd(ph.TURN, 0.0, 180.0), P15)
    close(math.degrees(float(w4.body[0])), 60.0, 1e-3)


def test_09_kick_ball_in_front():
    w = STEP(world(1, [[0.0, 0.0]], ball=(0.5, 0.0)), cmd(ph.KICK, 100.0, 0.0), P15)
    close(w.ball_pos, [3.089107, 0.0], 2e-6 if X64 else 2e-5)
    close(w.ball_vel, [2.433761, 0.0], 2e-6 if X64 else 2e-5)
    assert bool(w.kicked[0])


def test_10_kick_ball_at_side():
    w = STEP(world(1, [[0.0, 0.0]], ball=(0.0, 0.5)), cmd(ph.KICK, 100.0, 0.0), P15)
    # accel 2.251607 along the body direction (+x), independent of where the ball is
    close(w.ball_pos, [2.251607, 0.5], 2e-6 if X64 else 2e-5)
    close(w.ball_vel, [2.251607 * 0.94, 0.0], 2e-6 if X64 else 2e-5)


def test_11_ball_speed_clamp_and_free_roll():
    w = world(1, [[-10.0, 0.0]], ball=(0.5, 0.0), ball_vel=(2.0, 0.0))
    w = w.replace(pos=jnp.asarray([[0.0, 0.0]], w.pos.dtype))
    # kick forward with accel 2.7: the ball touches the player's front (dist_ball = 0 -> rate 1)
    w = w.replace(ball_pos=jnp.asarray([0.385, 0.0], w.pos.dtype))
    w = STEP(w, cmd(ph.KICK, 100.0, 0.0), P15)
    close(w.ball_pos[0], 0.385 + 3.0)
    close(w.ball_vel[0], 2.82)
    # free roll from stored speed 3.0
    w = world(1, [[-30.0, 30.0]], ball=(0.0, 0.0), ball_vel=(3.0, 0.0))
    for _ in range(10):
        w = STEP(w, cmd(ph.NONE), P15)
    close(w.ball_pos[0], 23.0692, 1e-4)
    close(w.ball_vel[0], 1.61585, 1e-5)
    for _ in range(990):
        w = STEP(w, cmd(ph.NONE), P15)
    close(w.ball_pos[0], 50.0, 1e-3)


def test_12_player_ball_collision():
    w = STEP(world(1, [[0.0, 0.0]], ball=(0.8, 0.0)), cmd(ph.DASH, 100.0), P15)
    close(w.ball_pos[0], 0.8925)
    close(w.pos[0, 0], 0.5075)
    close(w.vel[0, 0], -0.024)
    close(w.ball_vel[0], 0.0)
    assert bool(w.coll_ball[0]) and not bool(w.coll_player[0])


def test_13_player_player_collision():
    w = world(2, [[0.0, 0.0], [1.0, 0.0]], body=[0.0, 180.0])
    w = STEP(w, ph.Commands.make(np.array([ph.NONE, ph.DASH]), np.array([0.0, 100.0]), 0.0), P15)
    close(w.pos[0], [-0.1, 0.0])
    close(w.pos[1], [0.5, 0.0])
    close(w.vel[0], [0.0, 0.0])
    close(w.vel[1], [0.024, 0.0])
    assert bool(w.coll_player[0]) and bool(w.coll_player[1])


def test_14_tackle_probability_and_power():
    w = world(1, [[0.0, 0.0]], ball=(1.0, 0.5))
    fail = float(ph.tackle_fail_prob(w, P15)[0])
    close(fail, 0.019721, 1e-6)
    close(1 - fail, 0.980279, 1e-6)
    wb = world(1, [[0.0, 0.0]], ball=(-0.1, 0.0))
    assert float(ph.tackle_fail_prob(wb, P15)[0]) >= 1.0  # always fails behind (tackle_back_dist 0)
    w1 = STEP(w, cmd(ph.TACKLE, 0.0, 0.0), P15)
    close(w1.ball_pos, [1.0 + 2.500762, 0.5], 2e-6 if X64 else 2e-5)
    assert bool(w1.tackled[0])
    # the next 9 cycles' body commands are ignored, the 10th is executed
    wt = w1.replace(ball_pos=jnp.asarray([30.0, 30.0], w1.pos.dtype), ball_vel=jnp.zeros(2, w1.pos.dtype))
    for i in range(9):
        x_before = float(wt.pos[0, 0])
        wt = STEP(wt, cmd(ph.DASH, 100.0), P15)
        assert abs(float(wt.pos[0, 0]) - x_before) < 1e-6, f"dash executed while frozen (cycle {i + 1})"
    x_before = float(wt.pos[0, 0])
    wt = STEP(wt, cmd(ph.DASH, 100.0), P15)
    close(float(wt.pos[0, 0]) - x_before, 0.6)
    # a tackle with the ball behind freezes as well but does not move the ball
    wbf = world(1, [[0.0, 0.0]], ball=(-1.0, 0.0))
    wb1 = STEP(wbf, cmd(ph.TACKLE, 0.0, 0.0), P15)
    close(wb1.ball_pos, [-1.0, 0.0])
    assert not bool(wb1.tackled[0])
    assert int(wb1.tackle_cycles[0]) == 9


def test_15_catch_and_goal():
    g = world(1, [[50.0, 0.0]], body=[180.0], ball=(49.0, 0.3), goalie=True, side=-1)
    g1 = STEP(g, cmd(ph.CATCH, 0.0, 0.0), P15)
    close(g1.pos[0], [49.368763, 0.189371], 1e-6 if X64 else 3e-5)
    close(math.degrees(float(g1.body[0])), 163.30, 5e-3)
    close(g1.vel[0], [0.0, 0.0])
    close(g1.ball_pos, [49.0, 0.3], 1e-6 if X64 else 3e-5)
    assert bool(g1.caught[0]) and bool(g1.coll_ball[0])  # the exact touch counts as a collision
    # catch out of reach (catch-frame x = 1.3 > 1.2): fails, and catches are refused for 4 cycles
    f = world(1, [[50.0, 0.0]], body=[180.0], ball=(48.7, 0.0), goalie=True, side=-1)
    f1 = STEP(f, cmd(ph.CATCH, 0.0, 0.0), P15)
    assert not bool(f1.caught[0])
    close(f1.pos[0], [50.0, 0.0])
    f1 = f1.replace(ball_pos=jnp.asarray([49.0, 0.3], f1.pos.dtype))
    for i in range(4):
        f1 = STEP(f1, cmd(ph.CATCH, 0.0, 0.0), P15)
        assert not bool(f1.caught[0]), f"catch accepted during the ban (cycle {i + 1})"
    f1 = STEP(f1, cmd(ph.CATCH, 0.0, 0.0), P15)
    assert bool(f1.caught[0])
    # goal line crossings
    assert bool(goal_crossed(jnp.array([52.5, 0.0]), jnp.array([53.0, 1.0])))
    assert bool(goal_crossed(jnp.array([52.0, 6.0]), jnp.array([53.0, 6.5])))
    assert not bool(goal_crossed(jnp.array([52.0, 8.0]), jnp.array([53.0, 8.5])))
