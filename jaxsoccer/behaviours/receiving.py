"""Pass receiving (agent2d's ``SamplePlayer::doHeardPassReceive`` and ``IntentionReceive``): a
scripted player that hears a pass addressed to it runs to the ball or the announced receive point
for up to five more cycles.

The message lives in the receiver's memory row (``EnvState.npc_memory``, columns
``RECEIVE_COLUMNS``): (cycles left, receive point x, y in world metres, unused). The passer's cycle
writes ``HEARD`` cycles left; the receiver hears it in the next cycle, then keeps the intention for
``RECEIVE_STEPS`` cycles or until it is finished."""

from __future__ import annotations

import jax.numpy as jnp

from jaxsoccer.behaviours.context import first_of, own_state, select
from jaxsoccer.behaviours.movement import go_to, intercept
from jaxsoccer.sim.vecmath import safe_norm

RECEIVE_COLUMNS = slice(4, 8)
RECEIVE_STEPS = 5  # IntentionReceive's max_step
HEARD = RECEIVE_STEPS + 1  # the cycle the message is heard (doHeardPassReceive)


def pass_message(receiver, point_world, dtype=jnp.float32):
    """The memory row a pass to slot ``receiver`` announcing ``point_world`` puts in the receiver's
    row (its first column is 0 for no receiver, ``receiver`` < 0)."""
    p = jnp.asarray(point_world, dtype)
    return jnp.stack([jnp.where(receiver >= 0, float(HEARD), 0.0).astype(dtype), p[0], p[1], jnp.zeros((), dtype)])


def receive_pass(ctx, i, row):
    """(command, active, new row) of player i with receive row ``row``.

    Heard this cycle: intercept when no teammate can kick the ball and the intercept table reaches
    it in under 20 cycles, else go to the receive point (0.5 m, power 100); either way the
    intention starts. In the intention: finished (inactive, row cleared) when i or a teammate can
    kick the ball, the ball is within 3 m or i is within 0.9 m of the point; else intercept when
    it reaches the ball in under 6 cycles or the intercept finds a solution, else go to the
    point (0.9 m, power 100). Inactive rows leave the player to its normal behaviour."""
    fr, p, _, _ = own_state(ctx, i)
    dt = p.dtype
    steps = row[0]
    target = row[1:3] * fr.sign
    heard = steps >= HEARD - 0.5
    in_intent = (steps >= 0.5) & ~heard
    mates = (ctx.side == ctx.side[i]) & ctx.world.enabled & (jnp.arange(ctx.num_players) != i)
    mate_kick = jnp.any(mates & ctx.kickable)
    self_min = ctx.reach[i]
    full = ctx.pp.max_dash_power
    icpt = intercept(ctx, i)
    heard_cmd = select(~mate_kick & (self_min < 20), icpt, go_to(ctx, i, target, 0.5, full))
    finished = ctx.kickable[i] | mate_kick | (ctx.ball_dist[i] < 3.0) | (safe_norm(p - target) < 0.9)
    intent_cmd = first_of([(self_min < 6, icpt), (icpt.ok, icpt)], go_to(ctx, i, target, 0.9, full))
    cmd = select(heard, heard_cmd, intent_cmd)
    active = heard | (in_intent & ~finished)
    left = jnp.where(heard, float(RECEIVE_STEPS), jnp.where(active, steps - 1.0, 0.0)).astype(dt)
    new_row = jnp.where(active, row.at[0].set(left), jnp.zeros_like(row))
    return cmd, active, new_row
