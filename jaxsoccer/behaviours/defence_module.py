"""The scripted field defender's off-ball decision as an explicit two-block module (seed 000's
structure: Gliders2d's defensive decision, here agent2d's ``Bhv_BasicMove`` as
:func:`jaxsoccer.behaviours.high_level.move` runs it for an agent2d defender).

Each cycle a field defender that cannot kick the ball takes two discrete decisions, then executes
them with one body command:

* **block 1** (``BLOCK1``): ``position`` go to the formation (blocking) position; ``intercept``
  the ball (the intercept table's point); ``dash`` in place towards the ball (one dash with the
  normal dash power in the ball's direction, no turn); ``turn`` to face the ball; ``handover`` to
  block 2 (the ball-holder situation of agent2d's tackle rule: an opponent can kick the ball, an
  opponent reaches it >= 3 cycles before us and our teammates, or the ball is heading into our
  goal).
* **block 2** (``BLOCK2``, only after ``handover``): ``press`` the ball holder (agent2d's tackle
  when its success probability is >= 0.8 and a direction is found, else intercept the ball);
  ``other``: hold the formation position (go there, face the ball when there).

The expert's decisions (:func:`expert_decisions`) are ``Bhv_BasicMove``'s own branches, so
executing them (:func:`execute`) gives exactly :func:`~jaxsoccer.behaviours.high_level.move`'s
command (the scripted defence is unchanged; tests check it bit for bit). ``Bhv_BasicMove`` tackles
first (where the tackle rule's situation holds and the tackle can be taken), then intercepts,
then goes home, so the expert hands over where the situation holds and it either tackles
(``press``) or would not intercept (``other``); it picks ``intercept`` where ``Bhv_BasicMove``
intercepts, ``turn`` at the home position and ``position`` on the way there. agent2d has no
"dash in place": the expert never picks ``dash`` (its share is 0 in recorded data); it exists so
that a learned module can. The block-2 decision is defined in every state (``press`` iff the
tackle can be taken), so a recorder can log it everywhere.
"""

from __future__ import annotations

import jax.numpy as jnp

from jaxsoccer.behaviours.context import cmd_dash, first_of, own_state, select, with_ok
from jaxsoccer.behaviours.high_level import MoveParts, move_parts
from jaxsoccer.sim.vecmath import rad2deg, vec_angle, wrap_angle

BLOCK1 = ("position", "intercept", "dash", "turn", "handover")
BLOCK2 = ("press", "other")
POSITION, INTERCEPT, DASH, TURN, HANDOVER = range(5)
PRESS, OTHER = range(2)
# the flat module's classes: block 1 without the handover, then block 2
FLAT = BLOCK1[:HANDOVER] + BLOCK2


def expert_decisions(m: MoveParts):
    """(block 1, block 2) int32 of the expert (``Bhv_BasicMove``'s branches) from :func:`move_parts`."""
    handover = m.needed & (m.tackle_ok | ~m.do_intercept)
    b1 = jnp.where(handover, HANDOVER, jnp.where(m.do_intercept, INTERCEPT, jnp.where(m.arrived, TURN, POSITION)))
    b2 = jnp.where(m.tackle_ok, PRESS, OTHER)
    return b1.astype(jnp.int32), b2.astype(jnp.int32)


def execute(ctx, i, m: MoveParts, b1, b2):
    """The body command of decisions ``(b1, b2)`` for defender ``i`` (``b2`` is read only where
    ``b1`` is ``handover``); ``ok`` as MOVE's (its value, or a post collision)."""
    fr, p, v, body = own_state(ctx, i)
    ball_dir = rad2deg(wrap_angle(vec_angle(fr.ball_pos - p) - body))
    dash = cmd_dash(m.power, ball_dir)
    press = select(m.tackle_ok, m.tackle, m.intercept)
    block2 = select(b2 == PRESS, press, m.position)
    out = first_of([(b1 == POSITION, m.position), (b1 == INTERCEPT, m.intercept), (b1 == DASH, dash), (b1 == TURN, m.face)], block2)
    return with_ok(out, out.ok | ctx.world.coll_post[i])


def decide_and_execute(ctx, i, override=None):
    """(command, expert block 1, expert block 2) of defender ``i``; ``override(b1, b2) -> (b1, b2)``
    replaces the expert's decisions (a learned module) before they are executed."""
    m = move_parts(ctx, i)
    b1, b2 = expert_decisions(m)
    d1, d2 = (b1, b2) if override is None else override(b1, b2)
    return execute(ctx, i, m, d1, d2), b1, b2
