"""HFO observation features (spec hfo.md sections 2, 3, 3.1) on hand-built worlds.

Expected values are computed here from the spec's formulas, independently of
``jaxsoccer.game.features``: literal arithmetic for the key entries, plus small NumPy references of
both feature sets (Python loops, HFO's list-splitting open-angle routine) for whole vectors.
"""

import math

import chex
import jax
import jax.numpy as jnp
import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from jaxsoccer import physics as ph
from jaxsoccer.game import features as F
from jaxsoccer.game.params import EnvConfig, EnvParams, make_layout
from jaxsoccer.sim import geometry as geo

MAXD = math.hypot(52.5, 68.0)  # sqrt(52.5^2 + 68^2) = 85.90838
LANDMARKS = [(52.5, 0), (52.5, -7.01), (52.5, 7.01), (36, 0), (36, -20.16), (36, 20.16), (0, 0), (0, -34), (52.5, -34), (52.5, 34), (0, 34)]


# ----------------------------------------------------------------------- spec references


def N(v, lo, hi):
    v = min(max(v, lo), hi)
    return 2 * (v - lo) / (hi - lo) - 1


def prox(d, dmax=MAXD):
    return 1 - 2 * min(max(d / dmax, 0.0), 1.0)


def ang(dx, dy):
    return 0.0 if dx == 0 and dy == 0 else math.atan2(dy, dx)


def ref_open(p, a_lo, a_hi, blockers, r_max):
    """HFO's calcLargestOpenAngle, literally: a list of intervals split blocker by blocker."""
    opens = [(a_lo, a_hi)]
    for o in blockers:
        d = math.hypot(o[0] - p[0], o[1] - p[1])
        if not d < r_max:
            continue
        phi = ang(o[0] - p[0], o[1] - p[1])  # rcsc's Vector2D::th(): 0 for a zero vector
        w = math.atan2(0.5425, d)
        lo, hi = phi - w, phi + w
        res = []
        for s, e in opens:
            if hi < s or lo > e:
                res.append((s, e))
            else:
                res += [(s, lo), (hi, e)]
        opens = res
    return max([0.0] + [e - s for s, e in opens])


def ref_goal_open(p, blockers):
    return ref_open(p, math.atan2(-7.01 - p[1], 52.5 - p[0]), math.atan2(7.01 - p[1], 52.5 - p[0]), blockers, 1e9)


def ref_pass_open(p, q, blockers):
    th = ang(q[0] - p[0], q[1] - p[1])
    return ref_open(p, th - math.pi / 4, th + math.pi / 4, blockers, math.hypot(q[0] - p[0], q[1] - p[1]))


def own(players, ball, agent):
    """Players / ball in the agent's own frame (defense: rotated 180 degrees)."""
    s = players[agent]["side"]
    out = []
    for p in players:
        q = dict(p)
        q["x"], q["y"], q["vx"], q["vy"] = s * p["x"], s * p["y"], s * p["vx"], s * p["vy"]
        b = p["body"] + (math.pi if s < 0 else 0.0)
        q["body"] = (b + math.pi) % (2 * math.pi) - math.pi
        out.append(q)
    b = dict(ball)
    b["x"], b["y"], b["vx"], b["vy"] = s * ball["x"], s * ball["y"], s * ball["vx"], s * ball["vy"]
    return out, b


def ref_high_level(players, ball, agent, T, O, last_ok):
    P, B = own(players, ball, agent)
    me = P[agent]
    off = me["side"] > 0
    xlo, xhi = (-5.25, 57.75) if off else (-57.75, 5.25)
    Xn = lambda x: N(x, xlo, xhi)
    Yn = lambda y: N(y, -37.4, 37.4)
    Dn = lambda d: N(d, 0, MAXD)
    d = lambda a, b: math.hypot(a["x"] - b["x"], a["y"] - b["y"])
    mates = sorted([p for i, p in enumerate(P) if i != agent and p["side"] == me["side"] and p["on"]], key=lambda p: d(p, me))
    opps = sorted([p for p in P if p["side"] != me["side"] and p["on"]], key=lambda p: d(p, me))
    bl = [(o["x"], o["y"]) for o in opps]
    gx = 52.5 if off else -52.5
    f = [Xn(me["x"]), Yn(me["y"]), me["body"] / math.pi, Xn(B["x"]), Yn(B["y"]), 1.0 if d(B, me) <= 1.03 else -1.0]
    f += [Dn(math.hypot(gx - me["x"], me["y"])), math.atan2(-me["y"], gx - me["x"]) / math.pi, N(ref_goal_open((me["x"], me["y"]), bl), 0, math.pi)]
    f += [Dn(min([d(o, me) for o in opps] + [1e9])) if O else -2.0]
    pad = lambda xs, n, k=1: xs + [-2.0] * (k * (n - len(xs) // k))
    f += pad([N(ref_goal_open((m["x"], m["y"]), bl), 0, math.pi) for m in mates], T)
    f += pad([Dn(min([d(o, m) for o in opps] + [1e9])) for m in mates], T) if O else [-2.0] * T
    f += pad([N(ref_pass_open((me["x"], me["y"]), (m["x"], m["y"]), bl), 0, math.pi) for m in mates], T)
    f += pad(sum([[Xn(m["x"]), Yn(m["y"]), float(m["unum"])] for m in mates], []), T, 3)
    f += pad(sum([[Xn(o["x"]), Yn(o["y"]), float(o["unum"])] for o in opps], []), O, 3)
    f += [1.0 if last_ok else -1.0, N(me["stamina"], 0, 8000)]
    return np.array(f)


def ref_low_level(players, ball, agent, T, O, last_ok, faithful_defense=False):
    P, B = own(players, ball, agent)
    me = P[agent]
    x, y, body = me["x"], me["y"], me["body"]
    sc = lambda a: [math.sin(a), math.cos(a)]
    lmk = lambda px, py: sc(ang(px - x, py - y) - body) + [prox(math.hypot(px - x, py - y))]
    f = [1.0, 1.0] + sc(body - ang(me["vx"], me["vy"])) + [N(math.hypot(me["vx"], me["vy"]), 0, 0.46)] + sc(body)
    f += [N(me["stamina"], 0, 8000), 1.0 if me["frozen"] else -1.0]
    f += [1.0 if me[k] else -1.0 for k in ("cball", "cplayer", "cpost")]
    dball = math.hypot(B["x"] - x, B["y"] - y)
    f += [1.0 if dball <= 1.03 else -1.0]
    for lx, ly in LANDMARKS:
        f += lmk(lx, ly)
    f += [prox(x, 57.75), prox(52.5 - x, 57.75), prox(34 + y, 71.4), prox(34 - y, 71.4)]
    f += [1.0] + lmk(B["x"], B["y"]) + [1.0]
    # opponent-control rule
    opps_all = [p for p in P if p["side"] != me["side"] and p["on"]]
    cands = [o for o in opps_all if not o["frozen"]]
    bvx, bvy = B["vx"], B["vy"]
    if dball > 1.03 and cands:
        o = min(cands, key=lambda o: math.hypot(o["x"] - B["x"], o["y"] - B["y"]))
        dao = math.hypot(o["x"] - x, o["y"] - y)
        if math.hypot(o["x"] - B["x"], o["y"] - B["y"]) <= 1.085 + min(0.25, 0.02 * dball) + min(0.25, 0.02 * dao):
            bvx = bvy = 0.0
    f += [N(math.hypot(bvx, bvy), 0, 5.0)] + sc(ang(bvx, bvy))
    dme = lambda p: math.hypot(p["x"] - x, p["y"] - y)
    listed = lambda p: p["on"] and (p["x"] > 0 or (me["side"] < 0 and not faithful_defense))
    mates = sorted([p for i, p in enumerate(P) if i != agent and p["side"] == me["side"] and listed(p)], key=dme)
    opps = sorted([p for p in P if p["side"] != me["side"] and listed(p)], key=dme)
    blk = lambda p: lmk(p["x"], p["y"]) + sc(p["body"]) + [N(math.hypot(p["vx"], p["vy"]), 0, 0.75)] + sc(ang(p["vx"], p["vy"]))
    for group, n in ((mates, T), (opps, O)):
        for k in range(n):
            f += blk(group[k]) if k < len(group) else [0.0] * 8
    for group, n in ((mates, T), (opps, O)):
        f += [group[k]["unum"] / 100 if k < len(group) else -1.0 for k in range(n)]
    f += [1.0 if last_ok else -1.0]
    return np.array(f)


# jitted entry points (eager op-by-op dispatch of the feature code is slow on CPU); the layout and
# the agent slot are static here, so every call still checks the functions as the env uses them
HL = jax.jit(F.high_level, static_argnums=(1, 2), static_argnames=("team", "kickable_dist"))
LL = jax.jit(F.low_level, static_argnums=(1, 2), static_argnames=("faithful_defense", "team", "kickable_dist", "control_area"))


# ------------------------------------------------------------------------- world builder


def player(x, y, vx=0.0, vy=0.0, body=0.0, stamina=8000.0, on=True, frozen=False, cball=False, cplayer=False, cpost=False):
    return dict(x=x, y=y, vx=vx, vy=vy, body=body, stamina=stamina, on=on, frozen=frozen, cball=cball, cplayer=cplayer, cpost=cpost)


def build(cfg, by_unum, ball, dtype=jnp.float32):
    """World + layout for ``cfg`` with players given as {(side, unum): player(...)}."""
    lay = make_layout(cfg)
    side, unum, goalie, _ = lay.arrays()
    recs = []
    for s, u in zip(side, unum):
        p = dict(by_unum[(int(s), int(u))])
        p["side"], p["unum"] = int(s), int(u)
        recs.append(p)
    w = ph.new_world(lay.num_players, side=side, unum=unum, goalie=goalie, dtype=dtype)
    arr = lambda k, d=dtype: jnp.asarray([p[k] for p in recs], d)
    w = w.replace(
        pos=jnp.asarray([[p["x"], p["y"]] for p in recs], dtype),
        vel=jnp.asarray([[p["vx"], p["vy"]] for p in recs], dtype),
        body=arr("body"),
        stamina=arr("stamina"),
        enabled=arr("on", bool),
        tackle_cycles=jnp.asarray([3 if p["frozen"] else 0 for p in recs], jnp.int32),
        coll_ball=arr("cball", bool),
        coll_player=arr("cplayer", bool),
        coll_post=arr("cpost", bool),
        ball_pos=jnp.asarray([ball["x"], ball["y"]], dtype),
        ball_vel=jnp.asarray([ball["vx"], ball["vy"]], dtype),
    )
    return w, lay, recs


def ballat(x, y, vx=0.0, vy=0.0):
    return dict(x=x, y=y, vx=vx, vy=vy)


CFG_2V2 = EnvConfig(offense_agents=1, offense_npcs=1, defense_npcs=2)
CFG_DEF = EnvConfig(offense_agents=0, offense_npcs=1, defense_agents=1, defense_npcs=1)


def world_2v2(**kw):
    ps = {
        (1, 11): player(30.0, 10.0, 0.2, -0.1, 0.3, 7000.0, **kw),
        (1, 7): player(40.0, -5.0, -0.1, 0.05, -1.0),
        (-1, 1): player(51.0, 0.0, 0.0, 0.02, 3.0),
        (-1, 2): player(35.0, 3.0, -0.3, 0.2, 2.5),
    }
    return ps


# ---------------------------------------------------------------------------- high level


def test_high_level_offense_by_hand():
    w, lay, recs = build(CFG_2V2, world_2v2(), ballat(30.8, 10.5))
    a = lay.agent_slots[0]
    assert lay.unum[a] == 11
    f = np.asarray(HL(w, lay, a, True))
    assert f.shape == (24,) and f.dtype == np.float32
    # literal spec arithmetic for the head
    np.testing.assert_allclose(f[0], 2 * (30 + 5.25) / 63 - 1, atol=1e-6)
    np.testing.assert_allclose(f[1], 2 * (10 + 37.4) / 74.8 - 1, atol=1e-6)
    np.testing.assert_allclose(f[2], 0.3 / math.pi, atol=1e-6)
    np.testing.assert_allclose(f[3:5], [2 * (30.8 + 5.25) / 63 - 1, 2 * (10.5 + 37.4) / 74.8 - 1], atol=1e-6)
    assert f[5] == 1.0  # ball 0.943 m away
    np.testing.assert_allclose(f[6], 2 * math.hypot(22.5, 10) / MAXD - 1, atol=1e-6)
    np.testing.assert_allclose(f[7], math.atan2(-10, 22.5) / math.pi, atol=1e-6)
    np.testing.assert_allclose(f[9], 2 * math.hypot(5, 7) / MAXD - 1, atol=1e-6)  # defender r2 nearest
    np.testing.assert_allclose(f[11], 2 * math.hypot(5, 8) / MAXD - 1, atol=1e-6)  # teammate -> r2
    # the defender stands in the pass lane: the pass opening is less than the free pi/2
    assert f[12] < 0.0 - 1e-3
    np.testing.assert_allclose(f[13:16], [2 * (40 + 5.25) / 63 - 1, 2 * (-5 + 37.4) / 74.8 - 1, 7.0], atol=1e-6)
    # opponents sorted by distance from the agent: r2 (8.6 m) before the goalie (23.3 m)
    np.testing.assert_allclose(f[16:22], [2 * (35 + 5.25) / 63 - 1, 2 * (3 + 37.4) / 74.8 - 1, 2.0, 2 * (51 + 5.25) / 63 - 1, 0.0, 1.0], atol=1e-6)
    assert f[22] == 1.0
    np.testing.assert_allclose(f[23], 2 * 7000 / 8000 - 1, atol=1e-6)
    np.testing.assert_allclose(f, ref_high_level(recs, ballat(30.8, 10.5), a, 1, 2, True), atol=2e-6)


def test_high_level_defense_by_hand():
    ps = {(1, 11): player(40.0, -6.0), (-1, 1): player(51.0, 1.0, body=0.4), (-1, 2): player(45.0, -10.0, 0.1, 0.0, 2.0, 5000.0)}
    ball = ballat(39.0, -5.5)
    w, lay, recs = build(CFG_DEF, ps, ball)
    a = lay.agent_slots[0]
    assert lay.side[a] == -1 and lay.unum[a] == 2
    f = np.asarray(HL(w, lay, a, False))
    assert f.shape == (21,)
    # own frame: agent at (-45, 10), body 2.0 + pi -> 2.0 - pi
    np.testing.assert_allclose(f[0], 2 * (-45 + 57.75) / 63 - 1, atol=1e-6)
    np.testing.assert_allclose(f[1], 2 * (10 + 37.4) / 74.8 - 1, atol=1e-6)
    np.testing.assert_allclose(f[2], (2.0 - math.pi) / math.pi, atol=1e-6)
    np.testing.assert_allclose(f[3:5], [2 * (-39 + 57.75) / 63 - 1, 2 * (5.5 + 37.4) / 74.8 - 1], atol=1e-6)
    assert f[5] == -1.0
    # the defended goal at (-52.5, 0) own frame: 12.5 m away
    np.testing.assert_allclose(f[6], 2 * 12.5 / MAXD - 1, atol=1e-6)
    np.testing.assert_allclose(f[7], math.atan2(-10, -7.5) / math.pi, atol=1e-6)
    # goal opening is measured towards the far goal x' = +52.5 (HFO): the whole angle, no blocker
    full = math.atan2(7.01 - 10, 97.5) - math.atan2(-7.01 - 10, 97.5)
    np.testing.assert_allclose(f[8], 2 * full / math.pi - 1, atol=1e-5)
    np.testing.assert_allclose(f[9], 2 * math.hypot(5, 4) / MAXD - 1, atol=1e-6)
    np.testing.assert_allclose(
        f[13:19], [2 * (-51 + 57.75) / 63 - 1, 2 * (-1 + 37.4) / 74.8 - 1, 1.0, 2 * (-40 + 57.75) / 63 - 1, 2 * (6 + 37.4) / 74.8 - 1, 11.0], atol=1e-6
    )
    assert f[19] == -1.0
    np.testing.assert_allclose(f[20], 2 * 5000 / 8000 - 1, atol=1e-6)
    np.testing.assert_allclose(f, ref_high_level(recs, ball, a, 1, 1, False), atol=2e-6)


def test_high_level_sentinels():
    # 1v0: no opponent -> feature 9 is -2; 12 features
    cfg = EnvConfig(offense_agents=1)
    w, lay, recs = build(cfg, {(1, 11): player(10.0, 0.0)}, ballat(20.0, 0.0))
    f = np.asarray(HL(w, lay, 0, True))
    assert f.shape == (12,) and f[9] == -2.0
    # full goal angle from (10, 0) with nobody in the way
    np.testing.assert_allclose(f[8], 2 * (2 * math.atan2(7.01, 42.5)) / math.pi - 1, atol=1e-6)
    # 3v0 with one teammate disabled: that teammate's entries are -2, teammate-opponent distances -2
    cfg = EnvConfig(offense_agents=1, offense_npcs=2)
    ps = {(1, 11): player(20.0, 0.0), (1, 7): player(30.0, 5.0), (1, 8): player(22.0, 1.0, on=False)}
    w, lay, recs = build(cfg, ps, ballat(20.0, 0.0))
    a = lay.agent_slots[0]
    f = np.asarray(HL(w, lay, a, True))
    assert f.shape == (12 + 12,)
    T = 2
    assert f[10 + 1] == -2.0 and f[10 + T] == -2.0 and f[10 + T + 1] == -2.0
    assert f[10 + 2 * T + 1] == -2.0
    np.testing.assert_array_equal(f[10 + 3 * T + 3 : 10 + 3 * T + 6], [-2.0, -2.0, -2.0])
    assert f[10 + 3 * T + 2] == 7.0  # the enabled teammate is listed first
    np.testing.assert_allclose(f, ref_high_level(recs, ballat(20.0, 0.0), a, 2, 0, True), atol=2e-6)
    lo, hi = F.feature_bounds(cfg, lay)
    assert np.all(f >= lo[0]) and np.all(f <= hi[0])


def test_kickable_edge_1_03():
    for d, want in ((1.0299, 1.0), (1.03 - 1e-6, 1.0), (1.0302, -1.0), (1.05, -1.0)):
        w, lay, _ = build(
            EnvConfig(offense_agents=1, defense_npcs=1), {(1, 11): player(20.0, 0.0), (-1, 1): player(52.5, 0.0)}, ballat(20.0, 0.0), dtype=jnp.float32
        )
        w = w.replace(ball_pos=jnp.asarray([20.0, d], jnp.float32))
        assert float(HL(w, lay, 0, True)[5]) == want, d
        assert float(LL(w, lay, 0, True)[12]) == want, d


# ----------------------------------------------------------------------------- low level


def test_low_level_offense_by_hand():
    ball = ballat(32.0, 11.0, 0.5, -0.5)
    w, lay, recs = build(CFG_2V2, world_2v2(), ball)
    a = lay.agent_slots[0]
    f = np.asarray(LL(w, lay, a, False))
    assert f.shape == (86,) and f.dtype == np.float32
    body, vdir = 0.3, math.atan2(-0.1, 0.2)
    np.testing.assert_allclose(f[0:2], [1, 1])
    # 2-3: (body - velocity direction), the reverse order of the landmark angles
    np.testing.assert_allclose(f[2:4], [math.sin(body - vdir), math.cos(body - vdir)], atol=1e-6)
    np.testing.assert_allclose(f[4], 2 * math.hypot(0.2, 0.1) / 0.46 - 1, atol=1e-6)
    np.testing.assert_allclose(f[5:8], [math.sin(body), math.cos(body), 2 * 7000 / 8000 - 1], atol=1e-6)
    np.testing.assert_array_equal(f[8:13], [-1, -1, -1, -1, -1])  # not frozen, no collisions, ball 2.24 m away
    # goal centre landmark: direction - body; proximity over 85.908 m
    g = math.atan2(-10, 22.5) - body
    np.testing.assert_allclose(f[13:16], [math.sin(g), math.cos(g), 1 - 2 * math.hypot(22.5, 10) / MAXD], atol=1e-6)
    # centre field (0, 0) and OOB proximities
    c = math.atan2(-10, -30) - body
    np.testing.assert_allclose(f[31:34], [math.sin(c), math.cos(c), 1 - 2 * math.hypot(30, 10) / MAXD], atol=1e-6)
    np.testing.assert_allclose(f[46:50], [1 - 2 * 30 / 57.75, 1 - 2 * 22.5 / 57.75, 1 - 2 * 44 / 71.4, 1 - 2 * 24 / 71.4], atol=1e-6)
    # ball: the nearest opponent to it (r2, 8.5 m) is far, so its velocity is reported
    bd = math.atan2(1, 2) - body
    np.testing.assert_allclose(
        f[50:58],
        [1, math.sin(bd), math.cos(bd), 1 - 2 * math.hypot(2, 1) / MAXD, 1, 2 * math.hypot(0.5, 0.5) / 5 - 1, math.sin(-math.pi / 4), math.cos(-math.pi / 4)],
        atol=1e-6,
    )
    # teammate block, then opponents sorted by distance: r2 first, goalie second
    t = math.atan2(-15, 10) - body
    np.testing.assert_allclose(
        f[58:66],
        [
            math.sin(t),
            math.cos(t),
            1 - 2 * math.hypot(10, 15) / MAXD,
            math.sin(-1.0),
            math.cos(-1.0),
            2 * math.hypot(0.1, 0.05) / 0.75 - 1,
            math.sin(math.atan2(0.05, -0.1)),
            math.cos(math.atan2(0.05, -0.1)),
        ],
        atol=1e-6,
    )
    np.testing.assert_allclose(f[66 + 3 : 66 + 5], [math.sin(2.5), math.cos(2.5)], atol=1e-6)  # r2's body
    np.testing.assert_allclose(f[82:86], [0.07, 0.02, 0.01, -1.0], atol=1e-7)
    np.testing.assert_allclose(f, ref_low_level(recs, ball, a, 1, 2, False), atol=2e-6)


def test_low_level_relative_angle_sign():
    # agent at the origin facing +x: an object at +y (the agent's right on screen) gives sin > 0
    cfg = EnvConfig(offense_agents=1)
    w, lay, _ = build(cfg, {(1, 11): player(10.0, 0.0)}, ballat(10.0, 5.0))
    f = np.asarray(LL(w, lay, 0, True))
    np.testing.assert_allclose(f[51:53], [1.0, 0.0], atol=1e-6)
    # zero velocities: direction 0 -> self velocity angle = body, ball velocity angle (0, 1)
    w = w.replace(body=jnp.asarray([0.7], jnp.float32))
    f = np.asarray(LL(w, lay, 0, True))
    np.testing.assert_allclose(f[2:4], [math.sin(0.7), math.cos(0.7)], atol=1e-6)
    np.testing.assert_allclose(f[55:58], [-1.0, 0.0, 1.0], atol=1e-7)


def test_low_level_defense_faithful_and_default():
    ps = {(1, 11): player(40.0, -6.0, 0.2, 0.1, 1.0), (-1, 1): player(51.0, 1.0, body=0.4), (-1, 2): player(45.0, -10.0, 0.1, 0.0, 2.0, 5000.0)}
    ball = ballat(39.0, -5.5, -0.3, 0.1)
    w, lay, recs = build(CFG_DEF, ps, ball)
    a = lay.agent_slots[0]
    ff = np.asarray(LL(w, lay, a, True, faithful_defense=True))
    fd = np.asarray(LL(w, lay, a, True))
    assert ff.shape == fd.shape == (77,)
    # faithful: HFO lists nobody (own-frame x < 0): zero blocks, unums -1
    np.testing.assert_array_equal(ff[58:74], np.zeros(16))
    np.testing.assert_array_equal(ff[74:76], [-1.0, -1.0])
    np.testing.assert_allclose(ff, ref_low_level(recs, ball, a, 1, 1, True, faithful_defense=True), atol=2e-6)
    # default: both listed, in the own frame
    np.testing.assert_allclose(fd[74:76], [0.01, 0.11], atol=1e-7)
    np.testing.assert_allclose(fd, ref_low_level(recs, ball, a, 1, 1, True), atol=2e-6)
    np.testing.assert_array_equal(fd[:58], ff[:58])
    # own frame: body 2.0 + pi, OOB left proximity of x' = -45 is +1 (negative distance)
    np.testing.assert_allclose(fd[5:7], [math.sin(2.0 + math.pi), math.cos(2.0 + math.pi)], atol=1e-6)
    assert fd[46] == 1.0
    # the attacker is 1.118 m from the ball, the agent 7.5 m: the opponent-control rule holds the ball
    np.testing.assert_allclose(fd[54:58], [1.0, -1.0, 0.0, 1.0])


def test_low_level_offense_lists_only_x_positive():
    cfg = EnvConfig(offense_agents=1, offense_npcs=2)
    ps = {(1, 11): player(5.0, 0.0), (1, 7): player(-0.05, 1.0), (1, 8): player(20.0, 0.0)}
    w, lay, recs = build(cfg, ps, ballat(10.0, 0.0))
    a = lay.agent_slots[0]
    f = np.asarray(LL(w, lay, a, True))
    # unum 7 is nearer but at x < 0: only unum 8 is listed, in the first block
    np.testing.assert_allclose(f[58 + 16 : 58 + 18], [0.08, -1.0], atol=1e-7)
    np.testing.assert_array_equal(f[66:74], np.zeros(8))
    np.testing.assert_allclose(f, ref_low_level(recs, ballat(10.0, 0.0), a, 2, 0, True), atol=2e-6)
    # the high-level set lists both, nearest first
    h = np.asarray(HL(w, lay, a, True))
    assert h[10 + 6 + 2] == 7.0 and h[10 + 6 + 5] == 8.0


def test_opponent_control_rule():
    cfg = EnvConfig(offense_agents=1, defense_npcs=1)

    def ll(agent_xy, goalie_xy, ball_xy, frozen=False):
        ps = {(1, 11): player(*agent_xy), (-1, 1): player(*goalie_xy, frozen=frozen)}
        w, lay, recs = build(cfg, ps, ballat(*ball_xy, 0.15, 0.0))
        return np.asarray(LL(w, lay, 0, True))

    # agent 11.6 m from the ball, goalie 1.14 m from it (the spec's recorded example): ball at rest
    f = ll((38.4, 0.0), (51.14, 0.0), (50.0, 0.0))
    np.testing.assert_allclose(f[54:58], [1.0, -1.0, 0.0, 1.0])
    # threshold 1.085 + min(.25, .02 d_ab) + min(.25, .02 d_ao): d_ab = 11.6 and d_ao >= 12.5 give 1.567
    assert ll((38.4, 0.0), (51.56, 0.0), (50.0, 0.0))[55] == -1.0
    assert ll((38.4, 0.0), (51.58, 0.0), (50.0, 0.0))[55] > -1.0
    # a nearby agent (1.1 m, not kickable): the margins shrink to 0.022 + 0.046 m
    assert ll((38.4, 0.0), (51.2, 0.0), (50.0, 0.0))[55] == -1.0
    assert ll((48.9, 0.0), (51.2, 0.0), (50.0, 0.0))[55] > -1.0
    # a kickable agent keeps the velocity; so does a goalie in its tackle countdown
    assert ll((49.2, 0.0), (50.9, 0.0), (50.0, 0.0))[55] > -1.0
    assert ll((38.4, 0.0), (51.14, 0.0), (50.0, 0.0), frozen=True)[55] > -1.0
    np.testing.assert_allclose(ll((38.4, 0.0), (52.5, 5.0), (50.0, 0.0))[55:58], [2 * 0.15 / 5 - 1, 0.0, 1.0], atol=1e-6)


def test_frozen_and_collision_flags():
    cfg = EnvConfig(offense_agents=1, defense_npcs=1)
    ps = {(1, 11): player(30.0, 0.0, frozen=True, cball=True, cpost=True), (-1, 1): player(52.5, 0.0)}
    w, lay, _ = build(cfg, ps, ballat(31.0, 0.0))
    f = np.asarray(LL(w, lay, 0, True))
    np.testing.assert_array_equal(f[8:12], [1.0, 1.0, -1.0, 1.0])
    w = w.replace(
        tackle_cycles=jnp.zeros(2, jnp.int32),
        foul_charge_cycles=jnp.asarray([2, 0], jnp.int32),
        coll_ball=jnp.zeros(2, bool),
        coll_player=jnp.asarray([True, False]),
    )
    f = np.asarray(LL(w, lay, 0, True))
    np.testing.assert_array_equal(f[8:12], [1.0, -1.0, 1.0, 1.0])
    w = w.replace(foul_charge_cycles=jnp.zeros(2, jnp.int32))
    assert float(LL(w, lay, 0, True)[8]) == -1.0


# ------------------------------------------------------------------------------ geometry


_goal_open = jax.jit(geo.goal_open)
_pass_open = jax.jit(geo.pass_open)


def test_open_angles_with_a_blocker():
    p = jnp.asarray([40.0, 0.0])
    a_hi = math.atan2(7.01, 12.5)
    w = math.atan2(0.5425, 6.0)
    bl = jnp.asarray([[46.0, 0.0], [55.0, 0.0]])
    # a blocker straight in front: two equal gaps [a_lo, -w] and [w, a_hi] (the one behind the
    # goal line at 55 m does not block more)
    got = float(_goal_open(p, bl, jnp.asarray([True, False])))
    np.testing.assert_allclose(got, a_hi - w, atol=1e-6)
    # masked out: the full goal angle
    got = float(_goal_open(p, bl, jnp.asarray([False, False])))
    np.testing.assert_allclose(got, 2 * a_hi, atol=1e-6)
    # pass to (50, 0): a blocker beyond the receiver does not count, one before it does
    q = jnp.asarray([50.0, 0.0])
    np.testing.assert_allclose(float(_pass_open(p, q, bl, jnp.asarray([False, True]))), math.pi / 2, atol=1e-6)
    np.testing.assert_allclose(float(_pass_open(p, q, bl, jnp.asarray([True, True]))), math.pi / 4 - w, atol=1e-6)
    # batched: several passers against the same blockers, against HFO's split routine
    ps = jnp.asarray([[40.0, 0.0], [30.0, 10.0], [52.0, 20.0]])
    bl3 = jnp.asarray([[46.0, 0.0], [50.0, 3.0], [20.0, 0.0]])
    got = np.asarray(jax.jit(geo.goal_open)(ps, bl3, jnp.ones(3, bool)))
    want = [ref_goal_open(tuple(map(float, pp)), [tuple(map(float, b)) for b in bl3]) for pp in ps]
    np.testing.assert_allclose(got, want, atol=1e-5)


@settings(max_examples=150, deadline=None)
@given(
    st.lists(st.tuples(st.floats(-60, 60).map(lambda v: round(v, 4)), st.floats(-40, 40).map(lambda v: round(v, 4)), st.booleans()), min_size=0, max_size=6),
    st.tuples(st.floats(-10, 60).map(lambda v: round(v, 4)), st.floats(-35, 35).map(lambda v: round(v, 4))),
    st.tuples(st.floats(-10, 60).map(lambda v: round(v, 4)), st.floats(-35, 35).map(lambda v: round(v, 4))),
)
def test_open_angle_matches_hfo_split_routine(blockers, p, q):
    """Random positions on the recordings' 1e-4 m grid; ties of a blocker's distance with the
    receiver's (where the strict < of the two codes may round differently) are left out."""
    bl = [(x, y) for x, y, m in blockers if m]
    r = math.hypot(q[0] - p[0], q[1] - p[1])
    assume(all(abs(math.hypot(x - p[0], y - p[1]) - r) > 1e-9 for x, y in bl))
    arr = np.zeros((6, 2))  # fixed size (one compile): unused slots masked out
    mask = np.zeros(6, bool)
    for i, (x, y, m) in enumerate(blockers):
        arr[i] = (x, y)
        mask[i] = m
    with _x64():
        g = float(_goal_open(jnp.asarray(p, jnp.float64), jnp.asarray(arr), jnp.asarray(mask)))
        s = float(_pass_open(jnp.asarray(p, jnp.float64), jnp.asarray(q, jnp.float64), jnp.asarray(arr), jnp.asarray(mask)))
    assert abs(g - ref_goal_open(p, bl)) < 1e-9
    assert abs(s - ref_pass_open(p, q, bl)) < 1e-9


def _x64():
    from jaxsoccer.conformance.precision import x64

    return x64()


# -------------------------------------------------------------- sizes, bounds, jit, vmap


@pytest.mark.parametrize("n_off,n_def", [(1, 0), (1, 1), (2, 2), (3, 3), (4, 5), (1, 2)])
def test_sizes(n_off, n_def):
    for obs, size in (("high_level", lambda T, O: 12 + 6 * T + 3 * O), ("low_level", lambda T, O: 59 + 9 * T + 9 * O)):
        cfg = EnvConfig(offense_agents=1, offense_npcs=n_off - 1, defense_npcs=n_def, obs=obs)
        lay = make_layout(cfg)
        assert F.feature_size(cfg, lay) == size(n_off - 1, n_def)
        if n_def:
            cfg = EnvConfig(offense_agents=0, offense_npcs=n_off, defense_agents=1, defense_npcs=n_def - 1, obs=obs)
            assert F.feature_sizes(cfg, make_layout(cfg)) == (size(n_def - 1, n_off),)
    assert F.high_level_size(1, 2) == 24 and F.low_level_size(1, 2) == 86 and F.low_level_size(2, 3) == 104


def _random_world(key, lay, dtype):
    P = lay.num_players
    k = jax.random.split(key, 10)
    side, unum, goalie, _ = lay.arrays()
    w = ph.new_world(P, side=side, unum=unum, goalie=goalie, dtype=dtype)
    pos = jax.random.uniform(k[0], (P, 2), dtype, -1, 1) * jnp.asarray([62.0, 40.0], dtype)
    ball = pos[0] + jax.random.normal(k[1], (2,), dtype) * 2.0  # often near a player
    enabled = jax.random.bernoulli(k[2], 0.85, (P,)) | jnp.asarray(lay.is_agent)
    return w.replace(
        pos=pos,
        vel=jax.random.normal(k[3], (P, 2), dtype) * 0.3,
        body=jax.random.uniform(k[4], (P,), dtype, -math.pi, math.pi),
        stamina=jax.random.uniform(k[5], (P,), dtype, 0, 8000),
        ball_pos=ball,
        ball_vel=jax.random.normal(k[6], (2,), dtype),
        tackle_cycles=jax.random.randint(k[7], (P,), 0, 3),
        coll_ball=jax.random.bernoulli(k[8], 0.3, (P,)),
        coll_post=jax.random.bernoulli(k[9], 0.1, (P,)),
        enabled=enabled,
    )


MIXED = EnvConfig(offense_agents=2, offense_npcs=1, defense_agents=1, defense_npcs=1)  # 3 v 2, A = 3


@pytest.mark.parametrize("obs", ["high_level", "low_level"])
def test_vmap_random_worlds_in_bounds_and_single_trace(obs):
    cfg = MIXED.replace(obs=obs)
    lay = make_layout(cfg)
    fn = F.high_level if obs == "high_level" else F.low_level
    chex.clear_trace_counter()

    @jax.jit
    @chex.assert_max_traces(n=1)
    def batch(keys):
        ws = jax.vmap(lambda k: _random_world(k, lay, jnp.float32))(keys)
        # vmap over worlds, and over the two offense agents with a traced slot
        off = jax.vmap(lambda w: jax.vmap(lambda s: fn(w, lay, s, True, team=1))(jnp.asarray(lay.agent_slots[:2])))(ws)
        dfn = jax.vmap(lambda w: fn(w, lay, lay.agent_slots[2], False))(ws)
        return off, dfn

    off, dfn = batch(jax.random.split(jax.random.PRNGKey(0), 1024))
    off2, _ = batch(jax.random.split(jax.random.PRNGKey(1), 1024))  # no retrace
    assert not np.array_equal(np.asarray(off), np.asarray(off2))
    lo, hi = F.feature_bounds(cfg, lay)
    sizes = F.feature_sizes(cfg, lay)
    assert off.shape == (1024, 2, sizes[0]) and dfn.shape == (1024, sizes[2]) and off.dtype == jnp.float32
    for a, x in ((0, off[:, 0]), (1, off[:, 1]), (2, dfn)):
        x = np.asarray(x)
        assert np.all(np.isfinite(x))
        assert np.all(x >= lo[a, : x.shape[-1]]) and np.all(x <= hi[a, : x.shape[-1]]), obs
    if obs == "low_level":
        assert lo.min() == -1 and hi.max() == 1


def test_float64_matches_reference():
    from jaxsoccer.conformance.precision import x64

    ball = ballat(32.0, 11.0, 0.5, -0.5)
    with x64():
        w, lay, recs = build(CFG_2V2, world_2v2(), ball, dtype=jnp.float64)
        a = lay.agent_slots[0]
        h = HL(w, lay, a, True)
        l = LL(w, lay, a, True)
        assert h.dtype == jnp.float64 and l.dtype == jnp.float64
        np.testing.assert_allclose(np.asarray(h), ref_high_level(recs, ball, a, 1, 2, True), atol=1e-12)
        np.testing.assert_allclose(np.asarray(l), ref_low_level(recs, ball, a, 1, 2, True), atol=1e-12)


def _recs_of(world, lay):
    """The reference's player dicts and ball of a world (Layout order)."""
    W = jax.tree_util.tree_map(np.asarray, world)
    recs = []
    for i in range(lay.num_players):
        p = player(
            *map(float, W.pos[i]),
            *map(float, W.vel[i]),
            float(W.body[i]),
            float(W.stamina[i]),
            on=bool(W.enabled[i]),
            frozen=bool(W.tackle_cycles[i] > 0),
            cball=bool(W.coll_ball[i]),
            cplayer=bool(W.coll_player[i]),
            cpost=bool(W.coll_post[i]),
        )
        p["side"], p["unum"] = lay.side[i], lay.unum[i]
        recs.append(p)
    return recs, ballat(*map(float, W.ball_pos), *map(float, W.ball_vel))


def test_observe_env_state():
    from jaxsoccer.game import referee

    lay = make_layout(MIXED)
    state = jax.jit(lambda k: referee.new_state(k, EnvParams(), lay))(jax.random.PRNGKey(3))
    state = state.replace(last_action_ok=jnp.asarray([True, False, True]))
    recs, ball = _recs_of(state.world, lay)
    for obs in ("high_level", "low_level"):
        cfg = MIXED.replace(obs=obs)
        o = jax.jit(lambda s: F.observe(s, cfg, lay))(state)
        sizes = F.feature_sizes(cfg, lay)
        assert o.shape == (3, F.feature_size(cfg, lay)) and o.dtype == jnp.float32
        assert sizes == ((30, 30, 27) if obs == "high_level" else (95, 95, 95))
        for a, s in enumerate(lay.agent_slots):
            T, O = F.team_sizes(lay, lay.side[s])
            ok = bool(state.last_action_ok[a])
            want = ref_high_level(recs, ball, s, T, O, ok) if obs == "high_level" else ref_low_level(recs, ball, s, T, O, ok)
            np.testing.assert_allclose(np.asarray(o[a, : sizes[a]]), want, atol=3e-6)
            np.testing.assert_array_equal(np.asarray(o[a, sizes[a] :]), 0.0)  # zero padding
        la = [sizes[a] - (2 if obs == "high_level" else 1) for a in range(3)]
        assert [float(o[a, la[a]]) for a in range(3)] == [1.0, -1.0, 1.0]
        lo, hi = F.feature_bounds(cfg, lay)
        assert lo.shape == hi.shape == o.shape
        assert np.all(np.asarray(o) >= lo) and np.all(np.asarray(o) <= hi)
    with pytest.raises(ValueError, match="pixels"):
        F.observe(state, MIXED.replace(obs="pixels"), lay)
    with pytest.raises(ValueError, match="pixels"):
        F.feature_size(MIXED.replace(obs="pixels"), lay)


def test_traced_slot_needs_static_team_sizes():
    lay = make_layout(MIXED)  # offense 3, defense 2: sizes differ by team
    w = ph.new_world(lay.num_players, side=lay.arrays()[0], unum=lay.arrays()[1])
    with pytest.raises(ValueError, match="team="):
        jax.jit(lambda s: F.high_level(w, lay, s, True))(jnp.asarray(0))
    out = jax.jit(lambda s: F.high_level(w, lay, s, True, team=1))(jnp.asarray(0))
    assert out.shape == (F.high_level_size(2, 2),)


def test_traced_slot_equal_team_sizes_and_faithful_flag():
    from jaxsoccer.game.state import EnvState, EpisodeStats, RewardMemory

    # one offense and one defense agent in a 2v2: a traced slot needs no team= (equal sizes)
    cfg = EnvConfig(offense_agents=1, offense_npcs=1, defense_agents=1, defense_npcs=1, obs="low_level", faithful_defense_low_level=True)
    lay = make_layout(cfg)
    w = jax.jit(lambda k: _random_world(k, lay, jnp.float32))(jax.random.PRNGKey(7))
    w = w.replace(enabled=jnp.ones(lay.num_players, bool))
    rows = jax.jit(lambda w: jax.vmap(lambda s: F.high_level(w, lay, s, True))(jnp.asarray(lay.agent_slots)))(w)
    recs, ball = _recs_of(w, lay)
    for a, s in enumerate(lay.agent_slots):
        np.testing.assert_allclose(np.asarray(rows[a]), ref_high_level(recs, ball, s, 1, 2, True), atol=3e-6)
    # observe follows cfg.faithful_defense_low_level: the defense agent's player blocks are empty
    # (HFO's rule is own-frame x > 0: only players at world x < 0 would be listed for it)
    w = w.replace(pos=w.pos.at[:, 0].set(jnp.abs(w.pos[:, 0]) + 1.0))
    state = EnvState(
        world=w,
        ball_prev=w.ball_pos,
        take_time=jnp.asarray(0),
        untouched=jnp.asarray(0),
        holder=jnp.asarray(-1),
        trial_time=jnp.asarray(0),
        trials=jnp.asarray(1),
        last_action_ok=jnp.ones((2,), bool),
        first_obs=jnp.asarray(True),
        npc_memory=jnp.zeros((lay.num_players, 4)),
        reward_mem=RewardMemory.zeros(2),
        stats=EpisodeStats.zeros(lay.num_players),
    )
    o = np.asarray(jax.jit(lambda s: F.observe(s, cfg, lay))(state))
    assert o.shape == (2, 59 + 9 * 3)
    np.testing.assert_array_equal(o[1, 58 : 58 + 24], 0.0)
    np.testing.assert_array_equal(o[1, 82:85], -1.0)
    assert np.any(o[0, 58 : 58 + 24] != 0.0)
