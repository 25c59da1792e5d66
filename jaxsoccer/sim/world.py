"""The simulator's state and input: :class:`World` (ball and players in fixed-size arrays),
:class:`Commands` (one body command per player), ``new_world`` and ``place`` (the referee's move)."""

from __future__ import annotations

from typing import Optional

import jax
import jax.numpy as jnp
import numpy as np
from flax import struct

from jaxsoccer.sim.params import PhysicsParams
from jaxsoccer.sim.vecmath import (
    float_dtype,
    wrap_angle,
)

# Body command kinds (one per player per cycle).
NONE, DASH, TURN, KICK, TACKLE, CATCH = 0, 1, 2, 3, 4, 5
COMMAND_NAMES = ("none", "dash", "turn", "kick", "tackle", "catch")

# Sides.
LEFT, RIGHT = 1, -1  # HFO: offense = left team (attacks +x), defense = right team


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

    for name, v in (("side", side), ("unum", unum), ("goalie", goalie), ("enabled", enabled)):
        if v is not None and np.ndim(v) > 0 and np.shape(v) != (P,):
            raise ValueError(f"new_world: {name} has shape {np.shape(v)}; give a scalar or one value per player ({P},)")
    if side is not None and not isinstance(side, jax.core.Tracer) and not np.all(np.isin(np.asarray(side), (LEFT, RIGHT))):
        raise ValueError(f"new_world: side = {np.asarray(side).tolist()}; allowed: {LEFT} (left, offense) or {RIGHT} (right, defense)")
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
        if not isinstance(kind, jax.core.Tracer):
            k = np.asarray(kind)
            if k.dtype.kind not in "iu" or np.any((k < NONE) | (k > CATCH)):
                raise ValueError(
                    f"Commands.make: kind = {k.tolist()}; allowed: integers {NONE}..{CATCH} ({', '.join(f'{i} {n}' for i, n in enumerate(COMMAND_NAMES))})"
                )
        for name, v in (("power", power), ("angle", angle)):
            if not isinstance(v, jax.core.Tracer) and not np.all(np.isfinite(np.asarray(v, np.float64))):
                raise ValueError(f"Commands.make: {name} = {np.asarray(v).tolist()} is not finite")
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
