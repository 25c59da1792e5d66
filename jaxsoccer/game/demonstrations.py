"""Demonstrations in a learner's low-level action space: the HFO low-level action (DASH / TURN /
TACKLE / KICK with HFO's parameters) that makes the server receive exactly the command one of
HFO's own behaviours sends this cycle (seed 003's DDPGfD replay burn-in: the scripted GO_TO_BALL
or the agent2d shot, converted to the actions the skill learner uses).

:func:`low_level_of` inverts ``actions.low_level_command``: a dash keeps its power and direction,
a turn's server moment m becomes the wanted body turn m / (1 + inertia_moment |v|), a tackle
and a kick keep their direction (and power); a cycle without a command becomes TURN 0, which HFO
sends as its placeholder anyway. :func:`behaviour_low_level` runs the behaviour for every agent
through the env's own dispatch (a high-level action interface holding that one action, so only its
planner is compiled) and converts its commands.
"""

from __future__ import annotations

import dataclasses
from functools import lru_cache

import jax
import jax.numpy as jnp

from jaxsoccer import physics as ph
from jaxsoccer.game import actions as act
from jaxsoccer.sim.vecmath import safe_norm

BEHAVIOURS = {"go_to_ball": act.GO_TO_BALL, "shoot": act.SHOOT}


def low_level_of(world, params, i, kind, power, angle):
    """(action type 0..3 = DASH, TURN, TACKLE, KICK; parameters (6,) = dash power, dash direction,
    turn, tackle direction, kick power, kick direction) reproducing player ``i``'s command."""
    pp = params.physics
    inertia = jnp.broadcast_to(jnp.asarray(pp.inertia_moment), world.stamina.shape)[i]
    speed = safe_norm(world.vel[i])
    atype = jnp.where(kind == ph.DASH, 0, jnp.where(kind == ph.TACKLE, 2, jnp.where(kind == ph.KICK, 3, 1))).astype(jnp.int32)
    turn = jnp.where(kind == ph.TURN, angle / (1.0 + inertia * speed), 0.0)
    z = jnp.zeros_like(power)
    p = jnp.stack(
        [
            jnp.where(kind == ph.DASH, power, z),
            jnp.where(kind == ph.DASH, angle, z),
            turn,
            jnp.where(kind == ph.TACKLE, angle, z),
            jnp.where(kind == ph.KICK, power, z),
            jnp.where(kind == ph.KICK, angle, z),
        ]
    )
    return atype, p


@lru_cache(maxsize=None)
def _one_behaviour_spec(cfg, layout, aid: int):
    """A high-level action interface whose only action is ``aid`` (only its planner is compiled)."""
    spec = act.make_spec(dataclasses.replace(cfg, actions="high_level"), layout)
    return dataclasses.replace(spec, table=((int(aid), 0),), masked=False)


def behaviour_low_level(cfg, layout, state, params, behaviour: str, key):
    """(types (A,), parameters (A, 6)): every agent's low-level action that sends what HFO's
    ``behaviour`` (a key of :data:`BEHAVIOURS`) sends in ``state``."""
    if behaviour not in BEHAVIOURS:
        raise ValueError(f"demonstration behaviour {behaviour!r}; allowed: {', '.join(BEHAVIOURS)}")
    spec = _one_behaviour_spec(cfg, layout, BEHAVIOURS[behaviour])
    A = layout.num_agents
    cmds, _, _, _ = act.agent_commands(spec, state, jnp.zeros((A,), jnp.int32), params, layout, key)
    slots = jnp.asarray(layout.agent_slots, jnp.int32)
    return jax.vmap(lambda i: low_level_of(state.world, params, i, cmds.kind[i], cmds.power[i], cmds.angle[i]))(slots)
