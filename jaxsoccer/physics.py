"""rcssserver physics as pure JAX functions (the HFO server: rcssserver 15.2.2 fork; v19 selectable).

One call of :func:`step` is one simulator cycle of ``shared/spec/physics.md`` section 3:
body commands (dash, turn, kick, tackle, catch) read the previous cycle's state, then every
object moves (acceleration clamp, speed clamp, noise, wind, goal-post bounce, position update,
decay), then ball-player and player-player collisions are resolved, then stamina is updated.
Players live in fixed-size arrays with an ``enabled`` mask, so unused slots change no result and
``jax.vmap`` over worlds (or over :class:`PhysicsParams`) works unchanged.

Units: metres, cycles, m/cycle, m/cycle^2. Command arguments are **degrees** (as the server
takes them); everything stored in :class:`World` is **radians** (body angle) and metres.

Randomness: ``step(..., key=None)`` is deterministic. With a key the noise model of spec section 10
is applied (movement, turn, kick and tackle noise; wind when ``wind_rand > 0``) and tackle / catch
success are drawn as the server draws them. Without a key they follow the per-player outcome
override in :class:`Commands`, else the deterministic rule of spec sections 7.2 / 7.3: success iff
the success probability exceeds 0.5. All random numbers of a step come from one
``jax.random.uniform`` call.

v15 / v19: the numeric differences (``min_dash_power``, ``dash_angle_step``, ``back_dash_rate``,
catch angle range) are fields of :class:`PhysicsParams`; ``PhysicsParams.v19()`` sets them. The
v19 deferred dash gives the same result as v15's immediate dash, so it needs no switch.

Differentiability contract (``jax.grad`` is pathwise, for a fixed key and a fixed outcome of every
discrete event):

* smooth: dash power and (with ``dash_angle_step = 0``) direction, turn moment, kick power and
  direction, tackle direction, initial positions and velocities, through decay, integration and the
  kick's distance/angle rate;
* zero gradient: the kickable gate, tackle/catch success, the catch teleport target's dependence
  on the ball is smooth but the decision is not, quantised dash directions (45 degrees in v15:
  the gradient w.r.t. the direction is exactly 0), the power / moment argument clamps outside their
  ranges, the acceleration and speed clamps when they bind (the gradient is that of the clamped
  vector), stamina floors and the dash's stamina limit;
* undefined at, finite near: collision onsets (the hard overlap test and the ``v <- -0.1 v`` flip
  are discontinuous in the state), goal-post bounces, and angle wrapping at +-pi. Zero vectors
  (rest, exact overlap) use the safe-norm pattern, so no NaN ever appears.
"""
from __future__ import annotations

import dataclasses
import math
from typing import Optional

import jax
import jax.numpy as jnp
import numpy as np
from flax import struct

from jaxsoccer import field
from jaxsoccer.vecmath import (
    deg2rad,
    float_dtype,
    polar,
    rotate,
    safe_atan2,
    safe_norm,
    safe_pow,
    safe_unit,
    vec_angle,
    wrap_angle,
)

# Body command kinds (one per player per cycle).
NONE, DASH, TURN, KICK, TACKLE, CATCH = 0, 1, 2, 3, 4, 5
COMMAND_NAMES = ("none", "dash", "turn", "kick", "tackle", "catch")

# Sides.
LEFT, RIGHT = 1, -1  # HFO: offense = left team (attacks +x), defense = right team

# Number of uniform draws per object per step (one block per step, see ``_draws``).
_N_DRAWS = 12
N_DRAWS = _N_DRAWS


def _is_concrete_number(v):
    # JAX rebuilds pytrees with other leaves (tracers, batching flags, sentinels): only concrete
    # numbers are validated; booleans never are parameter values.
    if isinstance(v, (jax.core.Tracer, bool, np.bool_)):
        return False
    try:
        np.asarray(v, dtype=np.float64)
    except (TypeError, ValueError):
        return False
    return True


# field -> (low, high, low_inclusive, high_inclusive); None = unbounded.
_RANGES = {
    "ball_size": (0.0, None, False, True),
    "ball_decay": (0.0, 1.0, True, True),
    "ball_rand": (0.0, None, True, True),
    "ball_weight": (0.0, None, False, True),
    "ball_speed_max": (0.0, None, False, True),
    "ball_accel_max": (0.0, None, False, True),
    "player_accel_max": (0.0, None, False, True),
    "player_rand": (0.0, None, True, True),
    "player_weight": (0.0, None, False, True),
    "player_size": (0.0, None, False, True),
    "player_decay": (0.0, 1.0, True, True),
    "player_speed_max": (0.0, None, False, True),
    "inertia_moment": (0.0, None, True, True),
    "dash_power_rate": (0.0, None, True, True),
    "kick_power_rate": (0.0, None, True, True),
    "kickable_margin": (0.0, None, False, True),
    "kick_rand": (0.0, None, True, True),
    "extra_stamina": (0.0, None, True, True),
    "effort_max": (0.0, 1.0, False, True),
    "effort_min": (0.0, 1.0, False, True),
    "stamina_inc_max": (0.0, None, True, True),
    "catchable_area_l_stretch": (1.0, None, True, True),
    "max_dash_power": (None, None, True, True),
    "min_dash_power": (None, None, True, True),
    "max_dash_angle": (-180.0, 180.0, True, True),
    "min_dash_angle": (-180.0, 180.0, True, True),
    "dash_angle_step": (0.0, 360.0, True, True),
    "side_dash_rate": (0.0, 1.0, True, True),
    "back_dash_rate": (0.0, 1.0, True, True),
    "maxmoment": (-180.0, 180.0, True, True),
    "minmoment": (-180.0, 180.0, True, True),
    "maxpower": (0.0, None, False, True),
    "minpower": (None, 0.0, True, True),
    "tackle_dist": (0.0, None, True, True),
    "tackle_back_dist": (0.0, None, True, True),
    "tackle_width": (0.0, None, False, True),
    "tackle_exponent": (0.0, None, False, True),
    "tackle_cycles": (0.0, None, True, True),
    "tackle_power_rate": (0.0, None, True, True),
    "max_tackle_power": (0.0, None, True, True),
    "max_back_tackle_power": (0.0, None, True, True),
    "tackle_rand_factor": (0.0, None, True, True),
    "foul_exponent": (0.0, None, False, True),
    "foul_cycles": (0.0, None, True, True),
    "catchable_area_l": (0.0, None, False, True),
    "catchable_area_w": (0.0, None, False, True),
    "catch_probability": (0.0, 1.0, True, True),
    "catch_ban_cycle": (0.0, None, True, True),
    "min_catch_angle": (-180.0, 180.0, True, True),
    "max_catch_angle": (-180.0, 180.0, True, True),
    "stamina_max": (0.0, None, False, True),
    "recover_init": (0.0, 1.0, True, True),
    "recover_dec_thr": (0.0, 1.0, True, True),
    "recover_dec": (0.0, None, True, True),
    "recover_min": (0.0, 1.0, True, True),
    "effort_dec_thr": (0.0, 1.0, True, True),
    "effort_dec": (0.0, None, True, True),
    "effort_inc_thr": (0.0, 1.0, True, True),
    "effort_inc": (0.0, None, True, True),
    "wind_force": (0.0, None, True, True),
    "wind_dir": (-360.0, 360.0, True, True),
    "wind_rand": (0.0, None, True, True),
    "wind_weight": (0.0, None, False, True),
    "slowness_on_top_for_left_team": (0.0, None, False, True),
    "slowness_on_top_for_right_team": (0.0, None, False, True),
    "goal_width": (0.0, 2 * field.HALF_WIDTH, False, True),
}

# Parameters that belong to the player type (heterogeneous types): scalar or one value per player.
PLAYER_TYPE_FIELDS = (
    "player_size",
    "player_decay",
    "player_speed_max",
    "inertia_moment",
    "dash_power_rate",
    "kick_power_rate",
    "kickable_margin",
    "kick_rand",
    "extra_stamina",
    "effort_max",
    "effort_min",
    "stamina_inc_max",
    "catchable_area_l_stretch",
)


def _fmt_range(lo, hi, lo_inc, hi_inc):
    left = "-inf" if lo is None else f"{lo:g}"
    right = "inf" if hi is None else f"{hi:g}"
    return ("[" if lo_inc and lo is not None else "(") + left + ", " + right + ("]" if hi_inc and hi is not None else ")")


@struct.dataclass
class PhysicsParams:
    """Every server / player-type parameter the physics uses, with rcssserver's names and the HFO
    server's (v15) defaults (spec section 14). A traced pytree: ``jax.vmap`` over a batch of params
    works (domain randomisation). Player-type fields (``PLAYER_TYPE_FIELDS``) may be scalars or
    per-player arrays of shape ``(P,)``. Angles are degrees, lengths metres.

    Construction with concrete values validates every field and raises ``ValueError`` naming the
    field, its value and the allowed range.
    """

    # ball
    ball_size: float = 0.085
    ball_decay: float = 0.94
    ball_rand: float = 0.05
    ball_weight: float = 0.2
    ball_speed_max: float = 3.0
    ball_accel_max: float = 2.7
    # players (server)
    player_accel_max: float = 1.0
    player_rand: float = 0.1
    player_weight: float = 60.0
    # player type 0
    player_size: float = 0.3
    player_decay: float = 0.4
    player_speed_max: float = 1.05
    inertia_moment: float = 5.0
    dash_power_rate: float = 0.006
    kick_power_rate: float = 0.027
    kickable_margin: float = 0.7
    kick_rand: float = 0.1
    extra_stamina: float = 50.0
    effort_max: float = 1.0
    effort_min: float = 0.6
    stamina_inc_max: float = 45.0
    catchable_area_l_stretch: float = 1.0
    # dash
    max_dash_power: float = 100.0
    min_dash_power: float = -100.0
    max_dash_angle: float = 180.0
    min_dash_angle: float = -180.0
    dash_angle_step: float = 45.0
    side_dash_rate: float = 0.4
    back_dash_rate: float = 0.6
    # turn (moment) and kick (power); the kick direction uses the moment range
    maxmoment: float = 180.0
    minmoment: float = -180.0
    maxpower: float = 100.0
    minpower: float = -100.0
    # tackle
    tackle_dist: float = 2.0
    tackle_back_dist: float = 0.0
    tackle_width: float = 1.25
    tackle_exponent: float = 6.0
    tackle_cycles: float = 10.0
    tackle_power_rate: float = 0.027
    max_tackle_power: float = 100.0
    max_back_tackle_power: float = 0.0
    tackle_rand_factor: float = 2.0
    foul_exponent: float = 10.0
    foul_cycles: float = 5.0
    # goalie catch
    catchable_area_l: float = 1.2
    catchable_area_w: float = 1.0
    catch_probability: float = 1.0
    catch_ban_cycle: float = 5.0
    min_catch_angle: float = -180.0  # v19: -90
    max_catch_angle: float = 180.0  # v19: +90
    # stamina
    stamina_max: float = 8000.0
    stamina_capacity: float = 130600.0  # negative disables the capacity limit
    recover_init: float = 1.0
    recover_dec_thr: float = 0.3
    recover_dec: float = 0.002
    recover_min: float = 0.5
    effort_dec_thr: float = 0.3
    effort_dec: float = 0.005
    effort_inc_thr: float = 0.6
    effort_inc: float = 0.01
    # wind (off by default)
    wind_force: float = 0.0
    wind_dir: float = 0.0
    wind_rand: float = 0.0
    wind_weight: float = 10000.0
    # misc
    slowness_on_top_for_left_team: float = 1.0
    slowness_on_top_for_right_team: float = 1.0
    goal_width: float = 14.02

    def __post_init__(self):
        # Runs also when JAX rebuilds the pytree under tracing; validate concrete values only.
        values = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        if not all(_is_concrete_number(v) for v in values.values()):
            return
        for name, (lo, hi, lo_inc, hi_inc) in _RANGES.items():
            arr = np.asarray(values[name], dtype=np.float64)
            bad = ~np.isfinite(arr)
            if lo is not None:
                bad |= (arr < lo) if lo_inc else (arr <= lo)
            if hi is not None:
                bad |= (arr > hi) if hi_inc else (arr >= hi)
            if np.any(bad):
                raise ValueError(
                    f"PhysicsParams.{name} = {values[name]!r} is out of range; allowed: {_fmt_range(lo, hi, lo_inc, hi_inc)}"
                )
        pairs = [
            ("min_dash_power", "max_dash_power"),
            ("min_dash_angle", "max_dash_angle"),
            ("minmoment", "maxmoment"),
            ("min_catch_angle", "max_catch_angle"),
            ("effort_min", "effort_max"),
        ]
        for lo_name, hi_name in pairs:
            if np.any(np.asarray(values[lo_name]) > np.asarray(values[hi_name])):
                raise ValueError(
                    f"PhysicsParams.{lo_name} = {values[lo_name]!r} exceeds {hi_name} = {values[hi_name]!r}; "
                    f"allowed: {lo_name} <= {hi_name}"
                )

    @classmethod
    def hfo(cls, **overrides) -> "PhysicsParams":
        """The HFO server (rcssserver 15.2.2 fork) defaults; this is also ``PhysicsParams()``."""
        return cls(**overrides)

    @classmethod
    def v19(cls, **overrides) -> "PhysicsParams":
        """rcssserver 19 defaults: no negative dash power, 1-degree dash steps, back rate 0.7,
        catch direction limited to [-90, 90] degrees."""
        base = dict(min_dash_power=0.0, dash_angle_step=1.0, back_dash_rate=0.7, min_catch_angle=-90.0, max_catch_angle=90.0)
        base.update(overrides)
        return cls(**base)

    def deterministic(self) -> "PhysicsParams":
        """HFO's ``--deterministic``: player_rand = ball_rand = kick_rand = wind_rand = 0."""
        return self.replace(player_rand=0.0, ball_rand=0.0, kick_rand=0.0, wind_rand=0.0)

    @property
    def kickable_area(self):
        """player_size + ball_size + kickable_margin (1.085 m for type 0)."""
        return self.player_size + self.ball_size + self.kickable_margin


@struct.dataclass
class World:
    """The simulator state: one ball and P player slots (fixed-size arrays, ``enabled`` mask).

    Positions in metres (global frame), velocities in m/cycle as stored by the server (after decay),
    ``body`` in radians. Counters are cycles. The collision flags and the ``kicked`` / ``tackled`` /
    ``caught`` event flags describe the last step (HFO's low-level features 9-11 read the collision
    flags; the referee's statistics read the events).
    """

    ball_pos: jax.Array  # (2,)
    ball_vel: jax.Array  # (2,)
    ball_coll_post: jax.Array  # () bool
    pos: jax.Array  # (P, 2)
    vel: jax.Array  # (P, 2)
    body: jax.Array  # (P,) radians
    stamina: jax.Array  # (P,)
    effort: jax.Array  # (P,)
    recovery: jax.Array  # (P,)
    capacity: jax.Array  # (P,) stamina capacity left
    tackle_cycles: jax.Array  # (P,) int32, frozen while > 0
    foul_charge_cycles: jax.Array  # (P,) int32, frozen while > 0 (no foul referee in HFO)
    catch_ban: jax.Array  # (P,) int32, catches refused while > 0
    coll_ball: jax.Array  # (P,) bool, collided with the ball in the last step
    coll_player: jax.Array  # (P,) bool, collided with another player
    coll_post: jax.Array  # (P,) bool, collided with a goal post
    kicked: jax.Array  # (P,) bool, a kick accelerated the ball in the last step
    tackled: jax.Array  # (P,) bool, a tackle succeeded in the last step
    caught: jax.Array  # (P,) bool, a catch succeeded in the last step
    enabled: jax.Array  # (P,) bool
    side: jax.Array  # (P,) int32, +1 left (HFO offense), -1 right (HFO defense)
    unum: jax.Array  # (P,) int32 uniform number
    goalie: jax.Array  # (P,) bool
    cycle: jax.Array  # () int32

    @property
    def num_players(self) -> int:
        return self.pos.shape[-2]


def new_world(
    num_players: int,
    *,
    side=None,
    unum=None,
    goalie=None,
    enabled=None,
    params: Optional[PhysicsParams] = None,
    dtype=None,
) -> World:
    """A world with every object at the origin and at rest, full stamina, no counters running.

    ``side`` defaults to all left (+1), ``unum`` to 1..P, ``goalie`` to False, ``enabled`` to True.
    Use :func:`place` to put the objects where they belong.
    """
    if num_players < 0:
        raise ValueError(f"num_players = {num_players} must be >= 0")
    p = PhysicsParams() if params is None else params
    dt = float_dtype() if dtype is None else dtype
    P = int(num_players)

    def full(v, d=dt):
        return jnp.broadcast_to(jnp.asarray(v, d), (P,))

    side = full(LEFT if side is None else side, jnp.int32)
    return World(
        ball_pos=jnp.zeros((2,), dt),
        ball_vel=jnp.zeros((2,), dt),
        ball_coll_post=jnp.asarray(False),
        pos=jnp.zeros((P, 2), dt),
        vel=jnp.zeros((P, 2), dt),
        body=jnp.zeros((P,), dt),
        stamina=full(p.stamina_max),
        effort=full(p.effort_max),
        recovery=full(p.recover_init),
        capacity=full(p.stamina_capacity),
        tackle_cycles=jnp.zeros((P,), jnp.int32),
        foul_charge_cycles=jnp.zeros((P,), jnp.int32),
        catch_ban=jnp.zeros((P,), jnp.int32),
        coll_ball=jnp.zeros((P,), bool),
        coll_player=jnp.zeros((P,), bool),
        coll_post=jnp.zeros((P,), bool),
        kicked=jnp.zeros((P,), bool),
        tackled=jnp.zeros((P,), bool),
        caught=jnp.zeros((P,), bool),
        enabled=full(True if enabled is None else enabled, bool),
        side=side,
        unum=jnp.arange(1, P + 1, dtype=jnp.int32) if unum is None else full(unum, jnp.int32),
        goalie=full(False if goalie is None else goalie, bool),
        cycle=jnp.asarray(0, jnp.int32),
    )


def place(
    world: World,
    player_pos=None,
    *,
    mask=None,
    ball_pos=None,
    ball_vel=None,
    body=None,
    recover: bool = False,
    params: Optional[PhysicsParams] = None,
) -> World:
    """Teleport objects (rcssserver's ``move`` as the referee uses it at resets); not a command.

    ``player_pos`` (P, 2) metres is applied to the players selected by ``mask`` (default: all), which
    also get zero velocity. ``ball_pos`` / ``ball_vel`` set the ball (velocity 0 unless given when a
    position is given). ``body`` (P,) radians, if given, sets the selected players' body angles
    (HFO's reset keeps them). ``recover=True`` restores stamina, effort, recovery and capacity of
    the selected players ("recover all"). Countdowns (tackle, catch ban) are untouched, as in HFO.
    """
    P = world.num_players
    m = jnp.ones((P,), bool) if mask is None else jnp.broadcast_to(jnp.asarray(mask, bool), (P,))
    w = world
    if player_pos is not None:
        pp = jnp.broadcast_to(jnp.asarray(player_pos, w.pos.dtype), (P, 2))
        w = w.replace(pos=jnp.where(m[:, None], pp, w.pos), vel=jnp.where(m[:, None], 0.0, w.vel))
    if body is not None:
        b = jnp.broadcast_to(jnp.asarray(body, w.body.dtype), (P,))
        w = w.replace(body=jnp.where(m, wrap_angle(b), w.body))
    if ball_pos is not None:
        w = w.replace(
            ball_pos=jnp.asarray(ball_pos, w.ball_pos.dtype),
            ball_vel=jnp.zeros_like(w.ball_vel) if ball_vel is None else jnp.asarray(ball_vel, w.ball_vel.dtype),
        )
    elif ball_vel is not None:
        w = w.replace(ball_vel=jnp.asarray(ball_vel, w.ball_vel.dtype))
    if recover:
        p = PhysicsParams() if params is None else params
        dt = w.stamina.dtype
        w = w.replace(
            stamina=jnp.where(m, jnp.asarray(p.stamina_max, dt), w.stamina),
            effort=jnp.where(m, jnp.broadcast_to(jnp.asarray(p.effort_max, dt), (P,)), w.effort),
            recovery=jnp.where(m, jnp.asarray(p.recover_init, dt), w.recovery),
            capacity=jnp.where(m, jnp.asarray(p.stamina_capacity, dt), w.capacity),
        )
    return w


@struct.dataclass
class Commands:
    """One body command per player for one cycle.

    ``kind``: NONE, DASH, TURN, KICK, TACKLE or CATCH (int32). Arguments in the server's units:
    ``power`` is the dash or kick power; ``angle`` (degrees) is the dash direction, the turn moment,
    the kick direction, the tackle direction or the catch direction. ``foul`` marks a foul tackle.
    Arguments are clipped inside :func:`step` exactly as rcssserver clips them.

    Outcome overrides for the random events (replaying recorded games): ``tackle_outcome`` and
    ``catch_outcome`` are -1 (free: drawn with a key, else the deterministic rule), 0 (force
    failure) or 1 (force success). ``catch_collision`` is -1 (default rule: a successful catch
    counts the exact touch as a goalie-ball collision), 0 (no collision) or 1 (collision).
    """

    kind: jax.Array
    power: jax.Array
    angle: jax.Array
    foul: jax.Array
    tackle_outcome: jax.Array
    catch_outcome: jax.Array
    catch_collision: jax.Array

    @classmethod
    def make(cls, kind, power=0.0, angle=0.0, *, foul=False, tackle_outcome=-1, catch_outcome=-1, catch_collision=-1, num_players=None, dtype=None):
        """Broadcast the arguments to one common shape: ``(P,)`` for one cycle, ``(T, P)`` for a
        rollout. ``num_players`` fixes the last axis when every argument is a scalar."""
        dt = float_dtype() if dtype is None else dtype
        args = [kind, power, angle, foul, tackle_outcome, catch_outcome, catch_collision]
        shape = np.broadcast_shapes(*[np.shape(a) for a in args])
        if num_players is not None:
            shape = np.broadcast_shapes(shape, (int(num_players),))
        if shape == ():
            shape = (1,)

        def b(x, d):
            return jnp.broadcast_to(jnp.asarray(x, d), shape)

        return cls(
            kind=b(kind, jnp.int32),
            power=b(power, dt),
            angle=b(angle, dt),
            foul=b(foul, bool),
            tackle_outcome=b(tackle_outcome, jnp.int32),
            catch_outcome=b(catch_outcome, jnp.int32),
            catch_collision=b(catch_collision, jnp.int32),
        )

    @classmethod
    def none(cls, num_players: int, dtype=None) -> "Commands":
        """No body command for anyone."""
        return cls.make(NONE, num_players=num_players, dtype=dtype)


# ------------------------------------------------------------------------------------ internals


def _per_player(x, P, dtype):
    """A parameter as a (P,) array (scalars broadcast; per-player arrays pass through)."""
    return jnp.broadcast_to(jnp.asarray(x, dtype), (P,))


def _draws(key, n_obj, dtype):
    """All uniforms of one step in one call: (n_obj, _N_DRAWS) in [0, 1)."""
    return jax.random.uniform(key, (n_obj, _N_DRAWS), dtype)


def _polar_noise(u_r, u_phi, max_r):
    """rcssserver's polar noise: radius U(0, |max_r|), angle U(-pi, pi)."""
    return polar(jnp.abs(max_r) * u_r, (2.0 * u_phi - 1.0) * jnp.pi)


def _separation_eps(dtype):
    # rcssserver separates touching objects by 1e-10 m; in float32 that is below the rounding of a
    # position (about 4e-6 m at 50 m), so the overlap test would keep firing. 1e-5 m is far below
    # every tolerance and keeps separated objects separated.
    return 1e-10 if jnp.dtype(dtype) == jnp.float64 else 1e-5


def resolve_collisions(pos, vel, radius, enabled, iters: int, force=None, u_sep=None, *, early_exit: bool = True, active=None):
    """Spec section 8.1 on N objects (index 0 is the ball by convention, but nothing depends on it).

    ``pos``, ``vel`` (N, 2); ``radius``, ``enabled`` (N,). ``force`` (N, N) bool marks pairs that
    count as overlapping in the first iteration even when exactly touching (the catch-time touch,
    spec 7.3). ``u_sep`` (N,) uniforms pick the separation direction of exactly coincident pairs
    (measure zero; without it the direction is +x). ``active`` (scalar bool) skips the whole
    resolution when false.

    The server repeats "find overlaps, move every overlapping object to the mean of its separation
    targets" up to ``iters`` times and stops after an iteration without overlap. ``early_exit=True``
    checks for overlap before each iteration and stops when there is none (under ``vmap`` the batch
    runs as many iterations as its worst world needs, usually zero); ``early_exit=False`` always
    runs ``iters`` iterations, which gives the same result (an iteration without overlap changes
    nothing) and supports reverse-mode autodiff. Returns the new positions, the velocities
    (``v <- -0.1 v`` once for every object that collided) and the (N, N) matrix of pairs that
    collided in any iteration.
    """
    N = pos.shape[0]
    dt = pos.dtype
    eye = jnp.eye(N, dtype=bool)
    R = radius[:, None] + radius[None, :]
    h = R / 2 + _separation_eps(dt)
    pair_ok = enabled[:, None] & enabled[None, :] & ~eye
    forced = jnp.zeros((N, N), bool) if force is None else (force & pair_ok)
    go = jnp.asarray(True) if active is None else jnp.asarray(active)
    # Separation direction for coincident pairs, antisymmetric: u_ji = -u_ij.
    if u_sep is None:
        theta = jnp.zeros((N, N), dt)
    else:
        a = u_sep[:, None] + 0.6180339887 * u_sep[None, :]
        theta = (2.0 * (a - jnp.floor(a)) - 1.0) * jnp.pi
    upper = jnp.triu(jnp.ones((N, N), bool), 1)
    theta = jnp.where(upper, theta, theta.T + jnp.pi)
    rand_dir = polar(jnp.ones_like(theta), theta)

    def overlaps(p, first, k):
        pair_ok, R, _, _, go = k
        D = p[:, None, :] - p[None, :, :]
        over = pair_ok & (jnp.sum(D * D, -1) < R * R)
        if first is not False:  # (a static False reads nothing from outside: see run below)
            over = over | (forced & first)
        return over & go, D

    def separate(p, over, D, k):
        _, _, h, rand_dir, _ = k
        d = safe_norm(D)
        coincident = d < 2e-10
        u = jnp.where(coincident[..., None], rand_dir, D / jnp.where(coincident, 1.0, d)[..., None])
        target = (p[:, None, :] + p[None, :, :]) / 2 + h[..., None] * u
        w = over.astype(dt)
        cnt = jnp.sum(w, 1)
        tot = jnp.sum(w[..., None] * target, 1)
        hit = cnt > 0
        return jnp.where(hit[:, None], tot / jnp.where(hit, cnt, 1.0)[:, None], p)

    consts = (pair_ok, R, h, rand_dir, go)
    marked0 = jnp.zeros((N, N), bool)
    if early_exit:
        over0, D0 = overlaps(pos, True, consts)

        def run(x):  # everything the loop reads is passed in (sparse_cond's rule needs it so)
            p, over, D, k = x

            def cond(c):
                i, _, _, over, _ = c
                return (i < iters) & jnp.any(over)

            def wbody(c):
                i, p, marked, over, D = c
                p = separate(p, over, D, k)
                nover, nD = overlaps(p, False, k)
                return i + 1, p, marked | over, nover, nD

            _, p, marked, _, _ = jax.lax.while_loop(cond, wbody, (jnp.asarray(0), p, jnp.zeros((N, N), bool), over, D))
            return p, marked

        # Under vmap only the worlds with an overlap run the loop (the others would run zero
        # iterations: same result), so a batch pays for its few colliding worlds, not for all.
        from jaxsoccer.sparse import sparse_cond

        pos, marked = sparse_cond(jnp.any(over0), run, lambda x: (x[0], jnp.zeros((N, N), bool)),
                                  (pos, over0, D0, consts))
    else:

        def fbody(i, c):
            p, marked = c
            over, D = overlaps(p, i == 0, consts)
            return separate(p, over, D, consts), marked | over

        pos, marked = jax.lax.fori_loop(0, iters, fbody, (pos, marked0))
    collided = jnp.any(marked, 1)
    vel = jnp.where(collided[:, None], -0.1 * vel, vel)
    return pos, vel, marked


def _nearest_post(p, goal_width):
    """Centre of the post in the object's quadrant (x <= 0 left, y <= 0 negative)."""
    px = field.HALF_LENGTH - field.GOAL_POST_RADIUS
    py = goal_width / 2 + field.GOAL_POST_RADIUS
    return jnp.stack([jnp.where(p[..., 0] <= 0, -px, px), jnp.where(p[..., 1] <= 0, -py, py) + 0 * p[..., 1]], -1)


def _segment_circle(p, q, c, r):
    """First crossing of segment p->q into the circle (c, r): (hit, t in (0, 1])."""
    d = q - p
    f = p - c
    a = jnp.sum(d * d, -1)
    b = jnp.sum(f * d, -1)
    cc = jnp.sum(f * f, -1) - r * r
    disc = b * b - a * cc
    ok = (disc > 0) & (a > 0)
    sq = jnp.sqrt(jnp.where(ok, disc, 0.0))
    t = (-b - sq) / jnp.where(ok, a, 1.0)
    hit = ok & (t > 0) & (t <= 1)
    return hit, t


def post_bounce(p, v, radius, goal_width):
    """Spec section 8.2 for N objects at once: push out of an overlapped post (reflecting v), then
    one reflection of the straight move p -> p + v at the first post it hits. Returns the end point
    of the move (``p + v`` unless a post was hit), the possibly redirected velocity and a hit flag.
    """
    R = radius + field.GOAL_POST_RADIUS
    c = _nearest_post(p, goal_width)
    f = p - c
    df = safe_norm(f)
    inside = df < R
    u = safe_unit(f)
    p1 = jnp.where(inside[:, None], c + (R * 1.000001)[:, None] * u, p)
    n_in = -u
    v1 = jnp.where(inside[:, None], v - 2.0 * jnp.sum(v * n_in, -1, keepdims=True) * n_in, v)
    q = p1 + v1
    c1 = _nearest_post(p1, goal_width)
    c2 = _nearest_post(q, goal_width)
    hit1, t1 = _segment_circle(p1, q, c1, R)
    other = jnp.any(c2 != c1, -1)
    hit2, t2 = _segment_circle(p1, q, c2, R)
    hit2 = hit2 & other & ~hit1
    hit = hit1 | hit2
    t = jnp.where(hit1, t1, t2)
    ch = jnp.where(hit1[:, None], c1, c2)
    ip = p1 + t[:, None] * (q - p1)
    n = safe_unit(ch - ip)
    rem = q - ip
    rem = rem - 2.0 * jnp.sum(rem * n, -1, keepdims=True) * n
    start = ip - 1e-10 * n
    end = jnp.where(hit[:, None], start + rem, q)
    vout = jnp.where(hit[:, None], safe_norm(v1)[:, None] * safe_unit(rem), v1)
    return end, vout, inside | hit


def update_stamina(world: World, params: PhysicsParams) -> World:
    """Spec section 9 (the v13+ model) for every enabled player, after the step's motion."""
    P = world.num_players
    dt = world.stamina.dtype
    pp = lambda x: _per_player(x, P, dt)
    smax = jnp.asarray(params.stamina_max, dt)
    s, rec, eff, cap = world.stamina, world.recovery, world.effort, world.capacity
    low_rec = s <= params.recover_dec_thr * smax
    rec2 = jnp.where(rec > params.recover_min, rec - params.recover_dec, rec)
    rec = jnp.where(low_rec, jnp.maximum(rec2, params.recover_min), rec)
    low_eff = s <= params.effort_dec_thr * smax
    emin, emax = pp(params.effort_min), pp(params.effort_max)
    eff2 = jnp.where(eff > emin, eff - params.effort_dec, eff)
    eff = jnp.where(low_eff, jnp.maximum(eff2, emin), eff)
    high = (s >= params.effort_inc_thr * smax) & (eff < emax)
    eff = jnp.where(high, jnp.minimum(eff + params.effort_inc, emax), eff)
    inc = jnp.minimum(rec * pp(params.stamina_inc_max), smax - s)
    cap_on = jnp.asarray(params.stamina_capacity) >= 0
    inc = jnp.where(cap_on, jnp.minimum(inc, cap), inc)
    s_new = jnp.minimum(s + inc, smax)
    cap_new = jnp.where(cap_on, jnp.maximum(0.0, cap - inc), cap)
    en = world.enabled
    return world.replace(
        stamina=jnp.where(en, s_new, world.stamina),
        recovery=jnp.where(en, rec, world.recovery),
        effort=jnp.where(en, eff, world.effort),
        capacity=jnp.where(en, cap_new, world.capacity),
    )


def kickable(world: World, params: PhysicsParams):
    """(P,) bool: the ball centre is within the player's kickable area (inclusive), enabled only."""
    P = world.num_players
    dist = safe_norm(world.ball_pos[None, :] - world.pos)
    area = _per_player(params.player_size + params.ball_size + params.kickable_margin, P, world.pos.dtype)
    return world.enabled & (dist <= area)


def tackle_fail_prob(world: World, params: PhysicsParams, foul=None):
    """(P,) the tackle failure probability from the ball's body-frame position (>= 1: impossible)."""
    r = world.ball_pos[None, :] - world.pos
    b = rotate(r, -world.body)
    bx, by = b[:, 0], b[:, 1]
    td = jnp.where(bx > 0, params.tackle_dist, params.tackle_back_dist)
    td_ok = jnp.abs(td) > 1e-5
    safe_td = jnp.where(td_ok, td, 1.0)
    expo = params.tackle_exponent if foul is None else jnp.where(foul, params.foul_exponent, params.tackle_exponent)
    fp = safe_pow(jnp.abs(bx) / safe_td, expo) + safe_pow(jnp.abs(by) / params.tackle_width, expo)
    return jnp.where(td_ok, fp, jnp.inf)


def _decide(prob, outcome, u, use_key: bool):
    """Success of a random event: override, else a draw, else the deterministic rule prob > 0.5."""
    free = (u < prob) if use_key else (prob > 0.5)
    return jnp.where(outcome >= 0, outcome == 1, free)


# ----------------------------------------------------------------------------------------- step


def step(world: World, commands: Commands, params: PhysicsParams, key=None, *, uniforms=None, collision_iters: int = 10, differentiable: bool = False) -> World:
    """Advance ``world`` by one simulator cycle (spec section 3) and return the new world.

    ``commands`` holds one body command per player (see :class:`Commands`). ``key=None`` gives a
    deterministic step; with a ``jax.random`` key the noise model and the random tackle/catch draws
    apply. ``collision_iters`` (static) is the cap of the collision loop (10 in rcssserver).

    ``uniforms`` (optional, ``(P + 1, N_DRAWS)`` in [0, 1)) replaces the key: the step then uses
    these numbers for every random draw (the noise model applies as with a key), so a caller can
    supply a cheaper generator (``jaxsoccer.fastrng``).

    ``differentiable`` (static) selects how the collision loops run: ``False`` (default) stops them
    early as the server does (fast; forward-mode autodiff works), ``True`` runs them a fixed
    ``collision_iters`` times, which gives the same result and supports ``jax.grad`` (reverse mode).
    """
    P = world.num_players
    if commands.kind.shape != (P,):
        raise ValueError(f"commands.kind has shape {commands.kind.shape}; expected ({P},) for a world with {P} players")
    dt = world.pos.dtype
    use_key = key is not None or uniforms is not None
    N = P + 1  # objects: ball first, then players
    if uniforms is not None:
        if uniforms.shape != (N, _N_DRAWS):
            raise ValueError(f"uniforms has shape {uniforms.shape}; expected ({N}, {_N_DRAWS}) for {P} players")
        u = jnp.asarray(uniforms, dt)
    else:
        u = _draws(key, N, dt) if use_key else jnp.zeros((N, _N_DRAWS), dt)
    up = u[1:]
    pp = lambda x: _per_player(x, P, dt)

    en = world.enabled
    frozen = (world.tackle_cycles > 0) | (world.foul_charge_cycles > 0)
    kind = jnp.where(en & ~frozen, commands.kind, NONE)
    is_dash, is_turn, is_kick = kind == DASH, kind == TURN, kind == KICK
    is_tackle, is_catch = kind == TACKLE, kind == CATCH

    pos, vel, body = world.pos, world.vel, world.body
    bpos, bvel = world.ball_pos, world.ball_vel
    r = bpos[None, :] - pos  # player -> ball
    dist = safe_norm(r)
    rdir = vec_angle(r)
    psize = pp(params.player_size)
    ball_speed = safe_norm(bvel)

    # --- dash (stamina cost now, acceleration into the accumulator) -------------------------
    power = jnp.clip(commands.power, params.min_dash_power, params.max_dash_power)
    ddir = jnp.clip(commands.angle, params.min_dash_angle, params.max_dash_angle)
    step_ok = jnp.asarray(params.dash_angle_step) >= 1e-10
    sstep = jnp.where(step_ok, params.dash_angle_step, 1.0)
    ddir = jnp.where(step_ok, sstep * jnp.round(ddir / sstep), ddir)
    back = power < 0
    cost = jnp.where(back, -2.0 * power, power)
    cost = jnp.minimum(cost, world.stamina + pp(params.extra_stamina))
    stamina = jnp.where(is_dash, jnp.maximum(0.0, world.stamina - cost), world.stamina)
    p_eff = jnp.where(back, -cost / 2.0, cost)
    adir = jnp.abs(ddir)
    rate = jnp.where(
        adir <= 90.0,
        params.side_dash_rate + (1.0 - params.side_dash_rate) * (1.0 - adir / 90.0),
        params.back_dash_rate - (params.back_dash_rate - params.side_dash_rate) * (1.0 - (adir - 90.0) / 90.0),
    )
    rate = jnp.clip(rate, 0.0, 1.0)
    slow_team = jnp.where(world.side == LEFT, params.slowness_on_top_for_left_team, params.slowness_on_top_for_right_team)
    slow = jnp.where(pos[:, 1] < 0, slow_team, 1.0).astype(dt)
    dash_a = jnp.abs(world.effort * p_eff * rate * pp(params.dash_power_rate)) / slow
    heading = body + deg2rad(ddir) + jnp.where(back, jnp.pi, 0.0)
    acc = jnp.where(is_dash[:, None], polar(dash_a, heading), 0.0)

    # --- turn (becomes visible at the move) --------------------------------------------------
    moment = deg2rad(jnp.clip(commands.angle, params.minmoment, params.maxmoment))
    turn_noise = 1.0 + (2.0 * up[:, 2] - 1.0) * params.player_rand if use_key else 1.0
    speed = safe_norm(vel)
    turned = wrap_angle(body + turn_noise * moment / (1.0 + pp(params.inertia_moment) * speed))
    new_body = jnp.where(is_turn, turned, body)

    speed_rate = 0.5 + 0.5 * ball_speed / (params.ball_speed_max * params.ball_decay)

    # --- kick ---------------------------------------------------------------------------------
    kick_area = psize + params.ball_size + pp(params.kickable_margin)
    can_kick = en & (dist <= kick_area)
    kick_ok = is_kick & can_kick
    kpow = jnp.clip(commands.power, params.minpower, params.maxpower)
    kdir = deg2rad(jnp.clip(commands.angle, params.minmoment, params.maxmoment))
    dir_diff = jnp.abs(wrap_angle(rdir - body))
    dist_ball = dist - psize - params.ball_size
    kmargin = pp(params.kickable_margin)
    eff = kpow * pp(params.kick_power_rate) * (1.0 - 0.25 * dir_diff / jnp.pi - 0.25 * dist_ball / kmargin)
    kick_acc = polar(eff, body + kdir)
    if use_key:
        pos_rate = 0.5 + 0.25 * (dir_diff / jnp.pi + dist_ball / kmargin)
        m = pp(params.kick_rand) * (kpow / params.maxpower) * (pos_rate + speed_rate)
        kick_acc = kick_acc + _polar_noise(up[:, 3], up[:, 4], m)
    ball_acc = jnp.sum(jnp.where(kick_ok[:, None], kick_acc, 0.0), 0)

    # --- tackle (foul variant when an opponent can kick) ------------------------------------------
    opp_kick = jnp.any(can_kick[None, :] & (world.side[None, :] != world.side[:, None]), 1)
    foul_mode = commands.foul & opp_kick
    fail = tackle_fail_prob(world, params, foul=foul_mode)
    possible = fail < 1.0
    t_prob = jnp.where(possible, 1.0 - jnp.minimum(fail, 1.0), 0.0)
    t_win = is_tackle & _decide(t_prob, commands.tackle_outcome, up[:, 7], use_key)
    tang = deg2rad(jnp.clip(commands.angle, -180.0, 180.0))
    bb = rotate(r, -body)
    t_eff = (params.max_back_tackle_power + (params.max_tackle_power - params.max_back_tackle_power) * (1.0 - jnp.abs(tang) / jnp.pi)) * params.tackle_power_rate
    t_eff = t_eff * (1.0 - 0.5 * jnp.abs(safe_atan2(bb[:, 1], bb[:, 0])) / jnp.pi)
    t_acc = polar(t_eff, body + tang)
    if use_key:
        m = pp(params.kick_rand) * params.tackle_rand_factor * (0.5 + 0.5 * (1.0 - jnp.minimum(fail, 1.0)) + speed_rate)
        t_acc = t_acc + _polar_noise(up[:, 5], up[:, 6], m)
    ball_acc = ball_acc + jnp.sum(jnp.where(t_win[:, None], t_acc, 0.0), 0)
    freeze = is_tackle & ~(foul_mode & t_win)
    tackle_cycles = jnp.where(freeze, jnp.asarray(params.tackle_cycles).astype(jnp.int32), world.tackle_cycles)

    # --- goalie catch -------------------------------------------------------------------------
    try_catch = is_catch & world.goalie & (world.catch_ban == 0)
    cdir = jnp.clip(jnp.clip(commands.angle, params.min_catch_angle, params.max_catch_angle), -180.0, 180.0)
    cframe = rotate(r, -(body + deg2rad(cdir)))
    rx, ry = cframe[:, 0], cframe[:, 1]
    delta = params.catchable_area_l * (pp(params.catchable_area_l_stretch) - 1.0)
    lmax, lmin = params.catchable_area_l + delta, params.catchable_area_l - delta
    half_w = params.catchable_area_w / 2.0
    in_max = (rx >= 0) & (rx <= lmax) & (jnp.abs(ry) <= half_w)
    in_min = (rx >= 0) & (rx <= lmin) & (jnp.abs(ry) <= half_w)
    band = jnp.where(lmax > lmin, lmax - lmin, 1.0)
    c_prob = jnp.where(in_min, params.catch_probability, jnp.clip(params.catch_probability * (1.0 - (rx - lmin) / band), 0.0, 1.0))
    c_prob = jnp.where(in_max, c_prob, 0.0)
    c_win = try_catch & in_max & _decide(c_prob, commands.catch_outcome, up[:, 8], use_key)
    c_punch = try_catch & in_max & ~c_win
    catch_ban = jnp.where(try_catch, jnp.asarray(params.catch_ban_cycle).astype(jnp.int32), world.catch_ban)
    # punch: reflect the ball velocity's component along the catch direction
    cang = body + deg2rad(cdir)
    vloc = rotate(jnp.broadcast_to(bvel, (P, 2)), -cang)
    vref = rotate(jnp.stack([-vloc[:, 0], vloc[:, 1]], -1), cang)
    ball_acc = ball_acc + jnp.sum(jnp.where(c_punch[:, None], vref - bvel[None, :], 0.0), 0)
    # success: the goalie jumps to touch the ball, faces it, stops
    jump = safe_unit(r) * (dist - params.ball_size - psize)[:, None]
    pos = jnp.where(c_win[:, None], pos + jump, pos)
    new_body = jnp.where(c_win, rdir, new_body)
    vel = jnp.where(c_win[:, None], 0.0, vel)

    # objects: index 0 ball, 1.. players
    radius = jnp.concatenate([jnp.asarray(params.ball_size, dt)[None], psize])
    obj_en = jnp.concatenate([jnp.ones((1,), bool), en])
    opos = jnp.concatenate([bpos[None, :], pos], 0)
    ovel = jnp.concatenate([bvel[None, :], vel], 0)

    # the collision check right after a successful catch (spec 7.3, recommended rule)
    coll_force = c_win & (commands.catch_collision != 0)
    force = jnp.zeros((N, N), bool).at[0, 1:].set(coll_force).at[1:, 0].set(coll_force)
    any_catch = jnp.any(c_win)
    opos, ovel, cmarked = resolve_collisions(
        opos, ovel, radius, obj_en, collision_iters, force=force, u_sep=u[:, 9] if use_key else None, early_exit=not differentiable, active=any_catch
    )

    # --- move every object (spec section 4) ------------------------------------------------------
    oacc = jnp.concatenate([ball_acc[None, :], acc], 0)
    slow_o = jnp.concatenate([jnp.ones((1,), dt), slow])
    amax = jnp.concatenate([jnp.asarray(params.ball_accel_max, dt)[None], pp(params.player_accel_max)]) * slow_o
    vmax = jnp.concatenate([jnp.asarray(params.ball_speed_max, dt)[None], pp(params.player_speed_max)]) * slow_o
    decay = jnp.concatenate([jnp.asarray(params.ball_decay, dt)[None], pp(params.player_decay)])
    an = safe_norm(oacc)
    has_a = jnp.any(oacc != 0, -1)
    a_cl = oacc * jnp.where(an > amax, amax / jnp.where(an > 0, an, 1.0), 1.0)[:, None]
    v_a = ovel + a_cl
    vn = safe_norm(v_a)
    v_a = v_a * jnp.where(vn > vmax, vmax / jnp.where(vn > 0, vn, 1.0), 1.0)[:, None]
    ovel = jnp.where(has_a[:, None], v_a, ovel)
    if use_key:
        rand = jnp.concatenate([jnp.asarray(params.ball_rand, dt)[None], jnp.broadcast_to(jnp.asarray(params.player_rand, dt), (P,))])
        ovel = ovel + _polar_noise(u[:, 0], u[:, 1], rand * safe_norm(ovel))
    # wind: zero whenever wind_rand < 1e-10 (spec 10); without a key only its mean applies
    wind_on = jnp.asarray(params.wind_rand) >= 1e-10
    weight = jnp.concatenate([jnp.asarray(params.ball_weight, dt)[None], jnp.broadcast_to(jnp.asarray(params.player_weight, dt), (P,))])
    wvec = polar(jnp.asarray(params.wind_force, dt), deg2rad(jnp.asarray(params.wind_dir, dt)))
    wr = (2.0 * u[:, 10:12] - 1.0) * params.wind_rand if use_key else 0.0
    wind = safe_norm(ovel)[:, None] * (wvec[None, :] + wr) / (weight * params.wind_weight)[:, None]
    ovel = ovel + jnp.where(wind_on, wind, 0.0)
    end, ovel_b, post_hit = post_bounce(opos, ovel, radius, jnp.asarray(params.goal_width, dt))
    moving = obj_en
    opos = jnp.where(moving[:, None], end, opos)
    ovel = jnp.where(moving[:, None], ovel_b * decay[:, None], ovel)
    post_hit = post_hit & moving

    # --- collisions ---------------------------------------------------------------------------------
    opos, ovel, marked = resolve_collisions(opos, ovel, radius, obj_en, collision_iters, u_sep=u[:, 9] if use_key else None, early_exit=not differentiable)
    marked = marked | cmarked

    # --- counters and stamina -------------------------------------------------------------------------
    tackle_cycles = jnp.maximum(tackle_cycles - 1, 0)
    foul_cycles = jnp.maximum(world.foul_charge_cycles - 1, 0)
    out = world.replace(
        ball_pos=opos[0],
        ball_vel=ovel[0],
        ball_coll_post=post_hit[0],
        pos=opos[1:],
        vel=ovel[1:],
        body=new_body,
        stamina=stamina,
        tackle_cycles=jnp.where(en, tackle_cycles, world.tackle_cycles),
        foul_charge_cycles=jnp.where(en, foul_cycles, world.foul_charge_cycles),
        catch_ban=catch_ban,
        coll_ball=marked[0, 1:],
        coll_player=jnp.any(marked[1:, 1:], 1),
        coll_post=post_hit[1:],
        kicked=kick_ok,
        tackled=t_win,
        caught=c_win,
        cycle=world.cycle + 1,
    )
    out = update_stamina(out, params)
    return out.replace(catch_ban=jnp.where(en, jnp.maximum(out.catch_ban - 1, 0), out.catch_ban))


def rollout(world: World, commands: Commands, params: PhysicsParams, key=None, *, collision_iters: int = 10, differentiable: bool = False):
    """``lax.scan`` of :func:`step` over a leading time axis of ``commands``: (final world, worlds)."""
    T = commands.kind.shape[0]
    keys = jax.random.split(key, T) if key is not None else None

    def body(w, xs):
        c, k = xs
        w = step(w, c, params, k, collision_iters=collision_iters, differentiable=differentiable)
        return w, w

    if keys is None:
        return jax.lax.scan(lambda w, c: body(w, (c, None)), world, commands)
    return jax.lax.scan(body, world, (commands, keys))


def state_flags(world: World, prev_tackle_fault=None):
    """The server's per-player state bits that this world determines (spec 13 / conformance README):
    STAND 0x1, GOALIE 0x8, KICK 0x2 (successful kicks only), BALL_COLLIDE 0x440, PLAYER_COLLIDE
    0x800, TACKLE 0x1000 while the countdown runs, POST_COLLIDE 0x10000. Used by the conformance
    report to compare with the recorded ``state_hex``."""
    f = jnp.where(world.enabled, 0x1, 0)
    f = f | jnp.where(world.goalie, 0x8, 0)
    f = f | jnp.where(world.kicked, 0x2, 0)
    f = f | jnp.where(world.coll_ball, 0x440, 0)
    f = f | jnp.where(world.coll_player, 0x800, 0)
    f = f | jnp.where(world.coll_post, 0x10000, 0)
    return f


__all__ = [
    "NONE",
    "DASH",
    "TURN",
    "KICK",
    "TACKLE",
    "CATCH",
    "COMMAND_NAMES",
    "LEFT",
    "RIGHT",
    "PhysicsParams",
    "World",
    "Commands",
    "new_world",
    "place",
    "step",
    "rollout",
    "kickable",
    "tackle_fail_prob",
    "resolve_collisions",
    "post_bounce",
    "update_stamina",
    "state_flags",
]
