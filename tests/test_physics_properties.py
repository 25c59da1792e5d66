"""Property tests (hypothesis) for physics.step invariants, plus jit / vmap / validation checks."""

import chex
import jax
import jax.numpy as jnp
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from jaxsoccer import physics as ph

P = 5
PARAMS = ph.PhysicsParams()


@jax.jit
def _step_batch(worlds, cmds, keys):
    return jax.vmap(lambda w, c, k: ph.step(w, c, PARAMS, k))(worlds, cmds, keys)


@jax.jit
def _step_batch_nokey(worlds, cmds):
    return jax.vmap(lambda w, c: ph.step(w, c, PARAMS))(worlds, cmds)


def _random_worlds(seed, B):
    """Valid worlds: players and ball on/near the pitch (some near the posts), stored speeds below
    decay * max speed, random stamina, some players frozen or disabled, one goalie."""
    r = np.random.default_rng(seed)
    w = jax.vmap(lambda _: ph.new_world(P, goalie=np.array([True] + [False] * (P - 1)), side=np.array([-1, 1, 1, -1, 1])))(jnp.arange(B))
    near_post = r.random(B) < 0.3
    centre = np.where(near_post[:, None], np.array([52.44, 7.07]) * r.choice([-1, 1], (B, 2)), 0.0)
    spread = np.where(near_post[:, None, None], 1.5, 50.0)
    pos = centre[:, None, :] + spread * (r.random((B, P, 2)) * 2 - 1)
    ball = centre + np.where(near_post[:, None], 1.5, 50.0) * (r.random((B, 2)) * 2 - 1)
    # some players close to the ball so kicks, tackles and catches happen
    close = r.random((B, P)) < 0.5
    pos = np.where(close[..., None], ball[:, None, :] + r.normal(0, 0.8, (B, P, 2)), pos)
    ang = r.uniform(-np.pi, np.pi, (B, P))
    spd = r.random((B, P)) * 1.05 * 0.4
    vel = np.stack([spd * np.cos(ang), spd * np.sin(ang)], -1)
    bang = r.uniform(-np.pi, np.pi, B)
    bspd = r.random(B) * 3.0 * 0.94
    bvel = np.stack([bspd * np.cos(bang), bspd * np.sin(bang)], -1)
    return w.replace(
        pos=jnp.asarray(pos, jnp.float32),
        vel=jnp.asarray(vel, jnp.float32),
        body=jnp.asarray(r.uniform(-np.pi, np.pi, (B, P)), jnp.float32),
        ball_pos=jnp.asarray(ball, jnp.float32),
        ball_vel=jnp.asarray(bvel, jnp.float32),
        stamina=jnp.asarray(r.uniform(0, 8000, (B, P)), jnp.float32),
        effort=jnp.asarray(r.uniform(0.6, 1.0, (B, P)), jnp.float32),
        recovery=jnp.asarray(r.uniform(0.5, 1.0, (B, P)), jnp.float32),
        tackle_cycles=jnp.asarray(r.integers(0, 3, (B, P)) * (r.random((B, P)) < 0.2), jnp.int32),
        catch_ban=jnp.asarray(r.integers(0, 5, (B, P)) * (r.random((B, P)) < 0.2), jnp.int32),
        enabled=jnp.asarray(r.random((B, P)) < 0.9),
    )


def _random_commands(seed, B):
    r = np.random.default_rng(seed + 1)
    return ph.Commands(
        kind=jnp.asarray(r.integers(0, 6, (B, P)), jnp.int32),
        power=jnp.asarray(r.uniform(-150, 150, (B, P)), jnp.float32),  # out-of-range on purpose: clipped
        angle=jnp.asarray(r.uniform(-400, 400, (B, P)), jnp.float32),
        foul=jnp.asarray(r.random((B, P)) < 0.2),
        tackle_outcome=jnp.full((B, P), -1, jnp.int32),
        catch_outcome=jnp.full((B, P), -1, jnp.int32),
        catch_collision=jnp.full((B, P), -1, jnp.int32),
    )


def _check(w):
    pv = np.linalg.norm(np.asarray(w.vel), axis=-1)
    bv = np.linalg.norm(np.asarray(w.ball_vel), axis=-1)
    en = np.asarray(w.enabled)
    # stored speeds: at most max_speed * decay * (1 + rand) (noise is added after the clamp)
    assert np.all(pv[en] <= 1.05 * 0.4 * (1 + 0.1) + 1e-5), pv.max()
    assert np.all(pv[en] <= 1.05)
    assert np.all(bv <= 3.0 * 0.94 * (1 + 0.05) + 1e-5) and np.all(bv <= 3.0), bv.max()
    st_ = np.asarray(w.stamina)
    assert np.all((st_ >= 0) & (st_ <= 8000.0))
    for leaf in jax.tree.leaves(w):
        a = np.asarray(leaf)
        if a.dtype.kind == "f":
            assert np.all(np.isfinite(a))
    assert np.all(np.asarray(w.tackle_cycles) >= 0) and np.all(np.asarray(w.catch_ban) >= 0)
    assert np.all(np.abs(np.asarray(w.body)) <= np.pi + 1e-6)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**31 - 1), noisy=st.booleans(), steps=st.integers(1, 4))
def test_invariants_random_worlds_and_commands(seed, noisy, steps):
    B = 64
    w = _random_worlds(seed, B)
    for s in range(steps):
        c = _random_commands(seed + 7 * s, B)
        if noisy:
            w = _step_batch(w, c, jax.random.split(jax.random.PRNGKey(seed + s), B))
        else:
            w = _step_batch_nokey(w, c)
        _check(w)


def test_disabled_slots_change_nothing():
    """A world with extra disabled slots evolves exactly like the same world without them."""
    w = _random_worlds(3, 16)
    c = _random_commands(3, 16)
    en = jnp.ones((16, P), bool).at[:, 3:].set(False)
    w = w.replace(enabled=en)
    small = jax.tree.map(lambda x: x[:, :3] if x.ndim >= 2 and x.shape[1] == P else x, w)
    csmall = jax.tree.map(lambda x: x[:, :3], c)
    big = _step_batch_nokey(w, c)
    sm = jax.jit(jax.vmap(lambda a, b: ph.step(a, b, PARAMS)))(small, csmall)
    np.testing.assert_array_equal(np.asarray(big.ball_pos), np.asarray(sm.ball_pos))
    np.testing.assert_array_equal(np.asarray(big.pos[:, :3]), np.asarray(sm.pos))
    np.testing.assert_array_equal(np.asarray(big.pos[:, 3:]), np.asarray(w.pos[:, 3:]))


def test_deterministic_without_key_and_reproducible_with_key():
    w = _random_worlds(11, 32)
    c = _random_commands(11, 32)
    a, b = _step_batch_nokey(w, c), _step_batch_nokey(w, c)
    chex.assert_trees_all_equal(a, b)
    k = jax.random.split(jax.random.PRNGKey(0), 32)
    chex.assert_trees_all_equal(_step_batch(w, c, k), _step_batch(w, c, k))
    other = _step_batch(w, c, jax.random.split(jax.random.PRNGKey(1), 32))
    assert not np.allclose(np.asarray(other.ball_pos), np.asarray(_step_batch(w, c, k).ball_pos))


def test_jit_traces_once():
    @jax.jit
    @chex.assert_max_traces(n=1)
    def f(w, c):
        return ph.step(w, c, PARAMS)

    w = ph.new_world(4)
    for i in range(5):
        c = ph.Commands.make(jnp.full((4,), ph.DASH), float(10 * i), 0.0)
        w = f(w, c)
    assert float(w.pos[0, 0]) > 0


def test_vmap_over_params():
    ps = jax.vmap(lambda d: PARAMS.replace(player_decay=d))(jnp.array([0.3, 0.4, 0.5]))
    w = ph.new_world(1)
    c = ph.Commands.make(jnp.array([ph.DASH]), 100.0, 0.0)
    out = jax.jit(jax.vmap(lambda p: ph.step(ph.step(w, c, p), c, p)))(ps)
    np.testing.assert_allclose(np.asarray(out.pos[:, 0, 0]), 0.6 + 0.6 + 0.6 * np.array([0.3, 0.4, 0.5]), rtol=1e-5)


@pytest.mark.parametrize(
    "field,value",
    [
        ("player_decay", -0.1),
        ("ball_decay", 1.5),
        ("player_size", 0.0),
        ("ball_speed_max", 0.0),
        ("kickable_margin", -1.0),
        ("catch_probability", 2.0),
        ("dash_angle_step", -45.0),
    ],
)
def test_params_validation_names_field_and_range(field, value):
    with pytest.raises(ValueError) as e:
        ph.PhysicsParams(**{field: value})
    assert field in str(e.value) and "allowed" in str(e.value) and str(value) in str(e.value)


def test_params_cross_validation():
    with pytest.raises(ValueError, match="min_dash_power"):
        ph.PhysicsParams(min_dash_power=50.0, max_dash_power=10.0)


def test_command_shape_mismatch_is_an_error():
    with pytest.raises(ValueError, match="expected \\(3,\\)"):
        ph.step(ph.new_world(3), ph.Commands.none(2), PARAMS)


def test_post_bounce_reflects_and_keeps_speed():
    """A ball rolling straight into the (+52.44, +7.07) post bounces back, speed kept, flag set."""
    p = PARAMS.deterministic()
    w = ph.new_world(1, params=p)
    w = ph.place(w, jnp.array([[0.0, 0.0]]), ball_pos=jnp.array([51.0, 7.07]), ball_vel=jnp.array([2.0, 0.0]))
    w1 = jax.jit(lambda w: ph.step(w, ph.Commands.none(1), p))(w)
    assert bool(w1.ball_coll_post)
    # hits at x = 52.44 - 0.145 = 52.295 after 1.295 m, the remaining 0.705 m mirrored back
    np.testing.assert_allclose(np.asarray(w1.ball_pos), [52.295 - 0.705, 7.07], atol=1e-5)
    np.testing.assert_allclose(np.asarray(w1.ball_vel), [-2.0 * 0.94, 0.0], atol=1e-5)


def test_early_exit_collision_loop_equals_fixed_loop():
    """The fast (early-exit) and the differentiable (fixed-count) collision loops agree: same events,
    same states up to float32 rounding (XLA fuses the two loop forms differently: <= a few ulps)."""
    w = _random_worlds(5, 256)
    c = _random_commands(5, 256)
    keys = jax.random.split(jax.random.PRNGKey(2), 256)
    fast = jax.jit(jax.vmap(lambda w, c, k: ph.step(w, c, PARAMS, k)))(w, c, keys)
    fixed = jax.jit(jax.vmap(lambda w, c, k: ph.step(w, c, PARAMS, k, differentiable=True)))(w, c, keys)
    assert int(jnp.sum(fast.coll_ball | fast.coll_player)) > 10  # collisions did happen
    for a, b in zip(jax.tree.leaves(fast), jax.tree.leaves(fixed)):
        if a.dtype.kind == "f":
            np.testing.assert_allclose(np.asarray(a), np.asarray(b), atol=1e-5, rtol=0)
        else:
            np.testing.assert_array_equal(np.asarray(a), np.asarray(b))
