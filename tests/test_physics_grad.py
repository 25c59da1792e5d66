"""Gradients through physics.step (and a lax.scan of steps) against central finite differences.

Finite differences need float64 to be meaningful, so the comparisons run under x64. Test points
sit away from the kinks (kick power 80, not 100 where the 2.7 clamp binds; dash direction with the
continuous setting dash_angle_step = 0). A float32 check asserts that no gradient is NaN, even at
zero velocity and exact overlap.
"""

import jax
import jax.numpy as jnp
import numpy as np

from jaxsoccer import physics as ph
from jaxsoccer.conformance.precision import x64


def _fd(f, x, h):
    x = np.asarray(x, np.float64)
    g = np.zeros_like(x)
    for i in range(x.size):
        e = np.zeros_like(x)
        e.flat[i] = h
        g.flat[i] = (f(x + e) - f(x - e)) / (2 * h)
    return g


def _rel_err(a, b):
    return np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-12)


def _kick_then_roll(params):
    def f(pw_dir):
        w = ph.new_world(1, params=params)
        w = ph.place(w, jnp.zeros((1, 2)), ball_pos=jnp.array([0.5, 0.1]))
        c0 = ph.Commands.make(jnp.array([ph.KICK]), pw_dir[0:1], pw_dir[1:2])
        w = ph.step(w, c0, params, differentiable=True)
        cs = ph.Commands.make(jnp.zeros((9, 1), jnp.int32))
        w, _ = ph.rollout(w, cs, params, differentiable=True)
        return w.ball_pos

    return f


def test_grad_ball_after_kick_wrt_power_and_direction():
    with x64():
        p = ph.PhysicsParams().deterministic()
        f = jax.jit(_kick_then_roll(p))
        x0 = np.array([80.0, 20.0])
        jac = jax.jit(jax.jacrev(f))(jnp.asarray(x0))
        for comp in (0, 1):
            g = np.asarray(jac[comp])
            fd = _fd(lambda x: float(f(jnp.asarray(x))[comp]), x0, 1e-4)
            assert np.all(np.abs(fd) > 1e-6)  # a non-trivial gradient, so the test can fail
            assert _rel_err(g, fd) < 1e-3, (comp, g, fd)


def _dashes(params):
    def f(x):  # x = (power, direction)
        w = ph.new_world(1, params=params)
        w = ph.place(w, jnp.array([[10.0, 5.0]]), ball_pos=jnp.array([-30.0, -30.0]))
        w = w.replace(body=jnp.array([0.3]))
        cs = ph.Commands.make(jnp.full((10, 1), ph.DASH), x[0], x[1])
        w, _ = ph.rollout(w, cs, params, differentiable=True)
        return w.pos[0]

    return f


def test_grad_player_after_dashes_wrt_power_and_direction():
    with x64():
        p = ph.PhysicsParams(dash_angle_step=0.0).deterministic()
        f = jax.jit(_dashes(p))
        x0 = np.array([70.0, 30.0])
        jac = jax.jit(jax.jacrev(f))(jnp.asarray(x0))
        for comp in (0, 1):
            g = np.asarray(jac[comp])
            fd = _fd(lambda x: float(f(jnp.asarray(x))[comp]), x0, 1e-4)
            assert np.all(np.abs(fd) > 1e-6)
            assert _rel_err(g, fd) < 1e-3, (comp, g, fd)
        # with the v15 45-degree quantisation the direction gradient is exactly zero (documented)
        q = _dashes(ph.PhysicsParams().deterministic())
        gq = np.asarray(jax.jit(jax.grad(lambda x: q(x)[1]))(jnp.asarray(x0)))
        assert gq[1] == 0.0 and gq[0] != 0.0


def test_grad_free_roll_wrt_initial_ball_velocity():
    with x64():
        p = ph.PhysicsParams().deterministic()

        def f(v):
            w = ph.new_world(1, params=p)
            w = ph.place(w, jnp.array([[-40.0, 30.0]]), ball_pos=jnp.array([0.0, 0.0]), ball_vel=v)
            cs = ph.Commands.make(jnp.zeros((15, 1), jnp.int32))
            w, _ = ph.rollout(w, cs, p, differentiable=True)
            return w.ball_pos

        f = jax.jit(f)
        v0 = np.array([1.7, -0.6])
        J = np.asarray(jax.jit(jax.jacfwd(f))(jnp.asarray(v0)))
        Jr = np.asarray(jax.jit(jax.jacrev(f))(jnp.asarray(v0)))
        fd = np.stack([_fd(lambda v: float(f(jnp.asarray(v))[i]), v0, 1e-5) for i in range(2)])
        assert _rel_err(Jr, fd) < 1e-3 and _rel_err(J, fd) < 1e-3
        # analytically: d pos / d v0 = sum_{k<15} 0.94^k on the diagonal
        expected = (1 - 0.94**15) / 0.06
        np.testing.assert_allclose(np.diag(Jr), expected, rtol=1e-9)


def test_no_nan_gradients_at_rest_and_overlap():
    """float32: gradients at zero velocity, exact player/ball overlap and coincident players."""
    p = ph.PhysicsParams().deterministic()

    def f(x):
        w = ph.new_world(3, params=p)
        pos = jnp.stack([x[:2], x[:2], jnp.array([5.0, 5.0])])  # players 0 and 1 coincide
        w = ph.place(w, pos, ball_pos=x[:2])  # the ball sits exactly on them
        c = ph.Commands.make(jnp.array([ph.DASH, ph.TURN, ph.KICK]), jnp.array([x[2], 0.0, x[2]]), jnp.array([0.0, x[3], 10.0]))
        for _ in range(3):
            w = ph.step(w, c, p, differentiable=True)
        return jnp.sum(w.pos) + jnp.sum(w.ball_pos) + jnp.sum(w.vel) + jnp.sum(w.body)

    g = jax.jit(jax.grad(f))(jnp.array([10.0, -3.0, 50.0, 30.0], jnp.float32))
    assert np.all(np.isfinite(np.asarray(g)))

    # and with the noise model on
    def fk(x):
        w = ph.new_world(2, params=ph.PhysicsParams())
        w = ph.place(w, jnp.stack([x[:2], x[:2] + 0.3]), ball_pos=x[:2] + 0.1)
        c = ph.Commands.make(jnp.array([ph.DASH, ph.KICK]), jnp.array([x[2], x[2]]), 0.0)
        return jnp.sum(ph.step(w, c, ph.PhysicsParams(), jax.random.PRNGKey(3), differentiable=True).pos)

    gk = jax.jit(jax.grad(fk))(jnp.array([1.0, 2.0, 40.0], jnp.float32))
    assert np.all(np.isfinite(np.asarray(gk)))
