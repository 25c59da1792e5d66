"""The behaviours' shared vocabulary: constants, :class:`BodyCmd` (one body command and HFO's success
flag), :class:`SkillContext` (the world, parameters, layout and the per-cycle intercept table, built
once per game), player frames and the linear reach model."""

from __future__ import annotations

import math
from typing import Any, Tuple

import jax
import jax.numpy as jnp
import numpy as np
from flax import struct

from jaxsoccer import physics as ph
from jaxsoccer.physics import per_player
from jaxsoccer.sim import field
from jaxsoccer.sim.vecmath import polar, safe_norm, wrap_angle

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
MEMORY_WIDTH = 8  # columns of a player's memory row (EnvState.npc_memory)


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


def cmd_tackle(direction_deg, ok=True, foul=False):
    """A tackle towards ``direction_deg``; ``foul`` marks it as a foul tackle (``(tackle dir on)``,
    carried in the otherwise unused power slot as 1; :func:`commands_of` turns it into the flag)."""
    d = jnp.asarray(direction_deg)
    return BodyCmd.make(ph.TACKLE, jnp.where(jnp.asarray(foul), 1.0, 0.0).astype(d.dtype), d, ok, d.dtype)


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


def commands_of(kind, power, angle, dtype=None) -> ph.Commands:
    """(P,) command kinds, powers and angles of body commands -> physics.Commands for one cycle (a
    TACKLE whose power slot holds 1 is a foul tackle, see :func:`cmd_tackle`)."""
    kind = jnp.asarray(kind, jnp.int32)
    power = jnp.asarray(power)
    foul = (kind == ph.TACKLE) & (power > 0.5)
    power = jnp.where(kind == ph.TACKLE, 0.0, power).astype(power.dtype)
    return ph.Commands.make(kind, power, angle, foul=foul, dtype=dtype if dtype is not None else power.dtype)


def to_commands(cmds: BodyCmd, dtype=None) -> ph.Commands:
    """A (P,) BodyCmd batch -> physics.Commands for one cycle."""
    return commands_of(cmds.kind, cmds.power, cmds.angle, dtype)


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
    return Frame(
        pos=world.pos * s, vel=world.vel * s, body=body, ball_pos=world.ball_pos * s, ball_vel=world.ball_vel * s, ball_path=path * s, sign=jnp.asarray(s, dt)
    )


@struct.dataclass
class SkillContext:
    """Everything a behaviour needs for one game and one cycle (a pytree; static slot tuples).

    Per-player arrays are (P,) in slot order. ``reach`` is the intercept-table estimate each
    player makes of itself (cycles it needs to control the free-rolling ball, ``K_REACH`` when not
    within the horizon; librcsc's ``SelfInterceptV13``) and ``reach_pt`` the ball position
    there (world frame; only ball positions on the pitch count); ``reach_other`` is the estimate
    the other players make of it (librcsc's ``PlayerIntercept``). Both are one estimate under the
    default ``EnvConfig.intercept_model = 'uniform'``; ``'librcsc'`` gives them librcsc's margins
    (:func:`reach_radii`).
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
    reach_other: jax.Array
    reach_pt: jax.Array
    memory: jax.Array
    # (direction (P,), found (P,)) of agent2d's tackle search for some slots, computed before a
    # vmap over those slots (``behaviours.high_level.plan_tackles``); None: none computed
    tackle_plan: Any = None
    offense_slots: Tuple[int, ...] = struct.field(pytree_node=False, default=())
    defense_slots: Tuple[int, ...] = struct.field(pytree_node=False, default=())
    goalie_slot: int = struct.field(pytree_node=False, default=-1)
    dense: bool = struct.field(pytree_node=False, default=False)  # planners' inner branches as lax.cond (differentiable mode)
    tackle_plan_prob: float = struct.field(pytree_node=False, default=None)  # the threshold tackle_plan was computed for

    @classmethod
    def create(cls, world: ph.World, params, layout, memory=None, dense: bool = False) -> "SkillContext":
        """Build the context for ``world`` (global frame) with EnvParams ``params`` and the static
        ``layout`` (params.Layout). Computes both team frames and the intercept table. ``dense``
        (EnvConfig.differentiable): the planners' inner conditionals stay plain ``lax.cond``."""
        return make_context(world, params, layout, memory, dense)

    @property
    def num_players(self) -> int:
        return self.world.num_players

    @property
    def pp(self) -> ph.PhysicsParams:
        return self.params.physics if hasattr(self.params, "physics") else self.params

    def frame(self, i) -> Frame:
        """Own-frame view of player ``i``'s team. A static slot ``i`` picks the view at trace time
        (a static slice; most callers pass one), a traced one selects between the two views."""
        if isinstance(i, (int, np.integer)) and self.offense_slots + self.defense_slots:
            t = 0 if int(i) in self.offense_slots else 1
            return jax.tree_util.tree_map(lambda a: a[t], self.views)
        d = self.side[i] < 0
        return jax.tree_util.tree_map(lambda a: jnp.where(d, a[1], a[0]), self.views)


def ball_path(ball_pos, ball_vel, n, decay):
    """Free-rolling ball positions after ``n`` cycles (``n`` any shape): b + v (1 - d^n) / (1 - d)."""
    n = jnp.asarray(n, ball_pos.dtype)
    f = (1.0 - decay**n) / (1.0 - decay)
    return ball_pos + ball_vel * f[..., None]


def make_context(world: ph.World, params, layout, memory=None, dense: bool = False) -> SkillContext:
    pp = params.physics if hasattr(params, "physics") else params
    side, unum, goalie, is_agent = layout.arrays()
    P = world.num_players
    dt = world.pos.dtype
    side = jnp.asarray(side, jnp.int32)
    goalie_a = jnp.asarray(goalie, bool)
    path = ball_path(world.ball_pos, world.ball_vel, jnp.arange(K_REACH), pp.ball_decay)  # (K, 2)
    views = jax.tree_util.tree_map(lambda a, b: jnp.stack([a, b]), _frame(world, path, 1.0), _frame(world, path, -1.0))
    acc = per_player(pp.dash_power_rate, P, dt) * pp.max_dash_power * world.effort
    decay = per_player(pp.player_decay, P, dt)
    inertia = per_player(pp.inertia_moment, P, dt)
    psize = per_player(pp.player_size, P, dt)
    kmargin = per_player(pp.kickable_margin, P, dt)
    kick_area = ph.kickable_area(pp, P, dt)
    kpr = per_player(pp.kick_power_rate, P, dt)
    bd = safe_norm(world.ball_pos[None, :] - world.pos)
    kickable = world.enabled & (bd <= kick_area - HFO_KICK_BUFFER)
    srv_kick = world.enabled & (bd < kick_area)
    frozen = (world.tackle_cycles > 0) | (world.foul_charge_cycles > 0)
    # intercept table: every player against the predicted free ball path (frame-invariant)
    kin = Kin.create(world.pos, world.vel, world.body, acc, decay, inertia, back_ok=goalie_a)
    own_pts = path[:, None, :] * side[None, :, None].astype(dt)  # (K, P, 2) in each player's own frame
    in_own_pen = (own_pts[..., 0] <= -PEN_X) & (jnp.abs(own_pts[..., 1]) <= PEN_HW)
    in_pen = goalie_a[None, :] & in_own_pen
    # only ball positions on the pitch count (a ball over a line has left play: goal / out)
    on_pitch = (jnp.abs(path[:, 0]) <= field.HALF_LENGTH) & (jnp.abs(path[:, 1]) <= field.HALF_WIDTH)
    on_pitch = jnp.cumprod(on_pitch.astype(jnp.int32)) > 0  # once out, out (straight path)
    cycles = jnp.arange(K_REACH, dtype=dt)[:, None]

    def first_reach(radius, **model):
        ok = reach_ok(kin, path[:, None, :], cycles, radius, **model) & world.enabled[None, :] & on_pitch[:, None]  # (K, P)
        return jnp.where(jnp.any(ok, 0), jnp.argmax(ok, 0), K_REACH).astype(jnp.int32)

    if getattr(layout, "intercept_model", "uniform") == "librcsc":
        r_self, r_other = reach_radii(pp, kick_area, in_pen)
        reach = first_reach(r_self)
        reach_other = first_reach(r_other, max_turns=OTHER_MAX_TURNS, back_within=OTHER_BACK_WITHIN)
    else:  # one estimate for everybody: HFO's kickable distance, the goalie's catch reach in its area
        reach = reach_other = first_reach(jnp.where(in_pen, catch_reach(pp), (kick_area - HFO_KICK_BUFFER)[None, :]))
    reach_pt = path[jnp.minimum(reach, K_REACH - 1)]
    mem = jnp.zeros((P, MEMORY_WIDTH), dt) if memory is None else memory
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
        reach_other=reach_other,
        reach_pt=reach_pt,
        memory=mem,
        offense_slots=tuple(layout.offense_slots),
        defense_slots=tuple(layout.defense_slots),
        goalie_slot=int(layout.goalie_slot),
        dense=bool(dense),
    )


def hfo_kickable_distance(pp, num_players: int, dtype=jnp.float32):
    """(P,) HFO's own kickable test (hfo.md section 2, feature 5): the server's kickable area less
    the world model's 0.055 m buffer, 1.03 m by default. Actions, rewards, features and the
    behaviours all take it from here."""
    return ph.kickable_area(pp, num_players, dtype) - HFO_KICK_BUFFER


def catch_area(pp):
    """The server's catchable area as librcsc measures it: the catch rectangle's diagonal (m)."""
    return jnp.sqrt(pp.catchable_area_l**2 + (pp.catchable_area_w / 2) ** 2)


def catch_reach(pp):
    """Distance (m) at which the scripted goalie catches: the catch area's diagonal minus 0.05."""
    return catch_area(pp) - 0.05


# librcsc SelfInterceptV13's margins inside the control area (kickable or catchable) by cycle:
# one step 0.075 (predictOneDashAdjust), short steps 0.15 (control_area_buf, cycles 2-5), long
# steps 0.225 (canReachAfterDash: the larger of control_area - 0.225 and control_area - 0.2 - noise)
SELF_BUFFER_ONE, SELF_BUFFER_SHORT, SELF_BUFFER_LONG, SHORT_STEPS = 0.075, 0.15, 0.225, 5
# librcsc PlayerIntercept (the estimate of every other player): at most one turn, and within 5 m
# of the ball a target behind the body counts as reachable by back dashes
OTHER_MAX_TURNS, OTHER_BACK_WITHIN = 1, 5.0


def reach_radii(pp, kick_area, goalie_in_pen):
    """(self radius (K, P), other radius (K, P)) of the intercept table: how close to the ball's
    predicted position at cycle k a player must get to count as reaching it.

    librcsc estimates the agent's own interception cautiously (``SelfInterceptV13``: the control
    area less 0.075 m for one dash, 0.15 m for cycles 2-5 and 0.225 m from cycle 6) and everybody
    else's generously (``PlayerIntercept``: the whole control area). The control area is the
    kickable area (1.085 m), or the catchable area (1.30 m) for a goalie in the penalty area it
    defends. Cycle 0 keeps the current-state tests: HFO's kickable distance (1.03 m) for the
    self, the goalie's catch reach (1.25 m) in its area."""
    k = jnp.arange(K_REACH)[:, None]
    dt = kick_area.dtype
    buf = jnp.where(k == 1, SELF_BUFFER_ONE, jnp.where(k <= SHORT_STEPS, SELF_BUFFER_SHORT, SELF_BUFFER_LONG)).astype(dt)
    area = jnp.where(goalie_in_pen, catch_area(pp), kick_area[None, :])
    now = jnp.where(goalie_in_pen, catch_reach(pp), (kick_area - HFO_KICK_BUFFER)[None, :])
    return jnp.where(k == 0, now, area - buf), jnp.where(k == 0, now, area)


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
    return acc / (1.0 - decay) * (m - decay * (1.0 - decay**m) / (1.0 - decay))


def reach_ok(kin: Kin, pts, n, radius, extra=0.0, max_turns: int = 3, back_within: float = 0.0):
    """Can each player get within ``radius`` of the point ``pts`` within ``n`` cycles?

    ``pts`` (..., 2) broadcast against the player axis: pass (..., 1, 2) or (..., Q, 2); ``n``
    (cycles, float) broadcastable to (..., Q); ``radius`` broadcastable to (..., Q); ``extra``
    cycles added to the player's time (negative: the player starts later). Returns (..., Q) bool.
    Model: drift of the current velocity over n cycles plus (n - turns) full dashes along the line
    to the point; turns = 0 if the body already points within max(12 deg, asin(r / d)) of it (or
    of its reverse where back dashes are allowed), 1 if within the first turn's inertia limit
    180 / (1 + inertia |v|), 2 if within that plus the second turn's limit (at speed |v| decay),
    else 3. ``max_turns`` (static) caps that count (librcsc's estimate of other players turns at
    most once); within ``back_within`` metres of the point every player may dash backwards
    instead of turning (librcsc's other players within 5 m). (Written component-wise: reductions
    over a size-2 axis break XLA's CPU fusion.)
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
    back = kin.back_ok | (dist < back_within) if back_within > 0.0 else kin.back_ok
    no_turn = (dot >= lim) | (back & (-dot >= lim))
    one_turn = dot >= dist * kin.cos_mt
    two_turn = dot >= dist * kin.cos_mt2
    dd = lambda k: dash_dist(kin.acc, kin.decay, m - min(k, max_turns))
    avail = jnp.where(no_turn, dd(0.0), jnp.where(one_turn, dd(1.0), jnp.where(two_turn, dd(2.0), dd(3.0))))
    return (need <= avail) & (m >= 0)


def kin_of(ctx: SkillContext, fr: Frame, idx):
    return Kin.create(fr.pos[idx], fr.vel[idx], fr.body[idx], ctx.acc[idx], ctx.decay[idx], ctx.inertia[idx], back_ok=ctx.goalie[idx])


def team_sets(ctx: SkillContext, i, side=None):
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


def own_state(ctx, i):
    fr = ctx.frame(i)
    return fr, fr.pos[i], fr.vel[i], fr.body[i]


def control_radius(ctx, i, pt_own):
    """The radius the intercept table uses for player i at ``pt_own``: the goalie's catch reach
    inside the penalty area it defends, else HFO's kickable distance (1.03 m)."""
    in_pen = (pt_own[0] <= -PEN_X) & (jnp.abs(pt_own[1]) <= PEN_HW)
    return jnp.where(ctx.goalie[i] & in_pen, catch_reach(ctx.pp), ctx.kick_area[i] - HFO_KICK_BUFFER)
