"""The planners' fast reach test (:func:`jaxsoccer.behaviours.ray_reach`, laid out for XLA's CPU
loops) against its original, straightforward layout: element for element the same arithmetic, so
the results must be identical on random inputs (players, paths, masks, goalie flags)."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxsoccer import behaviours as skills
from jaxsoccer.behaviours import COS12, PEN_HW, PEN_X, Kin, dash_dist


# the layout before the optimisation: (J, S, N, Q) with the players' axis minor
def ray_reach_reference(kin: Kin, q_valid, q_goalie, origin, u, t, n, step_mask, kick_r, catch_r, buffer, extras=(0.0,)):
    dn = kin.decay[None, :] ** n[:, None]  # (N, Q)
    fd = (1.0 - dn) / (1.0 - kin.decay)
    Dx = kin.pos[None, :, 0] + kin.vel[None, :, 0] * fd - origin[0]  # (N, Q)
    Dy = kin.pos[None, :, 1] + kin.vel[None, :, 1] * fd - origin[1]
    ux, uy = u[:, 0][:, None, None], u[:, 1][:, None, None]  # (J, 1, 1)
    a = ux * Dx[None] + uy * Dy[None]  # (J, N, Q) along-ray coordinate of the drift point
    h2 = jnp.maximum((Dx * Dx + Dy * Dy)[None] - a * a, 0.0)
    e = u[:, 0][:, None] * kin.ub[None, :, 0] + u[:, 1][:, None] * kin.ub[None, :, 1]  # (J, Q)
    f = Dx * kin.ub[None, :, 0] + Dy * kin.ub[None, :, 1]  # (N, Q)
    T = t[..., None]  # (J, S, N, 1)
    dtv = T - a[:, None]
    d2 = dtv * dtv + h2[:, None]
    dot = T * e[:, None, None, :] - f[None, None]
    dot2 = dot * dot
    fwd = dot >= 0.0
    px = origin[0] + u[:, None, None, 0] * t
    py = origin[1] + u[:, None, None, 1] * t
    pen = q_goalie & ((px >= PEN_X) & (jnp.abs(py) <= PEN_HW))[..., None]  # (J, S, N, Q)
    r_out = jnp.broadcast_to(kick_r + buffer, q_valid.shape)
    r_pen = jnp.where(q_goalie, catch_r + buffer, r_out)
    r2 = jnp.where(pen, r_pen * r_pen, r_out * r_out)
    # turn levels: 0 within max(12 deg, asin(r / d)) of the body (or its reverse with back dashes)
    c0 = (fwd | kin.back_ok) & ((dot2 >= (COS12 * COS12) * d2) | (dot2 >= d2 - r2))

    def within(cm):  # angle <= acos(cm)  <=>  dot >= |rel| cm
        c2 = cm * cm
        return jnp.where(cm >= 0.0, fwd & (dot2 >= c2 * d2), fwd | (dot2 <= c2 * d2))

    c1 = within(kin.cos_mt)
    c2 = within(kin.cos_mt2)
    live = step_mask[..., None] & q_valid
    out = []
    for x in extras:
        m = n[:, None] + x  # (N, 1)
        dd = [dash_dist(kin.acc, kin.decay, m - k) for k in (0.0, 1.0, 2.0, 3.0)]  # (N, Q)
        R2 = [jnp.where(pen, ((r_pen + x) ** 2)[None, None], ((r_out + x) ** 2)[None, None]) for x in dd]
        ok = (c0 & (d2 <= R2[0])) | (c1 & (d2 <= R2[1])) | (c2 & (d2 <= R2[2])) | (d2 <= R2[3])
        any_n = jnp.any(ok & live, 2)  # (J, S, Q)
        out.append((jnp.any(any_n & q_goalie, -1), jnp.any(any_n & ~q_goalie, -1)))
    return out


def _inputs(seed, Q=4, J=7, S=3, N=12):
    r = np.random.default_rng(seed)
    f = lambda *s: jnp.asarray(r.uniform(-1, 1, s), jnp.float32)
    kin = Kin.create(
        pos=jnp.asarray(r.uniform([0, -30], [52, 30], (Q, 2)), jnp.float32),
        vel=0.5 * f(Q, 2),
        body=jnp.asarray(r.uniform(-np.pi, np.pi, Q), jnp.float32),
        acc=jnp.full((Q,), 0.6, jnp.float32) * (1 + 0.2 * f(Q)),
        decay=jnp.full((Q,), 0.4, jnp.float32),
        inertia=jnp.full((Q,), 5.0, jnp.float32),
        back_ok=jnp.asarray(r.uniform(size=Q) < 0.3),
    )
    q_valid = jnp.asarray(r.uniform(size=Q) < 0.9)
    q_goalie = jnp.zeros((Q,), bool).at[0].set(True)
    origin = jnp.asarray(r.uniform([20, -20], [50, 20]), jnp.float32)
    ang = r.uniform(-np.pi, np.pi, J)
    u = jnp.asarray(np.stack([np.cos(ang), np.sin(ang)], 1), jnp.float32)
    n = jnp.arange(1, N + 1, dtype=jnp.float32)
    speed = jnp.asarray(r.uniform(0.5, 3.0, (J, S)), jnp.float32)
    t = speed[..., None] * (1 - 0.94**n) / (1 - 0.94)
    mask = jnp.asarray(r.uniform(size=(J, S, N)) < 0.8)
    return kin, q_valid, q_goalie, origin, u, t, n, mask


@pytest.mark.parametrize("seed", range(5))
@pytest.mark.parametrize("extras", [(0.0,), (0.0, 1.0)])
def test_ray_reach_equals_original_layout(seed, extras):
    args = _inputs(seed)
    new = jax.jit(lambda *a: skills.ray_reach(*a, 1.085, 1.2, 0.15, extras=extras))(*args)
    ref = jax.jit(lambda *a: ray_reach_reference(*a, 1.085, 1.2, 0.15, extras=extras))(*args)
    for (g1, f1), (g2, f2) in zip(new, ref):
        np.testing.assert_array_equal(np.asarray(g1), np.asarray(g2))
        np.testing.assert_array_equal(np.asarray(f1), np.asarray(f2))
    # the test must be able to fail: some paths are reached, some are not
    g, fl = new[0]
    assert 0 < int(jnp.sum(g | fl)) < g.size


@pytest.mark.parametrize("seed", range(3))
def test_ray_reach_on_one_speed_per_path_equals_the_full_table(seed):
    """shot_plan tests "never reaches" (extras 1) only at each path's chosen speed: ray_reach on
    the (J, 1, N) slice must equal the (J, S) table's entries there."""
    kin, qv, qg, origin, u, t, n, mask = _inputs(seed, J=9, S=4)
    k = jnp.asarray(np.random.default_rng(seed).integers(0, 4, 9))
    ar = jnp.arange(9)
    rr = lambda t, m: skills.ray_reach(kin, qv, qg, origin, u, t, n, m, 1.085, 1.2, 0.15, extras=(1.0,))[0]
    g_full, f_full = jax.jit(rr)(t, mask)
    g_one, f_one = jax.jit(rr)(t[ar, k][:, None], mask[ar, k][:, None])
    np.testing.assert_array_equal(np.asarray(g_one[:, 0]), np.asarray(g_full[ar, k]))
    np.testing.assert_array_equal(np.asarray(f_one[:, 0]), np.asarray(f_full[ar, k]))
    assert 0 < int(jnp.sum(g_full | f_full)) < g_full.size


def test_collision_loop_under_vmap_runs_only_colliding_worlds_with_unchanged_results():
    """resolve_collisions under vmap runs its loop only for the worlds that overlap (sparse_cond);
    the result must equal each world resolved on its own, and the fixed-iteration loop (the
    differentiable form), for a batch where some worlds collide (some several times) and most not."""
    from jaxsoccer import physics as ph

    rng = np.random.default_rng(7)
    B, N = 300, 6
    pos = rng.uniform(-4.0, 4.0, (B, N, 2)).astype(np.float32)
    pos[::3] *= 10.0  # spread out: no overlap in a third of the worlds
    pos[1::7, 1] = pos[1::7, 0] + 0.05  # stacked pairs: several iterations
    pos[1::7, 2] = pos[1::7, 0] - 0.05
    vel = rng.normal(0.0, 0.5, (B, N, 2)).astype(np.float32)
    radius = np.array([0.085] + [0.3] * (N - 1), np.float32)
    enabled = np.ones((N,), bool)
    u = rng.uniform(0.0, 1.0, (B, N)).astype(np.float32)

    def f(early):
        return jax.jit(jax.vmap(lambda p, v, s: ph.resolve_collisions(p, v, radius, enabled, 10, u_sep=s, early_exit=early)))

    sparse = jax.device_get(f(True)(pos, vel, u))
    dense = jax.device_get(f(False)(pos, vel, u))
    one = jax.jit(lambda p, v, s: ph.resolve_collisions(p, v, radius, enabled, 10, u_sep=s, early_exit=True))
    singles = [jax.device_get(one(pos[b], vel[b], u[b])) for b in range(0, B, 7)]
    hits = sparse[2].any((1, 2))
    assert 0.2 < hits.mean() < 0.9  # the batch mixes colliding and free worlds
    for a, b in zip(sparse, dense):
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-6)
    for k, b in enumerate(range(0, B, 7)):
        for a, s in zip(sparse, singles[k]):
            np.testing.assert_allclose(a[b], s, rtol=0, atol=1e-6)
    np.testing.assert_array_equal(sparse[0][~hits], pos[~hits])  # free worlds untouched


def test_sparse_cond_under_vmap_equals_the_dense_cond_for_every_leaf_shape_and_dtype():
    """sparse_cond's gather / scatter of each leaf (scalars, rows, matrices; float, int, bool; an
    unbatched leaf passed whole) in chunks smaller than the batch, nested under an outer vmap: the
    same values as lax.cond."""
    from jaxsoccer.sim.sparse import sparse_cond

    rng = np.random.default_rng(3)
    S, B = 2, 150  # 150 = 2 chunks of 64 and a part
    pred = rng.uniform(size=(S, B)) < 0.4
    x = {
        "s": rng.normal(size=(S, B)).astype(np.float32),
        "m": rng.normal(size=(S, B, 3, 2)).astype(np.float32),
        "i": rng.integers(-5, 5, size=(S, B, 4)).astype(np.int32),
        "b": rng.uniform(size=(S, B, 2)) < 0.5,
    }
    c = rng.normal(size=(3, 2)).astype(np.float32)  # an unbatched leaf (as the env's parameters are)
    fn = lambda v: {"s": v["s"] * 2.0 + jnp.sum(v["m"]), "m": v["m"][::-1] + v["i"][None, :2] * v["c"], "i": v["i"] * 3, "b": ~v["b"]}
    default = lambda v: {"s": v["s"], "m": jnp.zeros_like(v["m"]) + v["c"], "i": v["i"], "b": v["b"]}

    def run(dense):
        one = lambda p, v: sparse_cond(p, fn, default, dict(v, c=jnp.asarray(c)), chunk=64, dense=dense)
        return jax.device_get(jax.jit(jax.vmap(jax.vmap(one)))(pred, x))

    got, want = run(False), run(True)
    for k in x:
        np.testing.assert_array_equal(got[k], want[k])


def test_a_players_frame_is_the_same_for_a_static_and_a_traced_slot():
    """SkillContext.frame picks the team's view at trace time for a static slot and selects it for
    a traced one: both give the same arrays for every player of both teams."""
    import jaxsoccer

    env, params = jaxsoccer.make("2v2")
    _, st = env.reset(jax.random.PRNGKey(4), params)
    ctx = skills.SkillContext.create(st.world, params, env.layout, st.npc_memory)
    traced = jax.jit(lambda c, i: c.frame(i))
    for i in range(env.layout.num_players):
        a, b = jax.device_get(ctx.frame(i)), jax.device_get(traced(ctx, jnp.asarray(i)))
        for u, v in zip(jax.tree.leaves(a), jax.tree.leaves(b)):
            np.testing.assert_array_equal(u, v)
    assert float(ctx.frame(env.layout.defense_slots[0]).sign) == -1.0


def test_smart_kick_skips_the_three_kick_stage_only_where_it_cannot_win(monkeypatch):
    """smart_kick runs its (35 x 35) three-kick stage only where no shorter sequence scores 800
    (sparse_cond); the result must equal the dense form (every stage everywhere) on kickable balls
    around the player, at speeds where one, two and three kicks each win somewhere; so must the
    dense (lax.cond) form."""
    import jaxsoccer
    from jaxsoccer.behaviours import kicking

    env, params = jaxsoccer.make("1v1")
    _, st = env.reset(jax.random.PRNGKey(5), params)
    i = env.layout.agent_slots[0]
    rng = np.random.default_rng(11)
    G = 256
    ang = rng.uniform(-np.pi, np.pi, G)
    rad = rng.uniform(0.4, 0.95, G)
    ball = np.asarray(st.world.pos[i])[None] + np.stack([rad * np.cos(ang), rad * np.sin(ang)], 1)
    bvel = rng.normal(0.0, 0.3, (G, 2))
    target = np.stack([np.full(G, 52.5), rng.uniform(-7.0, 7.0, G)], 1)
    speed = rng.uniform(1.0, 3.0, G)
    worlds = jax.vmap(lambda b, v: st.world.replace(ball_pos=b.astype(jnp.float32), ball_vel=v.astype(jnp.float32)))(ball, bvel)

    def kick(w, tgt, s, dense, max_kicks):
        ctx = skills.SkillContext.create(w, params, env.layout, st.npc_memory, dense=dense)
        return skills.smart_kick(ctx, i, tgt.astype(jnp.float32), s.astype(jnp.float32), 0.8 * s.astype(jnp.float32), max_kicks)

    run = lambda dense, k: jax.device_get(jax.jit(jax.vmap(lambda w, t, s: kick(w, t, s, dense, k)))(worlds, target, speed))
    sparse, dense, two, one = run(False, 3), run(True, 3), run(False, 2), run(False, 1)
    monkeypatch.setattr(kicking, "sparse_cond", lambda pred, fn, default_fn, x, **kw: fn(x))  # the stage everywhere
    full = run(False, 3)
    for a, b, c in zip(jax.tree.leaves(sparse), jax.tree.leaves(dense), jax.tree.leaves(full)):
        np.testing.assert_array_equal(a, c)
        np.testing.assert_array_equal(b, c)
    differs = lambda x, y: np.any([np.asarray(u) != np.asarray(v) for u, v in zip(jax.tree.leaves(x), jax.tree.leaves(y))], 0)
    three_won, two_won = differs(sparse, two), differs(two, one)
    assert three_won.any() and (~three_won).any() and two_won.any()


def test_tackle_search_is_the_same_for_a_static_slot_a_planned_one_and_the_dense_form():
    """basic_tackle searches its direction only where the tackle can succeed (sparse_cond) for a
    static slot, reads plan_tackles' table under a vmap over slots, and searches densely without
    one: the three give the same decision, and the same command wherever the tackle is taken, on
    balls around each scripted player of 3v3 (some tackles good enough, some not)."""
    import jaxsoccer

    env, params = jaxsoccer.make("3v3")
    _, st = env.reset(jax.random.PRNGKey(6), params)
    lay = env.layout
    slots = [s for s in range(lay.num_players) if not lay.is_agent[s]]
    rng = np.random.default_rng(12)
    G = 192
    who = rng.choice(np.array(slots), G)
    ang = rng.uniform(-np.pi, np.pi, G)
    rad = rng.uniform(0.3, 2.2, G)
    ball = np.asarray(st.world.pos)[who] + np.stack([rad * np.cos(ang), rad * np.sin(ang)], 1)
    body = rng.uniform(-np.pi, np.pi, (G, lay.num_players))
    bvel = rng.normal(0.0, 0.5, (G, 2))
    worlds = jax.vmap(lambda b, v, th: st.world.replace(ball_pos=b.astype(jnp.float32), ball_vel=v.astype(jnp.float32), body=th.astype(jnp.float32)))(
        ball, bvel, body
    )
    idx = jnp.asarray(np.array(slots, np.int32))

    def parts(w, mode):
        ctx = skills.SkillContext.create(w, params, lay, st.npc_memory)
        if mode == "static":
            outs = [skills.basic_tackle(ctx, s) for s in slots]
            return jax.tree.map(lambda *a: jnp.stack(a), *outs)
        ctx = skills.plan_tackles(ctx, slots) if mode == "planned" else ctx
        return jax.vmap(lambda i: skills.basic_tackle(ctx, i))(idx)

    run = lambda mode: jax.device_get(jax.jit(jax.vmap(lambda w: parts(w, mode)))(worlds))
    static, planned, dense = run("static"), run("planned"), run("dense")
    for other in (planned, dense):
        np.testing.assert_array_equal(static.needed, other.needed)
        np.testing.assert_array_equal(static.ok, other.ok)
        for a, b in zip(jax.tree.leaves(static.cmd), jax.tree.leaves(other.cmd)):
            np.testing.assert_array_equal(np.asarray(a)[static.ok], np.asarray(b)[static.ok])
    assert static.ok.any() and (~static.ok).any()


def _scripted_attacker(scenario, seed):
    """(params, a reset state, the layout, the first scripted attacker's slot) of a scenario."""
    import jaxsoccer

    env, params = jaxsoccer.make(scenario)
    _, st = env.reset(jax.random.PRNGKey(seed), params)
    lay = env.layout
    return params, st, lay, [s for s in lay.offense_slots if not lay.is_agent[s]][0]


def test_the_on_ball_shot_search_runs_only_within_shooting_distance_with_the_full_plan_there():
    """agent2d's on-ball player searches shot courses only where the ball is within 30 m of the
    goal centre (sparse_cond under vmap): there the plan is shot_plan's, leaf for leaf (floats to
    the last bit or two: XLA compiles the gathered chunks apart and may round differently);
    beyond it nothing is found (so the player never shoots from there, as before)."""
    from jaxsoccer.game import scripted

    params, st, lay, i = _scripted_attacker("2v2", 7)
    rng = np.random.default_rng(13)
    G = 128
    player = np.stack([rng.uniform(5.0, 50.0, G), rng.uniform(-25.0, 25.0, G)], 1)
    ang = rng.uniform(-np.pi, np.pi, G)
    ball = player + 0.6 * np.stack([np.cos(ang), np.sin(ang)], 1)
    worlds = jax.vmap(lambda p, b: st.world.replace(pos=st.world.pos.at[i].set(p.astype(jnp.float32)), ball_pos=b.astype(jnp.float32)))(player, ball)

    def plans(w):
        ctx = skills.SkillContext.create(w, params, lay, st.npc_memory)
        return scripted._shot_plan_in_range(ctx, i), skills.shot_plan(ctx, i)

    gated, full = jax.device_get(jax.jit(jax.vmap(plans))(worlds))
    near = np.asarray(full.dist) <= skills.NPC_SHOOT_DIST
    assert near.any() and (~near).any() and np.asarray(full.found)[near].any()
    for a, b in zip(jax.tree.leaves(gated), jax.tree.leaves(full)):
        a, b = np.asarray(a)[near], np.asarray(b)[near]
        if a.dtype.kind == "f":  # the same arithmetic compiled in another program: equal to the last bit or two
            np.testing.assert_allclose(a, b, rtol=1e-6, atol=0)
        else:
            np.testing.assert_array_equal(a, b)
    assert not np.asarray(gated.found)[~near].any()


@pytest.mark.parametrize("top_k", [8, 1])
def test_best_pass_finds_the_dense_argmax_of_the_safe_passes(top_k, monkeypatch):
    """best_pass path-tests the highest-valued candidates first and all of them only where none
    of those is safe: its (index, found) equal the dense pass set's argmax over the safe ones on
    4v5 states with the ball at a scripted attacker's feet and the defenders scattered around it
    (some passes blocked, some games without a safe pass). With one candidate tested first the
    fallback to the whole set runs in many games and must give the same answer."""
    from jaxsoccer.behaviours import passing

    monkeypatch.setattr(passing, "PASS_TOP_K", top_k)
    params, st, lay, i = _scripted_attacker("4v5", 8)
    rng = np.random.default_rng(14)
    G = 160
    P = lay.num_players
    pos = np.stack([rng.uniform(0.0, 50.0, (G, P)), rng.uniform(-30.0, 30.0, (G, P))], -1)
    # defenders close to the passer in half of the games: short lanes blocked
    near = rng.uniform(size=G) < 0.5
    for s in lay.defense_slots:
        pos[near, s] = pos[near, i] + rng.normal(0.0, 4.0, (int(near.sum()), 2))
    ang = rng.uniform(-np.pi, np.pi, G)
    ball = pos[:, i] + 0.6 * np.stack([np.cos(ang), np.sin(ang)], 1)
    vel = rng.normal(0.0, 0.3, (G, P, 2))
    body = rng.uniform(-np.pi, np.pi, (G, P))
    worlds = jax.vmap(
        lambda p, v, th, b: st.world.replace(pos=p.astype(jnp.float32), vel=v.astype(jnp.float32), body=th.astype(jnp.float32), ball_pos=b.astype(jnp.float32))
    )(pos, vel, body, ball)

    def both(w):
        ctx = skills.SkillContext.create(w, params, lay, st.npc_memory)
        ps = skills.pass_candidates(ctx, i, 1)
        pv = jnp.where(ps.valid, ps.value, -jnp.inf).reshape(-1)
        k = jnp.argmax(pv)
        _, kf, ff = skills.best_pass(ctx, i, 1)
        tested = passing._pass_geometry(ctx, i, 1)[8]
        return k, jnp.isfinite(pv[k]), kf, ff, jnp.sum(ps.valid), jnp.sum(tested)

    k, found, kf, ff, n_safe, n_cheap = jax.device_get(jax.jit(jax.vmap(both))(worlds))
    np.testing.assert_array_equal(found, ff)
    np.testing.assert_array_equal(k, kf)
    assert found.any() and (~found).any()
    # games where the best candidate by value is not safe: the search had to go past the first
    assert ((n_cheap > n_safe) & found).any()
