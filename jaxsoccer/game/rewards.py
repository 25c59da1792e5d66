"""Reward functions of the HFO literature (spec hfo.md section 5) as named, weighted sets of terms.

Each reward set maps (previous state, new state, status) to per-agent terms ``{name: (A,)}``; the
reward is their sum, and the environment returns the terms in ``info["reward_terms"]``. Terminal
terms read the HFO status of the step (before the autoreset); shaped terms read the true state and
keep what they need of the previous step in ``EnvState.reward_mem``.

Sets (``EnvConfig.reward``):

* ``hfo``: HFO's SARSA examples. Offense agents: +1 GOAL, -1 CAPTURED_BY_DEFENSE, -1
  OUT_OF_BOUNDS; defense agents the defense example: -1 GOAL, +1 CAPTURED, +1 OUT_OF_BOUNDS.
* ``goal``: gym-soccer's base reward, 1 on GOAL.
* ``gym_soccer``: gym-soccer's shaped reward (SoccerEmptyGoal / AgainstKeeper), in HFO's
  proximity units: delta ball proximity + 1 the first time the ball becomes kickable + 0.6 x the
  decrease of the ball-to-goal distance + 5 on GOAL, from the second step of the episode.
* ``hausknecht``: Hausknecht & Stone's DDPG shaping in metres: decrease of agent-ball distance +
  1 on the first kickable + 3 x decrease of ball-goal distance + 5 on GOAL.
* ``seed004``: +1000 GOAL, -1000 any other terminal status, -1 per non-terminal step.
* ``seed002``: +1000 for a GOAL the agent scored (seed 002's Table 1: "goal scored by agent";
  a scripted teammate's goal pays 0), -4 CAPTURED, -1 OUT_OF_BOUNDS, -1 OUT_OF_TIME, -0.001 per other step.
* ``seed001_defense``: the thesis' defender reward: -10 GOAL, +10 CAPTURED, +10 OUT_OF_BOUNDS,
  0 OUT_OF_TIME (the thesis drops Cyrus' 150-cycle term).
* ``seed003_go_to_ball``: seed 003's go-to-ball reward (eqs. 3.7-3.10, distances in metres; the
  skill task reports success as GOAL): 100 on success (``contact``), 5 / sqrt(2 pi) exp(-d^2 / 2) - 2
  with d the agent-ball distance (``distance``), 1 / sqrt(2 pi) exp(-2 theta / pi^2) with theta the
  absolute angle between the body and the ball direction (``orientation``), every cycle.
* ``skill_success``: the sparse skill reward, 1 on success (GOAL), else 0.
* ``approach_ball``: a smooth go-to-ball reward for learners that differentiate the simulator
  (:mod:`jaxsoccer.algos.apg`): the metres the agent came closer to the ball this cycle
  (``approach``, every step; summed over a horizon it is the distance gained, with a gradient
  everywhere) + 1 on success (``success``, no gradient).
* ``ball_to_goal``: the smooth shooting reward of the same kind: the metres the ball came closer
  to the centre of the attacked goal this cycle (``ball_to_goal``) + 1 on GOAL (``goal``).
"""

from __future__ import annotations

from typing import Dict

import jax.numpy as jnp

from jaxsoccer.behaviours.context import hfo_kickable_distance
from jaxsoccer.game import hooks
from jaxsoccer.game.state import CAPTURED_BY_DEFENSE, GOAL, IN_GAME, OUT_OF_BOUNDS, OUT_OF_TIME, RewardMemory
from jaxsoccer.physics import PhysicsParams
from jaxsoccer.sim import field
from jaxsoccer.sim.vecmath import safe_norm, vec_angle, wrap_angle

REWARD_SETS = (
    "hfo",
    "goal",
    "gym_soccer",
    "hausknecht",
    "seed004",
    "seed002",
    "seed001_defense",
    "seed003_go_to_ball",
    "skill_success",
    "approach_ball",
    "ball_to_goal",
)


def _check(name):
    if name not in REWARD_SETS and hooks.get("reward", name) is None:
        custom = hooks.registered("reward")
        raise ValueError(
            f"unknown reward set {name!r}; choose one of {', '.join(REWARD_SETS)}"
            + (f", or a registered reward hook: {', '.join(custom)}" if custom else "")
            + " (jaxsoccer.register_reward(name, fn) adds one)"
        )


def register_reward(name: str, fn, *, overwrite: bool = False) -> str:
    """Register a reward hook ``fn(prev_state, state, status, params) -> (A,)`` (see
    :mod:`jaxsoccer.game.hooks`) under ``name``; ``EnvConfig.reward = name`` selects it."""
    return hooks.register_reward(name, fn, overwrite=overwrite, builtin=REWARD_SETS)


def hook_terms(name: str, prev_state, state, status, params, num_agents: int):
    """``{name: (A,) float32}`` of the reward hook ``name`` for one cycle (shape checked)."""
    out = jnp.asarray(hooks.get("reward", name)(prev_state, state, status, params))
    if out.shape != (num_agents,):
        raise ValueError(f"reward hook {name!r} returned shape {out.shape}; it must return one reward per controlled agent: ({num_agents},)")
    return {name: out.astype(jnp.float32)}


def _status_terms(status, is_offense, table, A):
    """Terminal rewards from a {status: value for offense} table; defense agents get the defense
    values from ``table`` entries keyed ('def', status) when present."""
    out = jnp.zeros((A,), jnp.float32)
    for st, v in table.items():
        out = out + jnp.where(status == st, jnp.float32(v), 0.0)
    return out


def _geometry(world, agent_slots, sides, physics=None):
    """Per agent (own frame): agent-ball distance, ball-goal distance (goal = the one it attacks:
    +52.5 for offense, and for defense the far goal of its frame as HFO's features do), the
    gym-soccer proximity quantities, and HFO's kickable flag (``physics``: the PhysicsParams
    behind it, default HFO's)."""
    idx = jnp.asarray(agent_slots, jnp.int32)
    pos = world.pos[idx]
    body = world.body[idx]
    s = jnp.asarray(sides, jnp.float32)[:, None]
    goal = jnp.array([field.HALF_LENGTH, 0.0]) * s  # attacked goal centre in world frame
    ball = world.ball_pos[None, :]
    d_ab = safe_norm(ball - pos)
    d_bg = safe_norm(ball - goal)
    d_ag = safe_norm(goal - pos)
    prox = lambda d: 1.0 - 2.0 * jnp.minimum(d / field.MAX_HFO_DIST, 1.0)
    p_b, p_g = prox(d_ab), prox(d_ag)
    th_b = wrap_angle(vec_angle(ball - pos) - body)
    th_g = wrap_angle(vec_angle(goal - pos) - body)
    alpha = jnp.abs(th_b - th_g)
    db, dg = 1.0 - p_b, 1.0 - p_g
    d_bg_prox = jnp.sqrt(jnp.maximum(db * db + dg * dg - 2.0 * db * dg * jnp.cos(alpha), 0.0))
    pp = PhysicsParams() if physics is None else physics
    kickable = d_ab <= hfo_kickable_distance(pp, world.num_players, world.pos.dtype)[idx]
    return dict(d_ab=d_ab, d_bg=d_bg, p_b=p_b, p_g=p_g, d_bg_prox=d_bg_prox, kickable=kickable, th_b=th_b)


def memory_from(world, agent_slots, sides, kickable_given=None, first_step=True, physics=None) -> RewardMemory:
    """The reward memory describing ``world`` (used at trial starts and after every step)."""
    g = _geometry(world, agent_slots, sides, physics)
    A = len(agent_slots)
    return RewardMemory(
        ball_dist=g["d_ab"].astype(jnp.float32),
        ball_goal_dist=g["d_bg"].astype(jnp.float32),
        ball_prox=g["p_b"].astype(jnp.float32),
        goal_prox=g["p_g"].astype(jnp.float32),
        ball_goal_prox=g["d_bg_prox"].astype(jnp.float32),
        kickable_given=jnp.zeros((A,), bool) if kickable_given is None else kickable_given,
        kickable=g["kickable"],
        first_step=jnp.asarray(first_step),
    )


def compute(name: str, mem: RewardMemory, new_world, status, agent_slots, sides, weights=None, physics=None, scorer=None):
    """Reward terms for one step of reward set ``name``.

    ``mem`` describes the state before the step, ``new_world`` the state after it (before any
    reset), ``status`` the HFO status of the step, ``physics`` the PhysicsParams (HFO's kickable
    test; default HFO's), ``scorer`` the slot credited with this step's goal (-1: none; None:
    every agent counts as the scorer; only ``seed002`` reads it). Returns (terms dict of (A,)
    float32, memory after the step).

    The first-kickable bonus follows each source: ``hausknecht`` pays it on the first rise of
    the kickable flag (Hausknecht's ``kickable_delta``), so a trial that starts with the ball
    kickable pays it when the agent regains the ball; ``gym_soccer`` pays it at the first step
    after the trial's first one at which the ball is kickable (gym-soccer's
    ``got_kickable_reward``)."""
    _check(name)
    A = len(agent_slots)
    off = jnp.asarray([s > 0 for s in sides])
    g = _geometry(new_world, agent_slots, sides, physics)
    on_kick = ~mem.first_step & g["kickable"] & ~mem.kickable_given
    first_kick = on_kick & ~mem.kickable if name == "hausknecht" else on_kick
    new_mem = memory_from(new_world, agent_slots, sides, mem.kickable_given | first_kick, first_step=False, physics=physics)
    goal = (status == GOAL).astype(jnp.float32)
    terms: Dict[str, jnp.ndarray] = {}
    z = jnp.zeros((A,), jnp.float32)
    if name == "hfo":
        o = _status_terms(status, None, {GOAL: 1.0, CAPTURED_BY_DEFENSE: -1.0, OUT_OF_BOUNDS: -1.0}, A)
        terms["outcome"] = jnp.where(off, o, -o)
    elif name == "goal":
        terms["goal"] = z + goal
    elif name == "gym_soccer":
        on = ~mem.first_step
        terms["ball_proximity"] = jnp.where(on, g["p_b"] - mem.ball_prox, 0.0)
        terms["first_kickable"] = jnp.where(first_kick, 1.0, 0.0)
        terms["ball_to_goal"] = jnp.where(on, 0.6 * (mem.ball_goal_prox - g["d_bg_prox"]), 0.0)
        terms["goal"] = z + 5.0 * goal
    elif name == "hausknecht":
        on = ~mem.first_step
        terms["approach_ball"] = jnp.where(on, mem.ball_dist - g["d_ab"], 0.0)
        terms["first_kickable"] = jnp.where(first_kick, 1.0, 0.0)
        terms["ball_to_goal"] = jnp.where(on, 3.0 * (mem.ball_goal_dist - g["d_bg"]), 0.0)
        terms["goal"] = z + 5.0 * goal
    elif name == "seed004":
        terminal = status != IN_GAME
        terms["goal"] = z + 1000.0 * goal
        terms["other_terminal"] = z + jnp.where(terminal & (status != GOAL), -1000.0, 0.0)
        terms["step"] = z + jnp.where(terminal, 0.0, -1.0)
    elif name == "seed002":
        own = jnp.ones((A,), bool) if scorer is None else jnp.asarray(agent_slots, jnp.int32) == scorer
        terms["outcome"] = (
            z + jnp.where(own, 1000.0 * goal, 0.0) + _status_terms(status, None, {CAPTURED_BY_DEFENSE: -4.0, OUT_OF_BOUNDS: -1.0, OUT_OF_TIME: -1.0}, A)
        )
        terms["step"] = z + jnp.where(status == IN_GAME, -0.001, 0.0)
    elif name == "seed003_go_to_ball":
        inv_sqrt_2pi = 1.0 / jnp.sqrt(2.0 * jnp.pi)
        terms["contact"] = z + 100.0 * goal
        terms["distance"] = 5.0 * inv_sqrt_2pi * jnp.exp(-0.5 * g["d_ab"] ** 2) - 2.0
        terms["orientation"] = inv_sqrt_2pi * jnp.exp(-2.0 * jnp.abs(g["th_b"]) / jnp.pi**2)
    elif name == "skill_success":
        terms["success"] = z + goal
    elif name == "approach_ball":
        terms["approach"] = mem.ball_dist - g["d_ab"]
        terms["success"] = z + goal
    elif name == "ball_to_goal":
        terms["ball_to_goal"] = mem.ball_goal_dist - g["d_bg"]
        terms["goal"] = z + goal
    elif name == "seed001_defense":
        terms["outcome"] = _status_terms(status, None, {GOAL: -10.0, CAPTURED_BY_DEFENSE: 10.0, OUT_OF_BOUNDS: 10.0, OUT_OF_TIME: 0.0}, A)
    if weights is not None:
        terms = {k: v * weights.get(k, 1.0) for k, v in terms.items()}
    return {k: v.astype(jnp.float32) for k, v in terms.items()}, new_mem


def term_names(name: str):
    """The fixed keys of ``info['reward_terms']`` for a reward set."""
    _check(name)
    if name not in REWARD_SETS:
        return (name,)
    return {
        "hfo": ("outcome",),
        "goal": ("goal",),
        "gym_soccer": ("ball_proximity", "first_kickable", "ball_to_goal", "goal"),
        "hausknecht": ("approach_ball", "first_kickable", "ball_to_goal", "goal"),
        "seed004": ("goal", "other_terminal", "step"),
        "seed002": ("outcome", "step"),
        "seed001_defense": ("outcome",),
        "seed003_go_to_ball": ("contact", "distance", "orientation"),
        "skill_success": ("success",),
        "approach_ball": ("approach", "success"),
        "ball_to_goal": ("ball_to_goal", "goal"),
    }[name]
