"""Behaviour primitives and HFO's behaviours: each returns ONE physics body command per cycle.

Written from ``shared/spec/hfo.md`` sections 4.0-4.5 and 7 (no agent2d / librcsc code). The same
functions serve the controlled agents (``actions.py``) and the scripted players (``npc.py``).

Calling convention (every behaviour)::

    cmd = behaviour(ctx, i, *args)          # -> BodyCmd(kind, power, angle, ok), scalars

``ctx`` is a :class:`SkillContext` (the world, the parameters, the static layout as arrays and the
per-cycle precomputations such as the intercept table), ``i`` the player's slot (a Python int or a
traced int32, so callers can ``jax.vmap`` over players). Targets passed in (MOVE_TO, KICK_TO,
DRIBBLE_TO) are **world-frame metres**; teammate / opponent arguments (PASS, MARK_PLAYER) are
**slots**. Internally every behaviour works in the player's **own frame** (spec section 0: the
defense rotated by 180 degrees, so the goal it defends is at x' = -52.5 and the one a player
attacks is at x' = +52.5). Commands are relative to the body (dash / kick / tackle / catch
directions) or a turn moment, so they need no conversion back. ``BodyCmd.angle`` is in **degrees**
(as :class:`physics.Commands` takes it), ``BodyCmd.ok`` is HFO's success value of spec 4.5 (the
"last action success" feature). Units: metres, cycles, m/cycle, radians inside.

Performance notes (everything runs for every player under ``vmap``; see ``npc.py``):

* the intercept table (:func:`SkillContext.create`: reach cycles of every player to the predicted
  ball path, ``K_REACH`` steps) is computed once per game and shared by MOVE, INTERCEPT, the goalie
  and the formations;
* the planners (:func:`shot_plan`, :func:`pass_candidates`, :func:`dribble_search`,
  :func:`self_pass_search`) are dense array programs with fixed sizes (25 targets x 6 speeds x
  ``N_PATH`` steps x players for a shot) and are meant to run for ONE player per game; pass
  ``side=+1`` / ``side=-1`` (static) when the team of ``i`` is known statically to restrict the
  opponent / teammate sets to that team's slots.

Simplifications against agent2d (documented choices; constants were set from the spec and then
frozen, never tuned towards any measured result):

* go_to aims the player's inertia *stopping point* (position + v / (1 - decay)) at the target and
  dashes with the power that puts it there (at most ``power``); it turns when the body is off by
  more than max(12 deg, asin(dir_thr / dist)); a back dash replaces the turn only where asked
  (``back_ok``, the goalie); no side / 45-degree dashes.
* reach estimates (intercept table, path checks): the linear motion model of the physics spec
  (drift of the current velocity plus n full-power dashes from rest along the straight line) with
  0-3 turns counted from the inertia limits 180 / (1 + inertia |v|) of successive turns; no
  stamina, no noise, no reaction delay for opponents. intercept() heads with the tolerance the
  table assumed (asin(control radius / distance)), so plan and execution agree.
* smart_kick: one kick, else a two-kick plan over 24 intermediate ball spots in the kickable area;
  no three-kick plans (so from a ball at rest the fastest shot is about 2.6-2.8 m/cycle, where
  agent2d reaches 3.0). If neither reaches ``speed_thr`` it makes the best preparatory kick and
  reports failure (agent2d holds the ball and reports failure too).
* the action-chain search of agent2d has depth 1 here (passes, short dribbles and self passes are
  scored with the field evaluation E of their end state; no crosses, no second actions).
* shot safety (spec 4.3): the goalie / field opponents may not reach the ball (radius 1.2 m catch
  inside the penalty area else 1.085 m kick, +0.15 m) before it crosses the line; "never
  reaches" = the same test with one extra cycle for the opponent.
* hand-coded agents follow the spec's summary (section 7.4), see ``npc.py``.
"""
from __future__ import annotations

import math
from typing import Any, Tuple

import jax
import jax.numpy as jnp
import numpy as np
from flax import struct

from jaxsoccer import field
from jaxsoccer import physics as ph
from jaxsoccer.vecmath import deg2rad, polar, rad2deg, rotate, safe_atan2, safe_norm, safe_unit, vec_angle, wrap_angle

# ------------------------------------------------------------------------------------ constants

K_REACH = 40  # cycles of predicted ball path in the intercept table
N_PATH = 30  # steps checked along a shot / pass / self-pass path
HFO_KICK_BUFFER = 0.055  # HFO's kickable test: kickable_area - 0.055 = 1.03 m
GOAL_X = field.HALF_LENGTH
GOAL_HW = field.GOAL_HALF_WIDTH
PEN_X = field.HALF_LENGTH - field.PENALTY_AREA_LENGTH  # 36.0
PEN_HW = field.PENALTY_AREA_HALF_WIDTH  # 20.16
COS12 = math.cos(math.radians(12.0))
CATCH_AIM_DEG = math.degrees(math.atan2(0.5, 1.2))  # 22.62: ball on the diagonal of the catch area
SHOT_TARGETS = 25
SHOT_SPEEDS = 6
SHOT_BUFFER = 0.15
NPC_SHOOT_DIST = 30.0  # agent2d shoots automatically only within 30 m of the goal centre
TACKLE_PROB_MOVE = 0.8
PASS_END_DIRECT, PASS_END_LEAD, PASS_END_THROUGH = 1.5, 1.0, 0.8
SHOOTABLE_DIST = 17.0
BIG = 1e9

# Behaviour ids of the high-level behaviours (the HFO action ids of spec section 4, plus seed 001's
# thesis behaviours), for callers that dispatch by id.
MOVE, SHOOT, PASS, DRIBBLE, CATCH, NOOP = 8, 9, 10, 11, 12, 13
REDUCE_ANGLE_TO_GOAL, MARK_PLAYER, DEFEND_GOAL, GO_TO_BALL, REORIENT = 15, 16, 17, 18, 19
KICK_TO, MOVE_TO, DRIBBLE_TO, INTERCEPT = 4, 5, 6, 7
GO_TO_BALL_THESIS, DEFEND_GOAL_THESIS, BLOCK = 20, 21, 22


def _f(x, dt=None):
    return jnp.asarray(x, dt if dt is not None else jnp.zeros(()).dtype if jax.config.jax_enable_x64 else jnp.float32)


# ------------------------------------------------------------------------------------ BodyCmd


@struct.dataclass
class BodyCmd:
    """One body command of one player (scalars; a batch has leading axes).

    ``kind``: physics.NONE / DASH / TURN / KICK / TACKLE / CATCH (int32); ``power``: dash or kick
    power; ``angle``: degrees (dash direction, turn moment, kick / tackle / catch direction, all
    relative to the body as the server takes them); ``ok``: the behaviour's success value (spec 4.5).
    """

    kind: jax.Array
    power: jax.Array
    angle: jax.Array
    ok: jax.Array

    @staticmethod
    def make(kind, power=0.0, angle=0.0, ok=True, dtype=None):
        p = jnp.asarray(power)
        dt = dtype if dtype is not None else (p.dtype if jnp.issubdtype(p.dtype, jnp.floating) else _f(0.0).dtype)
        return BodyCmd(kind=jnp.asarray(kind, jnp.int32), power=jnp.asarray(power, dt), angle=jnp.asarray(angle, dt), ok=jnp.asarray(ok, bool))


def cmd_none(ok=False, dtype=None):
    """No body command (HFO's client sends the placeholder ``(turn 0)``, which changes nothing)."""
    return BodyCmd.make(ph.NONE, 0.0, 0.0, ok, dtype)


def cmd_dash(power, direction=0.0, ok=True):
    power = jnp.asarray(power)
    return BodyCmd.make(ph.DASH, power, jnp.asarray(direction, power.dtype), ok, power.dtype)


def cmd_turn(moment_deg, ok=True):
    m = jnp.asarray(moment_deg)
    return BodyCmd.make(ph.TURN, jnp.zeros_like(m), m, ok, m.dtype)


def cmd_kick(power, direction_deg, ok=True):
    power = jnp.asarray(power)
    return BodyCmd.make(ph.KICK, power, jnp.asarray(direction_deg, power.dtype), ok, power.dtype)


def cmd_tackle(direction_deg, ok=True):
    d = jnp.asarray(direction_deg)
    return BodyCmd.make(ph.TACKLE, jnp.zeros_like(d), d, ok, d.dtype)


def cmd_catch(direction_deg, ok=True):
    d = jnp.asarray(direction_deg)
    return BodyCmd.make(ph.CATCH, jnp.zeros_like(d), d, ok, d.dtype)


def select(cond, a: BodyCmd, b: BodyCmd) -> BodyCmd:
    """``a`` where ``cond`` else ``b`` (leaf-wise ``jnp.where``)."""
    return jax.tree_util.tree_map(lambda x, y: jnp.where(cond, x, y), a, b)


def first_of(pairs, default: BodyCmd) -> BodyCmd:
    """The command of the first (condition, command) pair whose condition holds, else ``default``."""
    out = default
    for c, cmd in reversed(list(pairs)):
        out = select(c, cmd, out)
    return out


def with_ok(cmd: BodyCmd, ok) -> BodyCmd:
    return cmd.replace(ok=jnp.asarray(ok, bool))


def to_commands(cmds: BodyCmd, dtype=None) -> ph.Commands:
    """A (P,) BodyCmd batch -> physics.Commands for one cycle."""
    return ph.Commands.make(cmds.kind, cmds.power, cmds.angle, dtype=dtype if dtype is not None else cmds.power.dtype)


# ------------------------------------------------------------------------------------ context


@struct.dataclass
class Frame:
    """The world seen in one team's own frame (offense: unchanged; defense: rotated 180 deg)."""

    pos: jax.Array  # (P, 2)
    vel: jax.Array  # (P, 2)
    body: jax.Array  # (P,) radians
    ball_pos: jax.Array  # (2,)
    ball_vel: jax.Array  # (2,)
    ball_path: jax.Array  # (K_REACH, 2) predicted free ball positions 0..K-1 cycles ahead
    sign: jax.Array  # () +1 offense frame, -1 defense frame


def _frame(world: ph.World, path, s: float) -> Frame:
    dt = world.pos.dtype
    body = world.body if s > 0 else wrap_angle(world.body + jnp.pi)
    return Frame(pos=world.pos * s, vel=world.vel * s, body=body, ball_pos=world.ball_pos * s, ball_vel=world.ball_vel * s, ball_path=path * s, sign=jnp.asarray(s, dt))


def _pp(x, P, dt):
    return jnp.broadcast_to(jnp.asarray(x, dt), (P,))


@struct.dataclass
class SkillContext:
    """Everything a behaviour needs for one game and one cycle (a pytree; static slot tuples).

    Per-player arrays are (P,) in slot order. ``reach`` is the intercept-table estimate (cycles a
    player needs to control the free-rolling ball, ``K_REACH`` when not within the horizon) and
    ``reach_pt`` the ball position there (world frame; only ball positions on the pitch count).
    ``kickable`` is HFO's 1.03 m test, ``srv_kickable`` the server's kickable area. ``memory`` is
    EnvState.npc_memory.
    """

    world: ph.World
    params: Any
    side: jax.Array
    unum: jax.Array
    goalie: jax.Array
    npc: jax.Array
    views: Frame  # leading axis 2: [offense frame, defense frame]
    acc: jax.Array  # full-power dash acceleration (m/cycle^2) incl. effort
    decay: jax.Array
    inertia: jax.Array
    kick_area: jax.Array
    psize: jax.Array
    kpr: jax.Array
    kmargin: jax.Array
    ball_dist: jax.Array
    kickable: jax.Array
    srv_kickable: jax.Array
    frozen: jax.Array
    reach: jax.Array
    reach_pt: jax.Array
    memory: jax.Array
    offense_slots: Tuple[int, ...] = struct.field(pytree_node=False, default=())
    defense_slots: Tuple[int, ...] = struct.field(pytree_node=False, default=())
    goalie_slot: int = struct.field(pytree_node=False, default=-1)

    @classmethod
    def create(cls, world: ph.World, params, layout, memory=None) -> "SkillContext":
        """Build the context for ``world`` (global frame) with EnvParams ``params`` and the static
        ``layout`` (params.Layout). Computes both team frames and the intercept table."""
        return make_context(world, params, layout, memory)

    @property
    def num_players(self) -> int:
        return self.world.num_players

    @property
    def pp(self) -> ph.PhysicsParams:
        return self.params.physics if hasattr(self.params, "physics") else self.params

    def frame(self, i) -> Frame:
        """Own-frame view of player ``i``'s team."""
        t = (self.side[i] < 0).astype(jnp.int32)
        return jax.tree_util.tree_map(lambda a: a[t], self.views)


def ball_path(ball_pos, ball_vel, n, decay):
    """Free-rolling ball positions after ``n`` cycles (``n`` any shape): b + v (1 - d^n) / (1 - d)."""
    n = jnp.asarray(n, ball_pos.dtype)
    f = (1.0 - decay ** n) / (1.0 - decay)
    return ball_pos + ball_vel * f[..., None]


def make_context(world: ph.World, params, layout, memory=None) -> SkillContext:
    pp = params.physics if hasattr(params, "physics") else params
    side, unum, goalie, is_agent = layout.arrays()
    P = world.num_players
    dt = world.pos.dtype
    side = jnp.asarray(side, jnp.int32)
    goalie_a = jnp.asarray(goalie, bool)
    path = ball_path(world.ball_pos, world.ball_vel, jnp.arange(K_REACH), pp.ball_decay)  # (K, 2)
    views = jax.tree_util.tree_map(lambda a, b: jnp.stack([a, b]), _frame(world, path, 1.0), _frame(world, path, -1.0))
    acc = _pp(pp.dash_power_rate, P, dt) * pp.max_dash_power * world.effort
    decay = _pp(pp.player_decay, P, dt)
    inertia = _pp(pp.inertia_moment, P, dt)
    psize = _pp(pp.player_size, P, dt)
    kmargin = _pp(pp.kickable_margin, P, dt)
    kick_area = psize + pp.ball_size + kmargin
    kpr = _pp(pp.kick_power_rate, P, dt)
    bd = safe_norm(world.ball_pos[None, :] - world.pos)
    kickable = world.enabled & (bd <= kick_area - HFO_KICK_BUFFER)
    srv_kick = world.enabled & (bd < kick_area)
    frozen = (world.tackle_cycles > 0) | (world.foul_charge_cycles > 0)
    # intercept table: every player against the predicted free ball path (frame-invariant)
    kin = Kin.create(world.pos, world.vel, world.body, acc, decay, inertia, back_ok=goalie_a)
    own_pts = path[:, None, :] * side[None, :, None].astype(dt)  # (K, P, 2) in each player's own frame
    in_own_pen = (own_pts[..., 0] <= -PEN_X) & (jnp.abs(own_pts[..., 1]) <= PEN_HW)
    radius = jnp.where(goalie_a[None, :] & in_own_pen, catch_reach(pp), (kick_area - HFO_KICK_BUFFER)[None, :])
    ok = reach_ok(kin, path[:, None, :], jnp.arange(K_REACH, dtype=dt)[:, None], radius)  # (K, P)
    # only ball positions on the pitch count (a ball over a line has left play: goal / out)
    on_pitch = (jnp.abs(path[:, 0]) <= field.HALF_LENGTH) & (jnp.abs(path[:, 1]) <= field.HALF_WIDTH)
    on_pitch = jnp.cumprod(on_pitch.astype(jnp.int32)) > 0  # once out, out (straight path)
    ok = ok & world.enabled[None, :] & on_pitch[:, None]
    reach = jnp.where(jnp.any(ok, 0), jnp.argmax(ok, 0), K_REACH).astype(jnp.int32)
    reach_pt = path[jnp.minimum(reach, K_REACH - 1)]
    mem = jnp.zeros((P, 4), dt) if memory is None else memory
    return SkillContext(
        world=world,
        params=params,
        side=side,
        unum=jnp.asarray(unum, jnp.int32),
        goalie=goalie_a,
        npc=~jnp.asarray(is_agent, bool),
        views=views,
        acc=acc,
        decay=decay,
        inertia=inertia,
        kick_area=kick_area,
        psize=psize,
        kpr=kpr,
        kmargin=kmargin,
        ball_dist=bd,
        kickable=kickable,
        srv_kickable=srv_kick,
        frozen=frozen,
        reach=reach,
        reach_pt=reach_pt,
        memory=mem,
        offense_slots=tuple(layout.offense_slots),
        defense_slots=tuple(layout.defense_slots),
        goalie_slot=int(layout.goalie_slot),
    )


def catch_reach(pp):
    """Distance (m) at which the scripted goalie catches: the catch area's diagonal minus 0.05."""
    return jnp.sqrt(pp.catchable_area_l ** 2 + (pp.catchable_area_w / 2) ** 2) - 0.05


# ------------------------------------------------------------------------------------ kinematics


@struct.dataclass
class Kin:
    """Motion model of Q players (own or global frame, consistently)."""

    pos: jax.Array  # (Q, 2)
    vel: jax.Array  # (Q, 2)
    ub: jax.Array  # (Q, 2) body direction
    acc: jax.Array  # (Q,) full-power dash acceleration
    decay: jax.Array  # (Q,)
    cos_mt: jax.Array  # (Q,) cos of the largest first turn at the current speed (-1: any angle)
    cos_mt2: jax.Array  # (Q,) cos of the largest angle two turns cover (the second at speed x decay)
    back_ok: jax.Array  # (Q,) may dash backwards instead of turning

    @classmethod
    def create(cls, pos, vel, body, acc, decay, inertia, back_ok=None):
        speed = safe_norm(vel)
        mt = jnp.pi / (1.0 + inertia * speed)
        mt2 = mt + jnp.pi / (1.0 + inertia * speed * decay)
        cos_mt = jnp.where(mt >= jnp.pi, -1.0, jnp.cos(jnp.minimum(mt, jnp.pi)))
        cos_mt2 = jnp.where(mt2 >= jnp.pi, -1.0, jnp.cos(jnp.minimum(mt2, jnp.pi)))
        bo = jnp.zeros(body.shape, bool) if back_ok is None else jnp.broadcast_to(back_ok, body.shape)
        return cls(pos=pos, vel=vel, ub=polar(jnp.ones_like(body), body), acc=acc, decay=decay, cos_mt=cos_mt, cos_mt2=cos_mt2, back_ok=bo)


def dash_dist(acc, decay, m):
    """Distance covered by ``m`` (>= 0, float) full dashes from rest (linear dynamics, exact)."""
    m = jnp.maximum(m, 0.0)
    return acc / (1.0 - decay) * (m - decay * (1.0 - decay ** m) / (1.0 - decay))


def reach_ok(kin: Kin, pts, n, radius, extra=0.0):
    """Can each player get within ``radius`` of the point ``pts`` within ``n`` cycles?

    ``pts`` (..., 2) broadcast against the player axis: pass (..., 1, 2) or (..., Q, 2); ``n``
    (cycles, float) broadcastable to (..., Q); ``radius`` broadcastable to (..., Q); ``extra``
    cycles added to the player's time (negative: the player starts later). Returns (..., Q) bool.
    Model: drift of the current velocity over n cycles plus (n - turns) full dashes along the line
    to the point; turns = 0 if the body already points within max(12 deg, asin(r / d)) of it (or
    of its reverse where back dashes are allowed), 1 if within the first turn's inertia limit
    180 / (1 + inertia |v|), 2 if within that plus the second turn's limit (at speed |v| decay),
    else 3. (Written component-wise: reductions over a size-2 axis break XLA's CPU fusion.)
    """
    n = jnp.asarray(n, kin.pos.dtype)
    m = n + extra
    dn = kin.decay ** jnp.maximum(n, 0.0)
    fd = (1.0 - dn) / (1.0 - kin.decay)
    rx = pts[..., 0] - (kin.pos[:, 0] + kin.vel[:, 0] * fd)
    ry = pts[..., 1] - (kin.pos[:, 1] + kin.vel[:, 1] * fd)
    d2 = rx * rx + ry * ry
    dist = jnp.sqrt(jnp.maximum(d2, 1e-12))
    dot = rx * kin.ub[:, 0] + ry * kin.ub[:, 1]
    need = dist - radius
    lim = jnp.minimum(COS12 * dist, jnp.sqrt(jnp.maximum(d2 - radius * radius, 0.0)))
    no_turn = (dot >= lim) | (kin.back_ok & (-dot >= lim))
    one_turn = dot >= dist * kin.cos_mt
    two_turn = dot >= dist * kin.cos_mt2
    dd = lambda k: dash_dist(kin.acc, kin.decay, m - k)
    avail = jnp.where(no_turn, dd(0.0), jnp.where(one_turn, dd(1.0), jnp.where(two_turn, dd(2.0), dd(3.0))))
    return (need <= avail) & (m >= 0)


def _kin_of(ctx: SkillContext, fr: Frame, idx):
    return Kin.create(fr.pos[idx], fr.vel[idx], fr.body[idx], ctx.acc[idx], ctx.decay[idx], ctx.inertia[idx], back_ok=ctx.goalie[idx])


def _team_sets(ctx: SkillContext, i, side=None):
    """(mate slots, mate valid, opp slots, opp valid) for player i. With a static ``side`` the slot
    sets are that team's / the other team's slots (static); otherwise (or when a set would be
    empty) all P slots with masks."""
    w = ctx.world
    mine = ctx.offense_slots if side is not None and side > 0 else ctx.defense_slots
    other = ctx.defense_slots if side is not None and side > 0 else ctx.offense_slots
    if side is not None and len(mine) > 1 and len(other) > 0:
        mi = jnp.asarray(np.array(mine, np.int32))
        oi = jnp.asarray(np.array(other, np.int32))
        return mi, w.enabled[mi] & (mi != i), oi, w.enabled[oi]
    P = ctx.num_players
    idx = jnp.arange(P)
    same = ctx.side == ctx.side[i]
    return idx, w.enabled & same & (idx != i), idx, w.enabled & ~same


# ------------------------------------------------------------------------------------ primitives


def _self(ctx, i):
    fr = ctx.frame(i)
    return fr, fr.pos[i], fr.vel[i], fr.body[i]


def turn_cmd(ctx, i, rel_angle, ok=True):
    """TURN by ``rel_angle`` (radians) compensating the inertia (moment clipped to +-180 deg)."""
    speed = safe_norm(ctx.world.vel[i])
    moment = jnp.clip(rad2deg(rel_angle) * (1.0 + ctx.inertia[i] * speed), ctx.pp.minmoment, ctx.pp.maxmoment)
    return cmd_turn(moment, ok)


def turn_to_point(ctx, i, target_own, ok=True):
    fr, p, v, body = _self(ctx, i)
    return turn_cmd(ctx, i, wrap_angle(vec_angle(target_own - (p + v)) - body), ok)


def _dash_signed(ctx, power):
    """A forward (power > 0) or backward dash; backward as negative power where the server allows
    it (v15), else as a dash towards 180 deg (v19)."""
    neg_ok = jnp.asarray(ctx.pp.min_dash_power) < 0
    back = power < 0
    return cmd_dash(jnp.where(back & ~neg_ok, -power, power), jnp.where(back & ~neg_ok, 180.0, 0.0).astype(power.dtype))


def go_to(ctx, i, target_own, thr, power, back_ok=False, dir_thr=None):
    """Spec 4.1 go_to: no command (ok False) if the inertia stopping point is within ``thr`` (m) of
    ``target_own`` (own frame); else TURN towards it when the body is off by more than
    max(12 deg, asin(dir_thr / dist)) (``dir_thr`` defaults to ``thr``), else DASH with the power
    that puts the stopping point on the target (capped at ``power``). ``back_ok``: dash backwards
    when the target is behind within that tolerance."""
    fr, p, v, body = _self(ctx, i)
    d = ctx.decay[i]
    q = p + v / (1.0 - d)
    err = target_own - q
    dist = safe_norm(err)
    arrived = dist <= thr
    ang = wrap_angle(vec_angle(err) - body)
    dthr = thr if dir_thr is None else dir_thr
    tol = jnp.maximum(deg2rad(12.0), jnp.arcsin(jnp.clip(dthr / jnp.maximum(dist, 1e-6), 0.0, 1.0)))
    back = jnp.asarray(back_ok) & (jnp.abs(ang) > jnp.pi - tol)
    need_turn = (jnp.abs(ang) > tol) & ~back
    ub = polar(jnp.ones_like(body), body)
    a_along = jnp.dot(err, ub) * (1.0 - d)
    pw = jnp.clip(a_along / jnp.maximum(ctx.acc[i] / ctx.pp.max_dash_power, 1e-6), -power, power)
    dash = _dash_signed(ctx, pw)
    return first_of([(arrived, cmd_none(False, p.dtype)), (need_turn, turn_cmd(ctx, i, ang))], dash)


def kick_rate(ctx, i, fr=None):
    """(rate per power unit, largest acceleration) of a kick now (spec physics 7.1); 0 if the ball
    is not within the server's kickable area."""
    fr = ctx.frame(i) if fr is None else fr
    pp = ctx.pp
    r = fr.ball_pos - fr.pos[i]
    dist = safe_norm(r)
    dir_diff = jnp.abs(wrap_angle(vec_angle(r) - fr.body[i]))
    dist_ball = dist - ctx.psize[i] - pp.ball_size
    rate = ctx.kpr[i] * (1.0 - 0.25 * dir_diff / jnp.pi - 0.25 * dist_ball / ctx.kmargin[i])
    rate = jnp.where(dist <= ctx.kick_area[i], jnp.maximum(rate, 0.0), 0.0)
    return rate, jnp.minimum(pp.maxpower * rate, pp.ball_accel_max)


def kick_accel_cmd(ctx, i, accel_own, ok=True, fr=None):
    """KICK producing the ball acceleration ``accel_own`` (own frame, m/cycle^2), power clipped."""
    fr = ctx.frame(i) if fr is None else fr
    rate, _ = kick_rate(ctx, i, fr)
    power = jnp.clip(safe_norm(accel_own) / jnp.maximum(rate, 1e-6), 0.0, ctx.pp.maxpower)
    return cmd_kick(power, rad2deg(wrap_angle(vec_angle(accel_own) - fr.body[i])), ok)


def max_speed_along(vb, u, amax, smax):
    """Largest s with |s u - vb| <= amax (the kick can give the ball velocity s u), capped at smax;
    0 when the direction is unreachable. Broadcasts over leading axes of ``u`` / ``amax``."""
    vu = jnp.sum(vb * u, -1)
    disc = amax ** 2 - jnp.sum(vb * vb, -1) + vu ** 2
    s = vu + jnp.sqrt(jnp.maximum(disc, 0.0))
    return jnp.where(disc >= 0, jnp.clip(s, 0.0, smax), 0.0)


# 2-kick plan: intermediate ball spots in the kicker's body frame at the next cycle
_R2 = np.array([0.5, 0.7, 0.9])
_A2 = np.deg2rad(np.arange(8) * 45.0 - 180.0)
_SPOTS = np.stack(np.meshgrid(_R2, _A2, indexing="ij"), -1).reshape(-1, 2)  # (24, 2) radius, angle


def smart_kick(ctx, i, target_world, speed, speed_thr, max_kicks=3):
    """Spec 4.1 smart_kick (see :func:`smart_kick_info`)."""
    return smart_kick_info(ctx, i, target_world, speed, speed_thr, max_kicks)[0]


def smart_kick_info(ctx, i, target_world, speed, speed_thr, max_kicks=3):
    """(command, two_kick) of spec 4.1 smart_kick towards ``target_world`` (world frame, m) with first speed ``speed``
    (m/cycle, capped at ball_speed_max), successful if at least ``speed_thr`` is reached within
    ``max_kicks`` kicks. One kick when it suffices (its own maximum counts if >= speed_thr), else
    the first kick of the best two-kick plan; otherwise the best preparatory kick with ok False.
    No command (ok False) when the ball is not kickable (HFO's 1.03 m test). ``two_kick`` says
    the command is the first of a two-kick plan (callers that keep intentions, like the scripted
    players, then execute the second kick next cycle without re-planning)."""
    fr, p, v, body = _self(ctx, i)
    pp = ctx.pp
    tgt = target_world * fr.sign
    b, vb = fr.ball_pos, fr.ball_vel
    u = safe_unit(tgt - b)
    smax = jnp.asarray(pp.ball_speed_max, b.dtype)
    speed = jnp.minimum(jnp.asarray(speed, b.dtype), smax)
    rate, amax = kick_rate(ctx, i, fr)
    s1 = max_speed_along(vb, u, amax, smax)
    one_ok = s1 >= speed_thr
    a1 = jnp.minimum(speed, s1) * u - vb
    # two kicks: first kick puts the ball at spot c (after the step), second kick from there
    p1 = p + v
    rad, ang = jnp.asarray(_SPOTS[:, 0], b.dtype), jnp.asarray(_SPOTS[:, 1], b.dtype)
    c = p1 + polar(rad, body + ang)  # (24, 2)
    a_first = c - b - vb
    first_ok = safe_norm(a_first) <= amax
    w1 = (c - b) * pp.ball_decay
    rate2 = ctx.kpr[i] * (1.0 - 0.25 * jnp.abs(ang) / jnp.pi - 0.25 * (rad - ctx.psize[i] - pp.ball_size) / ctx.kmargin[i])
    amax2 = jnp.minimum(pp.maxpower * rate2, pp.ball_accel_max)
    s2 = max_speed_along(w1, u, amax2, smax)
    s2 = jnp.where(first_ok & (safe_norm(c - b) <= smax), s2, 0.0)
    score2 = jnp.minimum(s2, speed) - 0.01 * safe_norm(a_first)
    g = jnp.argmax(score2)
    two_ok = (max_kicks >= 2) & (s2[g] >= speed_thr)
    kickable = ctx.kickable[i]
    cmd1 = kick_accel_cmd(ctx, i, a1, True, fr)
    cmd2 = kick_accel_cmd(ctx, i, a_first[g], True, fr)
    prep_ok = (max_kicks >= 2) & (s2[g] > s1)
    fallback = select(prep_ok, with_ok(cmd2, False), with_ok(cmd1, False))
    out = first_of([(~kickable, cmd_none(False, b.dtype)), (one_ok, cmd1), (two_ok, cmd2)], fallback)
    two = kickable & ~one_ok & (two_ok | prep_ok)
    return out, two


def control_radius(ctx, i, pt_own):
    """The radius the intercept table uses for player i at ``pt_own``: the goalie's catch reach
    inside the penalty area it defends, else HFO's kickable distance (1.03 m)."""
    in_pen = (pt_own[0] <= -PEN_X) & (jnp.abs(pt_own[1]) <= PEN_HW)
    return jnp.where(ctx.goalie[i] & in_pen, catch_reach(ctx.pp), ctx.kick_area[i] - HFO_KICK_BUFFER)


def intercept(ctx, i, thr=0.5, power=None):
    """Spec 4.1 intercept: go to the predicted ball position at the first cycle the player can
    reach it (the intercept table), full power, heading within the tolerance the table assumed
    (asin(control radius / distance)); when already there, face the ball. No command (ok False)
    when the ball is kickable."""
    fr, p, v, body = _self(ctx, i)
    pw = ctx.pp.max_dash_power if power is None else power
    tgt = ctx.reach_pt[i] * fr.sign
    g = go_to(ctx, i, tgt, thr, pw, back_ok=ctx.goalie[i], dir_thr=control_radius(ctx, i, tgt))
    face = turn_to_point(ctx, i, fr.ball_pos, True)
    out = select(g.ok, g, face)
    return select(ctx.kickable[i], cmd_none(False, p.dtype), out)


def team_reach(ctx, i):
    """(self_min, mate_min, opp_min): intercept-table cycles of player i, its fastest teammate and
    the fastest opponent (``K_REACH`` when nobody)."""
    P = ctx.num_players
    idx = jnp.arange(P)
    same = ctx.side == ctx.side[i]
    en = ctx.world.enabled
    r = ctx.reach
    mate = jnp.min(jnp.where(same & (idx != i) & en, r, K_REACH))
    opp = jnp.min(jnp.where(~same & en, r, K_REACH))
    return r[i], mate, opp


# ------------------------------------------------------------------------------------ evaluation


def field_eval(pts, opp_pos, opp_valid, opp_goalie, holder_self, catch_r=1.2, kick_r=1.085):
    """Spec 4.3 field evaluation E of states with the ball at ``pts`` (M, 2) (own frame):
    x + max(0, 40 - |ball - (52.5, 0)|) + 1e6 [shootable] (+ 5e5 more if the holder is self).
    Shootable: within 17 m of the goal centre and some direction to the goal (9 directions between
    the posts inset 0.5 m) at least 20 deg (15 deg for others) from every opponent within 20 m
    after subtracting its hide angle asin(r / d) (r: catch radius for a goalie, else kickable).
    Angles are compared through cosines (no atan2 / asin in the (M, 9, O) part).
    Returns (E (M,), shootable (M,))."""
    dt = pts.dtype
    goal = jnp.asarray([GOAL_X, 0.0], dt)
    dg = safe_norm(pts - goal)
    e = pts[:, 0] + jnp.maximum(0.0, 40.0 - dg)
    gy = jnp.linspace(-GOAL_HW + 0.5, GOAL_HW - 0.5, 9).astype(dt)
    gx = GOAL_X - pts[:, 0:1]  # (M, 1)
    gyy = gy[None, :] - pts[:, 1:2]  # (M, 9)
    gn = jnp.sqrt(gx * gx + gyy * gyy)
    ux, uy = gx / gn, gyy / gn  # (M, 9)
    ox = opp_pos[None, :, 0] - pts[:, 0:1]  # (M, O)
    oy = opp_pos[None, :, 1] - pts[:, 1:2]
    od = jnp.sqrt(jnp.maximum(ox * ox + oy * oy, 1e-12))
    vx, vy = ox / od, oy / od
    r = jnp.where(opp_goalie, catch_r, kick_r)[None, :]
    sh = jnp.clip(r / od, 0.0, 1.0)  # sin(hide)
    ch = jnp.sqrt(1.0 - sh * sh)
    thr = jnp.where(holder_self, deg2rad(20.0), deg2rad(15.0))[:, None]  # (M, 1)
    # |angle(goal dir) - angle(opp)| >= thr + hide  <=>  cos(diff) <= cos(thr + hide)
    lim_ang = thr + jnp.arcsin(sh)  # (M, O): small array
    cos_lim = jnp.where(lim_ang >= jnp.pi, -1.0, jnp.cos(jnp.minimum(lim_ang, jnp.pi)))
    del ch
    cosd = ux[:, :, None] * vx[:, None, :] + uy[:, :, None] * vy[:, None, :]  # (M, 9, O)
    near = opp_valid[None, :] & (od < 20.0)
    clear = jnp.all(~near[:, None, :] | (cosd <= cos_lim[:, None, :]), -1)  # (M, 9)
    shootable = (dg <= SHOOTABLE_DIST) & jnp.any(clear, -1)
    return e + jnp.where(shootable, 1e6 + jnp.where(holder_self, 5e5, 0.0), 0.0), shootable


def _in_area(pts, sign, margin):
    """Ball inside the HFO area of the own frame (offense x in [0, 52.5], defense [-52.5, 0])."""
    lo = jnp.where(sign > 0, 0.0, -field.HALF_LENGTH) + margin
    hi = jnp.where(sign > 0, field.HALF_LENGTH, 0.0) - margin
    return (pts[..., 0] >= lo) & (pts[..., 0] <= hi) & (jnp.abs(pts[..., 1]) <= field.HALF_WIDTH - margin)


def ray_reach(kin: Kin, q_valid, q_goalie, origin, u, t, n, step_mask, kick_r, catch_r, buffer, extras=(0.0,)):
    """Reach test along straight ball paths (dense, the planners' inner loop).

    Paths start at ``origin`` (2,) along unit directions ``u`` (J, 2); the ball has travelled
    ``t`` (J, S, N) metres at the steps ``n`` (N,) (cycles after the kick, >= 1); ``step_mask``
    (J, S, N) selects the steps that count. Players: ``kin`` (Q), ``q_valid`` / ``q_goalie`` (Q,).
    Radius: ``catch_r`` for a goalie inside the penalty area it defends (own frame x >= 36,
    |y| <= 20.16), else ``kick_r`` (Q,), plus ``buffer``. Returns, for every entry of ``extras``
    (cycles added to the players' time, >= 0), (goalie_reaches (J, S), field_reaches (J, S)).

    The model is exactly that of :func:`reach_ok`, rewritten for speed: the players' drift is
    projected on each direction once (Q, N, J); in the (Q, N, S, J) part every turn level k is
    "inside its cone and inside the disc of radius r + dash_dist(n - k)", all tested on squared
    quantities (no square roots, no divisions), so XLA fuses it into few loops.

    Layout (performance): the big part is laid out (Q, N, S, J) with the path axis J minor, so
    XLA's CPU loops vectorise along J, and the per-(player, step) tables (drift, dash distances:
    powers) are materialised once (``lax.optimization_barrier``) instead of being recomputed
    inside the big fused loop for every path. Element for element the arithmetic is unchanged
    (bit-identical results; tests/test_perf_equivalence.py compares with the original layout).
    """
    dn = kin.decay[:, None] ** n[None, :]  # (Q, N)
    fd = (1.0 - dn) / (1.0 - kin.decay)[:, None]
    Dx = kin.pos[:, 0][:, None] + kin.vel[:, 0][:, None] * fd - origin[0]  # (Q, N)
    Dy = kin.pos[:, 1][:, None] + kin.vel[:, 1][:, None] * fd - origin[1]
    ux, uy = u[:, 0], u[:, 1]  # (J,)
    a = ux[None, None, :] * Dx[..., None] + uy[None, None, :] * Dy[..., None]  # (Q, N, J) along-ray coordinate of the drift point
    h2 = jnp.maximum((Dx * Dx + Dy * Dy)[..., None] - a * a, 0.0)
    ubx, uby = kin.ub[:, 0], kin.ub[:, 1]
    e = ux[None, :] * ubx[:, None] + uy[None, :] * uby[:, None]  # (Q, J)
    f = Dx * ubx[:, None] + Dy * uby[:, None]  # (Q, N)
    r_out = jnp.broadcast_to(kick_r + buffer, q_valid.shape)
    r_pen = jnp.where(q_goalie, catch_r + buffer, r_out)
    tables = []
    for x in extras:
        m = n[None, :] + x  # (1, N)
        dd = [dash_dist(kin.acc[:, None], kin.decay[:, None], m - k) for k in (0.0, 1.0, 2.0, 3.0)]  # (Q, N)
        tables.append([(((r_pen[:, None] + y) ** 2), ((r_out[:, None] + y) ** 2)) for y in dd])
    a, h2, e, f, tables = jax.lax.optimization_barrier((a, h2, e, f, tables))
    T = jnp.transpose(t, (2, 1, 0))[None]  # (1, N, S, J)
    dtv = T - a[:, :, None, :]
    d2 = dtv * dtv + h2[:, :, None, :]
    dot = T * e[:, None, None, :] - f[:, :, None, None]
    dot2 = dot * dot
    fwd = dot >= 0.0
    px = origin[0] + ux * T
    py = origin[1] + uy * T
    c4 = lambda v: v[:, None, None, None]
    pen = c4(q_goalie) & ((px >= PEN_X) & (jnp.abs(py) <= PEN_HW))  # (Q, N, S, J)
    r2 = jnp.where(pen, c4(r_pen * r_pen), c4(r_out * r_out))
    # turn levels: 0 within max(12 deg, asin(r / d)) of the body (or its reverse with back dashes)
    c0 = (fwd | c4(kin.back_ok)) & ((dot2 >= (COS12 * COS12) * d2) | (dot2 >= d2 - r2))

    def within(cm):  # angle <= acos(cm)  <=>  dot >= |rel| cm
        cm = c4(cm)
        c2 = cm * cm
        return jnp.where(cm >= 0.0, fwd & (dot2 >= c2 * d2), fwd | (dot2 <= c2 * d2))

    c1 = within(kin.cos_mt)
    c2 = within(kin.cos_mt2)
    live = jnp.transpose(step_mask, (2, 1, 0))[None] & c4(q_valid)
    out = []
    for tab in tables:
        R2 = [jnp.where(pen, tp[:, :, None, None], to[:, :, None, None]) for tp, to in tab]
        ok = (c0 & (d2 <= R2[0])) | (c1 & (d2 <= R2[1])) | (c2 & (d2 <= R2[2])) | (d2 <= R2[3])
        any_n = jnp.any(ok & live, 1)  # (Q, S, J)
        g = jnp.any(any_n & q_goalie[:, None, None], 0)
        fl = jnp.any(any_n & ~q_goalie[:, None, None], 0)
        out.append((g.T, fl.T))
    return out


# ------------------------------------------------------------------------------------ shooting


@struct.dataclass
class ShotPlan:
    found: jax.Array  # () a safe course exists
    target: jax.Array  # (2,) own frame
    speed: jax.Array  # () first ball speed
    score: jax.Array
    one_kick: jax.Array
    dist: jax.Array  # () ball to goal centre


def shot_plan(ctx, i, side=None) -> ShotPlan:
    """Spec 4.3 SHOOT's course generator for player i (dense: 25 targets x 6 speeds x N_PATH steps
    x opponents). For each target the smallest safe first speed, scored; the best course."""
    fr = ctx.frame(i)
    pp = ctx.pp
    dt = fr.pos.dtype
    b, vb = fr.ball_pos, fr.ball_vel
    _, _, oi, ov = _team_sets(ctx, i, side)
    kin = _kin_of(ctx, fr, oi)
    og = ctx.goalie[oi] & ov
    top = jnp.asarray([GOAL_X, -GOAL_HW], dt)
    bot = jnp.asarray([GOAL_X, GOAL_HW], dt)
    dl = jnp.minimum(1.5, 0.6 + 0.042 * safe_norm(b - top))
    dr = jnp.minimum(1.5, 0.6 + 0.042 * safe_norm(b - bot))
    t = jnp.linspace(0.0, 1.0, SHOT_TARGETS).astype(dt)
    ys = (-GOAL_HW + dl) + t * ((GOAL_HW - dr) - (-GOAL_HW + dl))
    tg = jnp.stack([jnp.full_like(ys, GOAL_X), ys], -1)  # (25, 2)
    rel = tg - b
    D = safe_norm(rel)
    u = safe_unit(rel)
    _, amax = kick_rate(ctx, i, fr)
    smax = jnp.asarray(pp.ball_speed_max, dt)
    s1 = max_speed_along(vb, u, amax, smax)  # one-kick maximum speed per target
    s0 = jnp.maximum(jnp.maximum((D + 5.0) * (1.0 - pp.ball_decay), s1), 1.5)
    speeds = s0[:, None] + 0.3 * jnp.arange(SHOT_SPEEDS, dtype=dt)[None, :]  # (25, 6)
    sp_ok = speeds <= smax + 1e-3
    speeds = jnp.minimum(speeds, smax)
    frac = D[:, None] * (1.0 - pp.ball_decay) / speeds
    crosses = frac < 1.0
    n_cross = jnp.ceil(jnp.log(jnp.maximum(1.0 - frac, 1e-6)) / jnp.log(pp.ball_decay))
    crosses = crosses & (n_cross <= N_PATH)
    n = jnp.arange(1, N_PATH + 1, dtype=dt)
    travel = speeds[..., None] * (1.0 - pp.ball_decay ** n) / (1.0 - pp.ball_decay)  # (25, 6, N)
    mask = n[None, None, :] <= n_cross[..., None]
    kr = ctx.kick_area[oi]
    cr = pp.catchable_area_l
    (g_reach, f_reach), (g_reach1, f_reach1) = ray_reach(kin, ov, og, b, u, travel, n, mask, kr, cr, SHOT_BUFFER, extras=(0.0, 1.0))
    safe = sp_ok & crosses & ~g_reach & ~f_reach  # (25, 6)
    found_t = jnp.any(safe, 1)
    k = jnp.argmax(safe, 1)
    ar = jnp.arange(SHOT_TARGETS)
    spd = speeds[ar, k]
    g_never = ~g_reach1[ar, k]
    o_never = ~f_reach1[ar, k]
    one_kick = spd <= s1 + 1e-6
    has_g = jnp.any(og)
    gpos = jnp.sum(jnp.where(og[:, None], fr.pos[oi], 0.0), 0)
    gdir = vec_angle(gpos - b)
    delta = rad2deg(jnp.abs(wrap_angle(vec_angle(rel) - gdir)))
    sigma = jnp.where(g_never, 1.0, 10.0)
    g_rate = jnp.where(has_g, 1.0 - jnp.exp(-(delta ** 2) / (2.0 * sigma ** 2)), 1.0)
    y_rate = jnp.where(D > 8.0, jnp.exp(-jnp.maximum(0.0, jnp.abs(ys) - 4.0) ** 2 / (2.0 * 5.51 ** 2)), 1.0)
    score = (1.0 + 50.0 * one_kick + 100.0 * g_never + 100.0 * o_never) * g_rate * y_rate
    score = jnp.where(found_t, score, -1.0)
    j = jnp.argmax(score)
    return ShotPlan(found=jnp.any(found_t), target=tg[j], speed=spd[j], score=score[j], one_kick=one_kick[j], dist=safe_norm(b - jnp.asarray([GOAL_X, 0.0], dt)))


def _open_goal_point(ctx, i, side=None):
    """The goal-line point (own frame) at the centre of the largest open angle (HFO's blockers)."""
    fr = ctx.frame(i)
    dt = fr.pos.dtype
    b = fr.ball_pos
    _, _, oi, ov = _team_sets(ctx, i, side)
    a_lo = jnp.arctan2(-GOAL_HW - b[1], GOAL_X - b[0])
    a_hi = jnp.arctan2(GOAL_HW - b[1], GOAL_X - b[0])
    rel = fr.pos[oi] - b
    d = safe_norm(rel)
    phi = vec_angle(rel)
    w = jnp.arctan2(0.5425, d)
    lo, hi = phi - w, phi + w
    starts = jnp.concatenate([a_lo[None], hi])
    cand = jnp.concatenate([jnp.ones((1,), bool), ov])
    inside = ov[None, :] & (lo[None, :] < starts[:, None]) & (starts[:, None] < hi[None, :])
    valid = cand & (starts >= a_lo) & ~jnp.any(inside, 1)
    end = jnp.minimum(a_hi, jnp.min(jnp.where(ov[None, :] & (lo[None, :] >= starts[:, None]), lo[None, :], jnp.inf), 1))
    length = jnp.where(valid, end - starts, -jnp.inf)
    k = jnp.argmax(length)
    centre = jnp.where(length[k] > 0, starts[k] + 0.5 * length[k], 0.5 * (a_lo + a_hi))
    y = b[1] + jnp.tan(centre) * (GOAL_X - b[0])
    return jnp.stack([jnp.asarray(GOAL_X, dt), jnp.clip(y, -GOAL_HW, GOAL_HW)])


def shoot(ctx, i, side=None):
    """SHOOT (spec 4.3): smart_kick(best course, speed, 0.99 speed, 3); without a safe course kick
    at full speed to the centre of the largest goal opening. ok False when not kickable or the
    kick planner cannot reach 99 % of the speed."""
    return shoot_info(ctx, i, side)[0]


def shoot_with_plan(ctx, i, plan: ShotPlan):
    return shoot_with_plan_info(ctx, i, plan)[0]


def kick_intent(two, target_world, speed):
    """(3,) [speed, x, y] of a pending second kick (speed 0: none), the scripted players' memory."""
    return jnp.concatenate([jnp.where(two, speed, 0.0)[None], jnp.asarray(target_world)])


def shoot_with_plan_info(ctx, i, plan: ShotPlan):
    """(command, intent) of the shot along ``plan`` (see :func:`kick_intent`)."""
    fr = ctx.frame(i)
    tw = plan.target * fr.sign
    cmd, two = smart_kick_info(ctx, i, tw, plan.speed, 0.99 * plan.speed, 3)
    return cmd, kick_intent(two, tw, plan.speed)


def shoot_info(ctx, i, side=None):
    """(command, intent) of SHOOT (see :func:`shoot`)."""
    fr = ctx.frame(i)
    plan = shot_plan(ctx, i, side)
    tgt = jnp.where(plan.found, plan.target, _open_goal_point(ctx, i, side))
    spd = jnp.where(plan.found, plan.speed, ctx.pp.ball_speed_max)
    cmd, two = smart_kick_info(ctx, i, tgt * fr.sign, spd, 0.99 * spd, 3)
    return cmd, kick_intent(two, tgt * fr.sign, spd)


# ------------------------------------------------------------------------------------ passing

# receive-point offsets relative to the receiver (own frame): direct, lead (8 dirs x 2), through
_LEAD = np.array([[r * np.cos(a), r * np.sin(a)] for r in (2.5, 5.0) for a in np.deg2rad(np.arange(8) * 45.0)])
_THROUGH = np.array([[r * np.cos(a), r * np.sin(a)] for r in (8.0, 12.0) for a in np.deg2rad([-30.0, 0.0, 30.0])])
PASS_OFFSETS = np.concatenate([np.zeros((1, 2)), _LEAD, _THROUGH]).astype(np.float32)  # (23, 2)
PASS_END = np.array([PASS_END_DIRECT] + [PASS_END_LEAD] * len(_LEAD) + [PASS_END_THROUGH] * len(_THROUGH), np.float32)


@struct.dataclass
class PassSet:
    """Pass candidates of player i: (R receivers, C receive points) arrays, own frame."""

    receiver: jax.Array  # (R,) slots
    point: jax.Array  # (R, C, 2)
    speed: jax.Array  # (R, C) first ball speed
    valid: jax.Array  # (R, C) safe (no opponent reaches the ball first, the receiver does)
    value: jax.Array  # (R, C) field evaluation E at the receive point
    forward_free: jax.Array  # (R,) direct pass forward with no opponent within 4 m of the point
    direct_ok: jax.Array  # (R,) a direct pass can be kicked (receiver valid, speed <= 3)


def _first_speed(d, v_end, decay, smax):
    """HFO's pass speed v0 = d (1 - decay) + v_end decay, v_end lowered to 0.8 while v0 > smax."""
    v_lo = (smax - d * (1.0 - decay)) / decay
    v_e = jnp.minimum(v_end, v_lo)
    ok = v_e >= 0.8 - 1e-6
    return d * (1.0 - decay) + jnp.maximum(v_e, 0.8) * decay, ok


def _ball_steps(d, v0, decay):
    """Cycles for a ball kicked at v0 to cover d (inf when it stops short)."""
    frac = d * (1.0 - decay) / jnp.maximum(v0, 1e-6)
    return jnp.where(frac < 1.0, jnp.ceil(jnp.log(jnp.maximum(1.0 - frac, 1e-9)) / jnp.log(decay)), jnp.inf)


def pass_candidates(ctx, i, side=None) -> PassSet:
    """Direct / lead / through pass candidates to every teammate (spec 4.3 PASS): receive speeds
    1.5 / 1.0 / 0.8, first speed from HFO's formula, safe when the receiver can reach the point
    by the ball's arrival (+1 cycle) and no opponent reaches the ball path before that (radius
    kickable or catch + 0.2 m)."""
    fr = ctx.frame(i)
    pp = ctx.pp
    dt = fr.pos.dtype
    b = fr.ball_pos
    mi, mv, oi, ov = _team_sets(ctx, i, side)
    mv = mv & (fr.pos[mi][:, 0] > -10.0)
    recv = fr.pos[mi] + fr.vel[mi]  # receiver next position (R, 2)
    pts = recv[:, None, :] + jnp.asarray(PASS_OFFSETS, dt)[None]  # (R, C, 2)
    d = safe_norm(pts - b)
    v_end = jnp.asarray(PASS_END, dt)[None, :]
    smax = jnp.asarray(pp.ball_speed_max, dt)
    v0, sp_ok = _first_speed(d, v_end, pp.ball_decay, smax)
    nb = _ball_steps(d, v0, pp.ball_decay)  # (R, C)
    in_area = _in_area(pts, fr.sign, 1.0)
    # receiver: can it get there by the ball's arrival (+1)?
    rk = _kin_of(ctx, fr, mi)
    rr = ctx.kick_area[mi] - HFO_KICK_BUFFER
    # each receiver against its own points: receiver axis last, (C, R)
    r_ok = reach_ok(rk, jnp.swapaxes(pts, 0, 1), jnp.minimum(nb, 1e4).T, rr, 1.0).T  # (R, C)
    # opponents along the path
    u = safe_unit(pts - b)
    n = jnp.arange(1, N_PATH + 1, dtype=dt)
    travel = v0[..., None] * (1.0 - pp.ball_decay ** n) / (1.0 - pp.ball_decay)  # (R, C, N)
    travel = jnp.minimum(travel, d[..., None])
    mask = n <= jnp.minimum(nb, N_PATH)[..., None]
    ok_kin = _kin_of(ctx, fr, oi)
    og = ctx.goalie[oi] & ov
    RC = pts.shape[0] * pts.shape[1]
    ((g_r, f_r),) = ray_reach(ok_kin, ov, og, b, u.reshape(RC, 2), travel.reshape(RC, 1, -1), n, mask.reshape(RC, 1, -1), ctx.kick_area[oi], pp.catchable_area_l, 0.2)
    g_r, f_r = g_r.reshape(pts.shape[:2]), f_r.reshape(pts.shape[:2])
    valid = mv[:, None] & sp_ok & in_area & r_ok & ~g_r & ~f_r & (nb <= N_PATH)
    value, _ = field_eval(pts.reshape(-1, 2), fr.pos[oi], ov, og, jnp.zeros((pts.shape[0] * pts.shape[1],), bool))
    value = value.reshape(pts.shape[:2])
    od = safe_norm(pts[:, 0, None, :] - fr.pos[oi][None, :, :])  # (R, O)
    free4 = jnp.all(~ov[None, :] | (od > 4.0), -1)
    forward_free = mv & sp_ok[:, 0] & free4 & (pts[:, 0, 0] > b[0]) & in_area[:, 0]
    return PassSet(receiver=mi, point=pts, speed=v0, valid=valid, value=value, forward_free=forward_free, direct_ok=mv & sp_ok[:, 0])


def forced_pass_point(ctx, i, mate):
    """Forced direct pass (spec 4.3): the receiver's predicted position p + v / 0.4 * 2 (own frame),
    and HFO's first speed (v_end 1.5 lowered to 0.8 while above 3)."""
    fr = ctx.frame(i)
    pp = ctx.pp
    q = fr.pos[mate] + fr.vel[mate] / 0.4 * 2.0
    d = safe_norm(q - fr.ball_pos)
    v0, _ = _first_speed(d, jnp.asarray(PASS_END_DIRECT, q.dtype), pp.ball_decay, jnp.asarray(pp.ball_speed_max, q.dtype))
    return q, jnp.minimum(v0, pp.ball_speed_max)


def pass_to(ctx, i, mate, side=None):
    """PASS(mate slot) (spec 4.3): the best safe direct / lead / through pass to ``mate``, else a
    forced direct pass; smart_kick(point, v0, 0.96 v0, 3). ok False when not kickable, when the
    receiver is not a valid teammate (not enabled, other team, itself, x < -10 in its frame) or
    the kick planner fails; True whenever the player collided with the ball."""
    fr = ctx.frame(i)
    mate = jnp.asarray(mate, jnp.int32)
    ps = pass_candidates(ctx, i, side)
    sel = ps.receiver == mate  # (R,)
    val = jnp.where(sel[:, None] & ps.valid, ps.value, -jnp.inf)
    flat = jnp.argmax(val.reshape(-1))
    C = ps.point.shape[1]
    r, c = flat // C, flat % C
    have = jnp.isfinite(val.reshape(-1)[flat])
    fq, fv = forced_pass_point(ctx, i, mate)
    pt = jnp.where(have, ps.point[r, c], fq)
    v0 = jnp.where(have, ps.speed[r, c], fv)
    cmd = smart_kick(ctx, i, pt * fr.sign, v0, 0.96 * v0, 3)
    P = ctx.num_players
    mc = jnp.clip(mate, 0, P - 1)
    valid_mate = (mate >= 0) & (mate < P) & (mate != i) & (ctx.side[mc] == ctx.side[i]) & ctx.world.enabled[mc] & (fr.pos[mc, 0] > -10.0)
    cmd = select(valid_mate, cmd, cmd_none(False, pt.dtype))
    return with_ok(cmd, (cmd.ok & valid_mate) | ctx.world.coll_ball[i])


# ------------------------------------------------------------------------------------ dribbling

DRIBBLE_DIRS = 16
DRIBBLE_DASHES = (2, 3, 4)
DRIBBLE_FRONT = 0.6  # the ball ends this far in front of the player after the dashes (m)
T_DRIBBLE = 1 + 2 + 5


@struct.dataclass
class DribbleSet:
    valid: jax.Array  # (C,)
    accel: jax.Array  # (C, 2) own-frame kick acceleration
    end: jax.Array  # (C, 2) ball position after the plan
    value: jax.Array  # (C,)
    direction: jax.Array  # (C,) movement direction (rad, own frame)


def _dribble_plans(ctx, i, fr, dirs, n_dash, side=None, check_opponents=True):
    """Kick + 0-2 turns + n_dash dashes along ``dirs`` (own-frame radians, (C,)), the kick chosen so
    that the ball ends DRIBBLE_FRONT m in front of the player after the dashes. Returns
    (valid, accel, end, move_dir, T)."""
    pp = ctx.pp
    dt = fr.pos.dtype
    p, v, body = fr.pos[i], fr.vel[i], fr.body[i]
    b, vb = fr.ball_pos, fr.ball_vel
    d = ctx.decay[i]
    alpha = jnp.abs(wrap_angle(dirs - body))
    no_turn = alpha <= deg2rad(11.25)
    move_dir = jnp.where(no_turn, body, dirs)
    speed1 = safe_norm(v) * d  # speed at the first turn (after the kick cycle)
    mt1 = jnp.pi / (1.0 + ctx.inertia[i] * speed1)
    mt2 = mt1 + jnp.pi / (1.0 + ctx.inertia[i] * speed1 * d)
    n_turn = jnp.where(no_turn, 0, jnp.where(alpha <= mt1, 1, 2)).astype(dt)
    turn_ok = no_turn | (alpha <= mt2)  # at most two turns
    nd = jnp.asarray(n_dash, dt)
    T = 1.0 + n_turn + nd
    um = polar(jnp.ones_like(move_dir), move_dir)
    t = jnp.arange(1, T_DRIBBLE + 1, dtype=dt)  # (Tm,)
    drift = p + v * ((1.0 - d ** t) / (1.0 - d))[:, None]  # (Tm, 2)
    dash_n = jnp.clip(t[None, :] - 1.0 - n_turn[:, None], 0.0, nd[:, None])  # (C, Tm)
    ppos = drift[None] + um[:, None, :] * dash_dist(ctx.acc[i], d, dash_n)[..., None]  # (C, Tm, 2)
    pT = p + v * ((1.0 - d ** T) / (1.0 - d))[:, None] + um * dash_dist(ctx.acc[i], d, nd)[:, None]
    target = pT + um * DRIBBLE_FRONT
    fT = (1.0 - pp.ball_decay ** T) / (1.0 - pp.ball_decay)
    V = (target - b) / fT[:, None]
    a = V - vb
    _, amax = kick_rate(ctx, i, fr)
    kick_ok = (safe_norm(a) <= amax) & (safe_norm(V) <= pp.ball_speed_max * 0.999)
    bpath = b + V[:, None, :] * ((1.0 - pp.ball_decay ** t) / (1.0 - pp.ball_decay))[None, :, None]  # (C, Tm, 2)
    live = t[None, :] <= T[:, None]
    sep = safe_norm(bpath - ppos)
    no_coll = jnp.all(~live | (sep > ctx.psize[i] + pp.ball_size + 0.05), -1)
    in_area = jnp.all(~live | _in_area(bpath, fr.sign, 0.5), -1)
    valid = kick_ok & no_coll & in_area & ctx.kickable[i] & turn_ok
    if check_opponents:
        _, _, oi, ov = _team_sets(ctx, i, side)
        kin = _kin_of(ctx, fr, oi)
        og = ctx.goalie[oi] & ov
        gT = ((1.0 - pp.ball_decay ** t) / (1.0 - pp.ball_decay))[None, :]
        ((g_r, f_r),) = ray_reach(kin, ov, og, b, safe_unit(V), (safe_norm(V)[:, None] * gT)[:, None, :], t, live[:, None, :], ctx.kick_area[oi], pp.catchable_area_l, 0.0)
        valid = valid & ~g_r[:, 0] & ~f_r[:, 0]
    return valid, a, target, move_dir, T


def dribble_search(ctx, i, side=None) -> DribbleSet:
    """Spec 4.3 short dribble: 16 directions x 2-4 dashes; reject plans an opponent reaches first or
    that leave the pitch (0.5 m margin); value = E of the end state with the agent as holder."""
    fr = ctx.frame(i)
    dt = fr.pos.dtype
    dirs = jnp.asarray(np.deg2rad(np.arange(DRIBBLE_DIRS) * 360.0 / DRIBBLE_DIRS - 180.0), dt)
    dd = jnp.repeat(dirs, len(DRIBBLE_DASHES))
    nd = jnp.tile(jnp.asarray(DRIBBLE_DASHES, dt), DRIBBLE_DIRS)
    valid, a, end, mdir, _ = _dribble_plans(ctx, i, fr, dd, nd, side)
    _, _, oi, ov = _team_sets(ctx, i, side)
    value, _ = field_eval(end, fr.pos[oi], ov, ctx.goalie[oi] & ov, jnp.ones(end.shape[:1], bool))
    return DribbleSet(valid=valid, accel=a, end=end, value=jnp.where(valid, value, -jnp.inf), direction=mdir)


_SP_DIRS = np.deg2rad(np.arange(-80.0, 81.0, 20.0))
_SP_DIST = np.array([6.0, 10.0, 14.0])


@struct.dataclass
class SelfPassSet:
    valid: jax.Array  # (C,)
    accel: jax.Array  # (C, 2)
    point: jax.Array  # (C, 2)
    value: jax.Array  # (C,)


def self_pass_search(ctx, i, side=None) -> SelfPassSet:
    """Self passes (long dribble into space, spec 7.1): kick the ball 6 / 10 / 14 m towards 9
    directions within +-80 deg of the attack direction so that it arrives when the player does
    (its reach, one cycle lost to the kick); safe when no opponent reaches the path before that."""
    fr = ctx.frame(i)
    pp = ctx.pp
    dt = fr.pos.dtype
    b, vb = fr.ball_pos, fr.ball_vel
    ang = jnp.asarray(np.repeat(_SP_DIRS, len(_SP_DIST)), dt)
    L = jnp.asarray(np.tile(_SP_DIST, len(_SP_DIRS)), dt)
    u = polar(jnp.ones_like(ang), ang)
    pt = b + u * L[:, None]  # (C, 2)
    n = jnp.arange(1, N_PATH + 1, dtype=dt)
    kin = _kin_of(ctx, fr, jnp.reshape(jnp.asarray(i, jnp.int32), (1,)))
    rr = ctx.kick_area[i] - HFO_KICK_BUFFER - 0.2
    ok = reach_ok(kin, pt[:, None, None, :], n[None, :, None], rr, -1.0)[..., 0]  # (C, N)
    ns = jnp.where(jnp.any(ok, 1), jnp.argmax(ok, 1) + 1.0, jnp.inf).astype(dt)
    fn = (1.0 - pp.ball_decay ** jnp.minimum(ns, N_PATH)) / (1.0 - pp.ball_decay)
    V = u * (L / fn)[:, None]
    a = V - vb
    _, amax = kick_rate(ctx, i, fr)
    kick_ok = (safe_norm(a) <= amax) & (safe_norm(V) <= pp.ball_speed_max * 0.999) & jnp.isfinite(ns)
    travel = safe_norm(V)[:, None] * (1.0 - pp.ball_decay ** n) / (1.0 - pp.ball_decay)
    travel = jnp.minimum(travel, L[:, None])  # (C, N)
    mask = n[None, :] <= ns[:, None]
    _, _, oi, ov = _team_sets(ctx, i, side)
    okin = _kin_of(ctx, fr, oi)
    og = ctx.goalie[oi] & ov
    ((g_r, f_r),) = ray_reach(okin, ov, og, b, u, travel[:, None, :], n, mask[:, None, :], ctx.kick_area[oi], pp.catchable_area_l, 0.2)
    g_r, f_r = g_r[:, 0], f_r[:, 0]
    # the ball must not run into the kicker in the first cycles
    p, v = fr.pos[i], fr.vel[i]
    d = ctx.decay[i]
    t3 = jnp.arange(1, 3, dtype=dt)
    drift = p + v * ((1.0 - d ** t3) / (1.0 - d))[:, None]
    b3 = b + V[:, None, :] * ((1.0 - pp.ball_decay ** t3) / (1.0 - pp.ball_decay))[None, :, None]
    no_coll = jnp.all(safe_norm(b3 - drift[None]) > ctx.psize[i] + pp.ball_size + 0.05, -1)
    valid = kick_ok & ~g_r & ~f_r & _in_area(pt, fr.sign, 1.0) & no_coll & ctx.kickable[i]
    value, _ = field_eval(pt, fr.pos[oi], ov, og, jnp.ones(pt.shape[:1], bool))
    return SelfPassSet(valid=valid, accel=a, point=pt, value=jnp.where(valid, value, -jnp.inf))


def hold_ball(ctx, i, ok=False):
    """Keep the ball: kick it to a spot 0.6 m in front of the player's next position (where
    reachable), else stop it. Used when a planner finds nothing (agent2d holds the ball)."""
    fr, p, v, body = _self(ctx, i)
    b, vb = fr.ball_pos, fr.ball_vel
    spot = p + v + polar(jnp.asarray(0.6, p.dtype), body)
    a = spot - b - vb
    _, amax = kick_rate(ctx, i, fr)
    a = jnp.where(safe_norm(a) <= amax, a, -vb)
    return select(ctx.kickable[i], kick_accel_cmd(ctx, i, a, ok, fr), cmd_none(False, p.dtype))


def dribble_to(ctx, i, target_own, thr=1.0, power=100.0, dashes=2):
    """Spec 4.1 dribble_to: kick the ball along the direction to ``target_own`` so that it stays
    within reach after the turns and ``dashes`` dashes (fewer dashes if that is not feasible); fetch
    it first (intercept) when not kickable; hold it when the ball is within ``thr`` of the target.
    ok True when a kick or the fetch produced a command."""
    fr, p, v, body = _self(ctx, i)
    dt = p.dtype
    dirv = vec_angle(target_own - fr.ball_pos)
    nds = jnp.asarray([float(dashes), max(1.0, dashes - 1.0), 1.0], dt)
    valid, a, _, _, _ = _dribble_plans(ctx, i, fr, jnp.full((3,), dirv, dt), nds, check_opponents=False)
    k = jnp.argmax(valid)
    kick = kick_accel_cmd(ctx, i, a[k], True, fr)
    arrived = safe_norm(target_own - fr.ball_pos) <= thr
    kick_branch = first_of([(arrived, hold_ball(ctx, i, False)), (valid[k], kick)], hold_ball(ctx, i, False))
    return select(ctx.kickable[i], kick_branch, intercept(ctx, i))


def opponent_kickable(ctx, i):
    """Some opponent of i has the ball within its (server) kickable area."""
    opp = (ctx.side != ctx.side[i]) & ctx.world.enabled
    return jnp.any(opp & ctx.srv_kickable)


def hard_kick_at_goal(ctx, i):
    """Spec 4.3 DRIBBLE preprocess / 7.1 step 3: with an opponent also kicking, kick hard towards
    the goal centre, or to (45, 0) from a wide position (x > 36, |y| > 10)."""
    fr = ctx.frame(i)
    b = fr.ball_pos
    wide = (b[0] > 36.0) & (jnp.abs(b[1]) > 10.0)
    tgt = jnp.where(wide, jnp.asarray([45.0, 0.0], b.dtype), jnp.asarray([GOAL_X, 0.0], b.dtype))
    return smart_kick(ctx, i, tgt * fr.sign, ctx.pp.ball_speed_max, 0.5 * ctx.pp.ball_speed_max, 1)


def _dribble_preprocess(ctx, i, side=None):
    """(took_cycle, cmd, intent) of DRIBBLE's preprocess: frozen -> wait, safe shot within 30 m ->
    shoot, opponent also kicking -> hard kick."""
    fr = ctx.frame(i)
    plan = shot_plan(ctx, i, side)
    shot, intent = shoot_with_plan_info(ctx, i, plan)
    can_shoot = ctx.kickable[i] & plan.found & (plan.dist <= NPC_SHOOT_DIST) & ~ctx.frozen[i]
    hard = opponent_kickable(ctx, i) & ctx.kickable[i]
    cmd = first_of([(ctx.frozen[i], cmd_none(True, fr.pos.dtype)), (can_shoot, shot), (hard, hard_kick_at_goal(ctx, i))], cmd_none(False, fr.pos.dtype))
    return ctx.frozen[i] | can_shoot | hard, with_ok(cmd, True), jnp.where(can_shoot, intent, 0.0)


def dribble_info(ctx, i, side=None):
    """(command, intent) of DRIBBLE (see :func:`dribble`)."""
    fr = ctx.frame(i)
    took, pre, intent = _dribble_preprocess(ctx, i, side)
    ds = dribble_search(ctx, i, side)
    k = jnp.argmax(ds.value)
    have = ds.valid[k]
    dcmd = kick_accel_cmd(ctx, i, ds.accel[k], True, fr)
    out = first_of([(took, pre), (have & ctx.kickable[i], dcmd)], cmd_none(False, fr.pos.dtype))
    return out, jnp.where(took, intent, 0.0)


def dribble(ctx, i, side=None):
    """DRIBBLE (spec 4.3): preprocess (wait / shoot / hard kick), else the best short dribble of the
    16 x 3 search (first action: its kick). ok per spec 4.5: True if the preprocess took the cycle
    or a dribble was executed, else False (no command)."""
    return dribble_info(ctx, i, side)[0]


# ------------------------------------------------------------------------------------ formation

# Spec 7.2: least-squares fits of agent2d's formations, world frame, ball (bx, by):
# home = (cx_bx bx + cx_by by + cx_0, cy_bx bx + cy_by by + cy_0). Offense: offense/normal
# formation; defense: defense formation. Unums the spec does not list (offense 3, 2, 4, 5;
# defense 11, 9, 10: only with 7+ / 9+ players) get positions of our own choice (marked *).
OFFENSE_FORMATION = {
    11: (0.61, 0.0, 14.7, 0.0, 0.56, 0.0),
    7: (0.78, 0.14, 0.0, 0.12, 0.45, -12.7),
    8: (0.78, -0.14, 0.0, -0.12, 0.45, 12.7),
    9: (0.75, 0.0, 10.0, 0.32, 0.29, -27.4),
    10: (0.75, 0.0, 10.0, -0.32, 0.29, 27.4),
    6: (0.63, 0.0, -5.3, 0.0, 0.50, 0.0),
    3: (0.63, 0.0, -5.3, 0.0, 0.50, -10.0),  # *
    2: (0.63, 0.0, -5.3, 0.0, 0.50, 10.0),  # *
    4: (0.50, 0.0, -12.0, 0.0, 0.40, -15.0),  # *
    5: (0.50, 0.0, -12.0, 0.0, 0.40, 15.0),  # *
}
DEFENSE_FORMATION = {
    1: (0.0, 0.0, 50.0, 0.0, 0.0, 0.0),
    2: (0.73, 0.0, 12.3, -0.07, 0.35, 6.5),
    3: (0.73, 0.0, 12.3, 0.07, 0.35, -6.5),
    4: (0.78, 0.02, 10.7, -0.20, 0.32, 18.5),
    5: (0.78, -0.02, 10.7, 0.20, 0.32, -18.5),
    6: (0.74, 0.0, 6.9, 0.0, 0.44, 0.0),
    7: (0.77, 0.05, 1.8, -0.07, 0.36, 12.5),
    8: (0.77, -0.05, 1.8, 0.07, 0.36, -12.5),
    11: (0.70, 0.0, 0.0, 0.0, 0.40, 0.0),  # *
    9: (0.70, 0.0, -3.0, 0.0, 0.35, 20.0),  # *
    10: (0.70, 0.0, -3.0, 0.0, 0.35, -20.0),  # *
}


def _formation_table():
    t = np.zeros((2, 12, 6), np.float32)
    for u, c in OFFENSE_FORMATION.items():
        t[0, u] = c
    for u, c in DEFENSE_FORMATION.items():
        t[1, u] = c
    return t


_FORMATION = _formation_table()


def offside_line(ctx):
    """World x of the offense's offside line: the deeper of the ball and the second-deepest
    defender (the ball when there are fewer than two defenders)."""
    w = ctx.world
    dx = jnp.where((ctx.side < 0) & w.enabled, w.pos[:, 0], -BIG)
    second = jnp.sort(dx)[-2] if ctx.num_players >= 2 else jnp.asarray(-BIG, dx.dtype)
    return jnp.maximum(w.ball_pos[0], second)


def formation_home(ctx, i):
    """Spec 7.2 home position of player i (world frame, metres): the linear formation of its team
    at the reference ball position (the predicted ball at the earliest reach cycle of anybody),
    clipped into the HFO area; offense homes at most at the offside line - 1 m."""
    w = ctx.world
    dt = w.pos.dtype
    kmin = jnp.min(jnp.where(w.enabled, ctx.reach, K_REACH))
    ref = ball_path(w.ball_pos, w.ball_vel, jnp.minimum(kmin, K_REACH - 1), ctx.pp.ball_decay)
    team = (ctx.side[i] < 0).astype(jnp.int32)
    c = jnp.asarray(_FORMATION, dt)[team, jnp.clip(ctx.unum[i], 0, 11)]
    bx, by = ref[0], ref[1]
    hx = c[0] * bx + c[1] * by + c[2]
    hy = c[3] * bx + c[4] * by + c[5]
    hx = jnp.where(team == 0, jnp.minimum(hx, offside_line(ctx) - 1.0), hx)
    hx = jnp.clip(hx, 0.0, field.HALF_LENGTH)
    hy = jnp.clip(hy, -field.HALF_WIDTH, field.HALF_WIDTH)
    return jnp.stack([hx, hy])


def recovery_mode(ctx, i):
    """agent2d's stamina recovery mode (spec 7.2): entered below 50 % stamina, left above 70 %;
    the previous cycle's flag is column 3 of ``ctx.memory``."""
    st = ctx.world.stamina[i]
    smax = ctx.pp.stamina_max
    prev = ctx.memory[i, 3] > 0.5
    return (st < 0.5 * smax) | (prev & (st <= 0.7 * smax))


def normal_dash_power(ctx, i):
    """Spec 7.2 normal dash power: 100 for the last field player of its team with the ball less
    than 20 m ahead of it; recovery mode -> max(0, stamina_inc - 25); a teammate has the ball
    within 20 m -> min(1.1 stamina_inc, 100); else min(1.7 stamina_inc, 100) (about 77)."""
    w = ctx.world
    pp = ctx.pp
    fr = ctx.frame(i)
    P = ctx.num_players
    idx = jnp.arange(P)
    inc = w.recovery[i] * _pp(pp.stamina_inc_max, P, w.pos.dtype)[i]
    mates = (ctx.side == ctx.side[i]) & w.enabled & ~ctx.goalie
    line = jnp.min(jnp.where(mates, fr.pos[:, 0], BIG))
    last = fr.pos[i, 0] <= line + 1e-6
    ball_near = fr.ball_pos[0] < fr.pos[i, 0] + 20.0
    mate_ball = jnp.any(mates & (idx != i) & ctx.kickable & (safe_norm(fr.pos - fr.pos[i]) < 20.0))
    normal = jnp.where(mate_ball, jnp.minimum(1.1 * inc, 100.0), jnp.minimum(1.7 * inc, 100.0))
    return jnp.where(recovery_mode(ctx, i), jnp.maximum(0.0, inc - 25.0), jnp.where(last & ball_near & ~ctx.goalie[i], pp.max_dash_power, normal))


def home_and_power(ctx, i):
    """(formation home (world metres), normal dash power) of player i, spec 7.2."""
    return formation_home(ctx, i), normal_dash_power(ctx, i)


# ------------------------------------------------------------------------------------ behaviours


def noop(ctx, i):
    """NOOP: nothing (ok False)."""
    return cmd_none(False, ctx.world.pos.dtype)


def reorient(ctx, i):
    """REORIENT: with full state nothing to do (ok False) unless frozen (ok True)."""
    return cmd_none(ctx.frozen[i], ctx.world.pos.dtype)


def catch(ctx, i):
    """CATCH aimed as HFO's client does (spec 4.0): the ball's relative angle + 22.62 deg. ok True
    iff goalie and not frozen (whatever the server's outcome)."""
    fr, p, v, body = _self(ctx, i)
    rel = rad2deg(wrap_angle(vec_angle(fr.ball_pos - p) - body)) + CATCH_AIM_DEG
    rel = jnp.where(rel > 180.0, rel - 360.0, rel)
    return cmd_catch(rel, ctx.goalie[i] & ~ctx.frozen[i])


def go_to_ball(ctx, i):
    """GO_TO_BALL: go_to(ball, 0.25, 100), no interception prediction."""
    fr = ctx.frame(i)
    c = go_to(ctx, i, fr.ball_pos, 0.25, ctx.pp.max_dash_power)
    return with_ok(c, c.ok | ctx.world.coll_post[i])


def move_to(ctx, i, target_world):
    """MOVE_TO(x, y) (world-frame metres): go_to(target, 0.25, 100)."""
    fr = ctx.frame(i)
    c = go_to(ctx, i, jnp.asarray(target_world) * fr.sign, 0.25, ctx.pp.max_dash_power)
    return with_ok(c, c.ok | ctx.world.coll_post[i])


def kick_to(ctx, i, target_world, speed):
    """KICK_TO(x, y, speed) (world-frame metres, m/cycle): smart_kick(target, s, 0.99 s, 3)."""
    s = jnp.asarray(speed, ctx.world.pos.dtype)
    return smart_kick(ctx, i, jnp.asarray(target_world), s, 0.99 * s, 3)


def dribble_to_behaviour(ctx, i, target_world):
    """DRIBBLE_TO(x, y) (world-frame metres): dribble_to(target, 1.0, 100, 2)."""
    fr = ctx.frame(i)
    c = dribble_to(ctx, i, jnp.asarray(target_world) * fr.sign, 1.0, ctx.pp.max_dash_power, 2)
    return with_ok(c, c.ok | ctx.world.coll_post[i])


def intercept_behaviour(ctx, i):
    """INTERCEPT: intercept(); ok its value, or a post collision."""
    c = intercept(ctx, i)
    return with_ok(c, c.ok | ctx.world.coll_post[i])


def tackle_choice(ctx, i):
    """(success probability, best tackle direction in degrees): of 13 directions in [-180, 180]
    the one whose resulting ball velocity points furthest towards +x of the own frame."""
    fr, p, v, body = _self(ctx, i)
    pp = ctx.pp
    prob = 1.0 - jnp.minimum(ph.tackle_fail_prob(ctx.world, pp)[i], 1.0)
    bb = rotate(fr.ball_pos - p, -body)
    args = jnp.asarray(np.deg2rad(np.arange(-180.0, 181.0, 30.0)), p.dtype)
    eff = (pp.max_back_tackle_power + (pp.max_tackle_power - pp.max_back_tackle_power) * (1.0 - jnp.abs(args) / jnp.pi)) * pp.tackle_power_rate
    eff = eff * (1.0 - 0.5 * jnp.abs(safe_atan2(bb[1], bb[0])) / jnp.pi)
    vout = fr.ball_vel + polar(eff, body + args)
    k = jnp.argmax(vout[:, 0])
    return prob, rad2deg(args[k])


def _ball_to_own_goal(fr, decay):
    """The free ball crosses the own goal line (x = -52.5) between the posts (+1 m)."""
    b, vb = fr.ball_pos, fr.ball_vel
    moving_in = vb[0] < -1e-6
    t = (-GOAL_X - b[0]) / jnp.where(moving_in, vb[0], -1.0)  # distance-scaled steps
    y = b[1] + vb[1] * t
    reach = (b[0] - (-GOAL_X)) <= -vb[0] / (1.0 - decay)  # enough roll to arrive
    return moving_in & reach & (jnp.abs(y) <= GOAL_HW + 1.0)


def move(ctx, i, home_world=None, power=None, tackle_prob=TACKLE_PROB_MOVE):
    """MOVE (spec 4.3/4.4): (1) TACKLE if its success probability >= 0.8 and needed (an opponent
    can kick the ball, the ball is heading into the own goal, or an opponent reaches the ball >= 3
    cycles before us and our teammates); (2) intercept if no teammate can kick the ball and
    (self_min <= 3 or (self_min <= mate_min and self_min < opp_min + 3)); (3) else go_to(home,
    max(1, 0.1 ball distance), power) and face the ball when there.

    ``home_world`` (world metres) and ``power`` default to the formation position and the normal
    dash power of ``npc.py`` (spec 7.2)."""
    fr, p, v, body = _self(ctx, i)
    pp = ctx.pp
    self_min, mate_min, opp_min = team_reach(ctx, i)
    prob, tdir = tackle_choice(ctx, i)
    needed = opponent_kickable(ctx, i) | _ball_to_own_goal(fr, pp.ball_decay) | (opp_min + 3 <= jnp.minimum(self_min, mate_min))
    do_tackle = (prob >= tackle_prob) & needed & ~ctx.kickable[i]
    same = (ctx.side == ctx.side[i]) & (jnp.arange(ctx.num_players) != i) & ctx.world.enabled
    mate_kick = jnp.any(same & ctx.kickable)
    do_icpt = ~mate_kick & ((self_min <= 3) | ((self_min <= mate_min) & (self_min < opp_min + 3)))
    icpt = intercept(ctx, i)
    if home_world is None or power is None:
        h, pw = home_and_power(ctx, i)
        home_world = h if home_world is None else home_world
        power = pw if power is None else power
    home = jnp.asarray(home_world, p.dtype) * fr.sign
    thr = jnp.maximum(1.0, 0.1 * ctx.ball_dist[i])
    g = go_to(ctx, i, home, thr, power)
    face_ang = wrap_angle(vec_angle(fr.ball_pos - (p + v)) - body)
    face = turn_cmd(ctx, i, face_ang, jnp.abs(face_ang) >= deg2rad(1.0))
    pos_cmd = select(g.ok, g, face)
    out = first_of([(do_tackle, cmd_tackle(tdir, True)), (do_icpt, icpt)], pos_cmd)
    return with_ok(out, out.ok | ctx.world.coll_post[i])


def reduce_angle_to_goal(ctx, i):
    """REDUCE_ANGLE_TO_GOAL (spec 4.4): a point 10 % of the way from the ball towards the own goal,
    centred in the largest open gap between the posts and the blocking teammates; go_to(., 0.25, 100)."""
    fr = ctx.frame(i)
    dt = fr.pos.dtype
    b = fr.ball_pos
    P = ctx.num_players
    idx = jnp.arange(P)
    p1 = jnp.asarray([-GOAL_X, GOAL_HW], dt)
    p2 = jnp.asarray([-GOAL_X, -GOAL_HW], dt)
    mates = (ctx.side == ctx.side[i]) & (idx != i) & ctx.world.enabled
    q = fr.pos

    def cross(o, a, c):
        return (a[..., 0] - o[..., 0]) * (c[..., 1] - o[..., 1]) - (a[..., 1] - o[..., 1]) * (c[..., 0] - o[..., 0])

    # strictly inside the triangle (b, p1, p2)
    c1, c2, c3 = cross(b, p1, q), cross(p1, p2, q), cross(p2, b, q)
    inside = ((c1 > 0) & (c2 > 0) & (c3 > 0)) | ((c1 < 0) & (c2 < 0) & (c3 < 0))
    blk = mates & (q[:, 0] < b[0]) & inside
    pts = jnp.concatenate([p2[None], q, p1[None]], 0)  # (P + 2, 2)
    key = jnp.concatenate([jnp.asarray([-BIG], dt), jnp.where(blk, q[:, 1], BIG * 2), jnp.asarray([BIG], dt)])
    order = jnp.argsort(key)
    sp = pts[order]
    sk = key[order]
    n_valid = 2 + jnp.sum(blk)
    ang = vec_angle(sp - b)
    gap = jnp.abs(wrap_angle(ang[1:] - ang[:-1]))
    pair_ok = jnp.arange(P + 1) < n_valid - 1
    k = jnp.argmax(jnp.where(pair_ok, gap, -1.0))
    q1, q2 = sp[k], sp[k + 1]
    e1 = 0.1 * q1 + 0.9 * b
    e2 = 0.1 * q2 + 0.9 * b
    d1 = jnp.sum((e1 - b) ** 2)
    d2 = jnp.sum((e2 - b) ** 2)
    r = d2 / jnp.maximum(d1 + d2, 1e-9)
    tgt = r * e1 + (1.0 - r) * e2
    del sk
    c = go_to(ctx, i, tgt, 0.25, ctx.pp.max_dash_power)
    return with_ok(c, c.ok | ctx.world.coll_post[i])


def defend_goal(ctx, i):
    """DEFEND_GOAL (spec 4.4): on the goal-area line x' = -47 between y = -+7.01, sliding towards the
    ball's side; go_to(., 0.25, 100)."""
    fr = ctx.frame(i)
    dt = fr.pos.dtype
    b = fr.ball_pos
    p1 = jnp.asarray([-47.0, GOAL_HW], dt)
    p2 = jnp.asarray([-47.0, -GOAL_HW], dt)
    d1 = jnp.sum((p1 - b) ** 2)
    d2 = jnp.sum((p2 - b) ** 2)
    r = d2 / jnp.maximum(d1 + d2, 1e-9)
    tgt = r * p1 + (1.0 - r) * p2
    c = go_to(ctx, i, tgt, 0.25, ctx.pp.max_dash_power)
    return with_ok(c, c.ok | ctx.world.coll_post[i])


def mark_player(ctx, i, opp):
    """MARK_PLAYER(opponent slot) (spec 4.4): the kicker is the opponent within 5 m of the ball
    farthest from the agent (preferring one other than ``opp``); target = m + 0.1 (kicker - m);
    go_to(., 0.25, 100). No command (ok False) if ``opp`` is invalid, no kicker exists or
    ``opp`` is the kicker."""
    fr, p, v, body = _self(ctx, i)
    P = ctx.num_players
    idx = jnp.arange(P)
    opp = jnp.asarray(opp, jnp.int32)
    oc = jnp.clip(opp, 0, P - 1)
    opps = (ctx.side != ctx.side[i]) & ctx.world.enabled
    valid_u = (opp >= 0) & (opp < P) & opps[oc]
    near_ball = opps & (safe_norm(fr.pos - fr.ball_pos) < 5.0)
    dself = safe_norm(fr.pos - p)
    other = near_ball & (idx != oc)
    kick_idx = jnp.where(jnp.any(other), jnp.argmax(jnp.where(other, dself, -1.0)), oc)
    has_kicker = jnp.any(other) | near_ball[oc]
    is_u = ~jnp.any(other)
    m = fr.pos[oc]
    tgt = m + 0.1 * (fr.pos[kick_idx] - m)
    c = go_to(ctx, i, tgt, 0.25, ctx.pp.max_dash_power)
    good = valid_u & has_kicker & ~is_u
    c = select(good, c, cmd_none(False, p.dtype))
    return with_ok(c, (c.ok & good) | ctx.world.coll_post[i])


def go_to_ball_thesis(ctx, i):
    """Seed 001's GO_TO_BALL: tackle if its success probability >= 0.65, else intercept()."""
    prob, tdir = tackle_choice(ctx, i)
    c = select((prob >= 0.65) & ~ctx.kickable[i], cmd_tackle(tdir, True), intercept(ctx, i))
    return with_ok(c, c.ok | ctx.world.coll_post[i])


def _circumcentre(a, b, c):
    d = 2.0 * (a[0] * (b[1] - c[1]) + b[0] * (c[1] - a[1]) + c[0] * (a[1] - b[1]))
    ok = jnp.abs(d) > 1e-6
    d = jnp.where(ok, d, 1.0)
    a2, b2, c2 = jnp.sum(a * a), jnp.sum(b * b), jnp.sum(c * c)
    ux = (a2 * (b[1] - c[1]) + b2 * (c[1] - a[1]) + c2 * (a[1] - b[1])) / d
    uy = (a2 * (c[0] - b[0]) + b2 * (a[0] - c[0]) + c2 * (b[0] - a[0])) / d
    return jnp.stack([ux, uy]), ok


def defend_goal_thesis(ctx, i):
    """Seed 001's DEFEND_GOAL: go to the circumcentre of (own goalie, the goal post farther from
    the goalie, ball); the formation position instead when that point is > 10 m from it, our side
    reaches the ball first, the ball is at x' < -34, or a teammate is faster or closer to the ball."""
    fr, p, v, body = _self(ctx, i)
    dt = p.dtype
    P = ctx.num_players
    idx = jnp.arange(P)
    mates = (ctx.side == ctx.side[i]) & (idx != i) & ctx.world.enabled
    gk = mates & ctx.goalie
    has_gk = jnp.any(gk)
    gpos = jnp.where(has_gk, fr.pos[jnp.argmax(gk)], jnp.asarray([-GOAL_X, 0.0], dt))
    post_a = jnp.asarray([-GOAL_X, GOAL_HW], dt)
    post_b = jnp.asarray([-GOAL_X, -GOAL_HW], dt)
    far = jnp.where(safe_norm(post_a - gpos) >= safe_norm(post_b - gpos), post_a, post_b)
    cc, cc_ok = _circumcentre(gpos, far, fr.ball_pos)
    home_w, _ = home_and_power(ctx, i)
    home = home_w * fr.sign
    self_min, mate_min, opp_min = team_reach(ctx, i)
    closer = jnp.any(mates & ~ctx.goalie & (ctx.ball_dist < ctx.ball_dist[i]))
    fallback = (~cc_ok) | (safe_norm(cc - home) > 10.0) | (jnp.minimum(self_min, mate_min) < opp_min) | (fr.ball_pos[0] < -34.0) | (mate_min < self_min) | closer
    tgt = jnp.where(fallback, home, cc)
    c = go_to(ctx, i, tgt, 0.25, ctx.pp.max_dash_power)
    return with_ok(c, c.ok | ctx.world.coll_post[i])


def block(ctx, i):
    """Seed 001's BLOCK (Marlik block): intercept if we reach the ball first or within one cycle
    of the opponents; else tackle if its probability >= 0.85; else stand on the line from the
    dribbler (the opponent nearest the ball) towards its predicted target (-52.5, 0.95 y), or the
    goal centre within 20 m, half-way between (1.5 .. 8 m ahead of the dribbler), turned sideways
    to the ball when there."""
    fr, p, v, body = _self(ctx, i)
    dt = p.dtype
    P = ctx.num_players
    opps = (ctx.side != ctx.side[i]) & ctx.world.enabled
    self_min, mate_min, opp_min = team_reach(ctx, i)
    first = self_min <= opp_min + 1
    prob, tdir = tackle_choice(ctx, i)
    do_tackle = (prob >= 0.85) & ~ctx.kickable[i]
    dd = jnp.where(opps, safe_norm(fr.pos - fr.ball_pos), jnp.inf)
    k = jnp.argmin(dd)
    drib = fr.pos[k]
    close = safe_norm(drib - jnp.asarray([-GOAL_X, 0.0], dt)) < 20.0
    goal_t = jnp.where(close, jnp.asarray([-GOAL_X, 0.0], dt), jnp.stack([jnp.asarray(-GOAL_X, dt), 0.95 * drib[1]]))
    u = safe_unit(goal_t - drib)
    ahead = jnp.clip(0.5 * safe_norm(p - drib), 1.5, jnp.minimum(8.0, safe_norm(goal_t - drib)))
    tgt = drib + u * ahead
    g = go_to(ctx, i, tgt, 0.5, ctx.pp.max_dash_power)
    ba = vec_angle(fr.ball_pos - p)
    side_a = wrap_angle(ba + jnp.pi / 2.0)
    side_b = wrap_angle(ba - jnp.pi / 2.0)
    want = jnp.where(jnp.abs(wrap_angle(side_a - body)) <= jnp.abs(wrap_angle(side_b - body)), side_a, side_b)
    rel = wrap_angle(want - body)
    sideways = turn_cmd(ctx, i, rel, jnp.abs(rel) >= deg2rad(1.0))
    stand = select(g.ok, g, sideways)
    c = first_of([(first & ~ctx.kickable[i], intercept(ctx, i)), (do_tackle, cmd_tackle(tdir, True))], stand)
    del P
    return with_ok(c, c.ok | ctx.world.coll_post[i])


__all__ = [
    "BodyCmd",
    "SkillContext",
    "Frame",
    "Kin",
    "ShotPlan",
    "PassSet",
    "DribbleSet",
    "SelfPassSet",
    "make_context",
    "select",
    "first_of",
    "to_commands",
    "cmd_none",
    "cmd_dash",
    "cmd_turn",
    "cmd_kick",
    "cmd_tackle",
    "cmd_catch",
    "go_to",
    "turn_cmd",
    "turn_to_point",
    "kick_rate",
    "kick_accel_cmd",
    "smart_kick",
    "smart_kick_info",
    "intercept",
    "control_radius",
    "team_reach",
    "reach_ok",
    "ray_reach",
    "dash_dist",
    "ball_path",
    "field_eval",
    "shot_plan",
    "shoot",
    "shoot_info",
    "shoot_with_plan",
    "shoot_with_plan_info",
    "kick_intent",
    "dribble_info",
    "pass_candidates",
    "pass_to",
    "forced_pass_point",
    "dribble_search",
    "self_pass_search",
    "dribble_to",
    "hold_ball",
    "dribble",
    "move",
    "go_to_ball",
    "reorient",
    "noop",
    "catch",
    "reduce_angle_to_goal",
    "defend_goal",
    "mark_player",
    "intercept_behaviour",
    "kick_to",
    "move_to",
    "dribble_to_behaviour",
    "go_to_ball_thesis",
    "defend_goal_thesis",
    "block",
    "tackle_choice",
    "formation_home",
    "normal_dash_power",
    "home_and_power",
    "recovery_mode",
    "offside_line",
    "opponent_kickable",
    "hard_kick_at_goal",
]
