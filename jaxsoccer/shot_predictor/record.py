"""Shots and their outcomes, recorded from 1v1 games against the scripted goalie (seed 003 section
3.3: the data of the shot-success predictor).

A **shot** is a kick by the shooter whose ball, rolling freely from where it was kicked, would cross
the goal line between the posts (|y| <= goal_width / 2 at x = 52.5, with enough speed to get
there); the first cycle's actual ball move gives its direction, so the kick noise is in. The
**aim point** is that crossing point. Its **label** is 1 if the trial ends in a goal before anybody
touches the ball again (a kick, tackle or catch), 0 otherwise (caught, intercepted, out, or the
ball stopped short). The **features** (seed 003 eq. 3.4), from the state in which the shooter
kicked (``game.shot_gate.FEATURES``, the ones a deployed gate reads): the angle between the
shooter's body and the direction to the goalie (radians, signed), the distance from the ball to the
aim point, the distance from the shooter to the goalie and the goalie's position relative to the
shooter (x, y; metres, the offense attacks +x).

Two collection methods, as in the seed:

* ``attack``: HFO's 1v1 (``make("1v1")``'s spawn), the scripted agent2d attacker against the
  scripted goalie; its shots are its own decisions (agent2d shoots when a safe course exists
  within 30 m, or kicks hard towards the goal when the goalie also reaches the ball).
* ``stationary``: the ball placed in front of the shooter at one of fixed spots (``spots``,
  facing the goal), the goalie spawned on its goal line; the shooter waits ``wait`` cycles (the
  goalie takes its position), then kicks the ball with HFO's KICK_TO at full speed (3 m/cycle,
  smart kick) to an aim point on the goal line; the aim points cycle through ``aims`` trial by
  trial.

``goalie_speed`` scales the goalie's dash power rate (a per-player physics parameter), so 0.5 is
seed 003's half-speed goalie: half the acceleration, half the top speed, and the goalie's own
planner knows it.
"""

from __future__ import annotations

import dataclasses
import time
from typing import Dict, Sequence

import jax
import jax.numpy as jnp
import numpy as np

from jaxsoccer import registry
from jaxsoccer.game import shot_gate
from jaxsoccer.game.actions import X_RANGE, Y_RANGE
from jaxsoccer.game.state import GOAL
from jaxsoccer.sim import field
from jaxsoccer.sim.vecmath import vec_angle

FEATURES = shot_gate.FEATURES
METHODS = ("attack", "stationary")
SHOT_SPEED = 3.0  # the stationary shooter's KICK_TO speed (m/cycle)


def shot_features(world, shooter: int, goalie: int, aim):
    """Eq. 3.4's features (``FEATURES``) of a shot kicked by ``shooter`` in ``world`` at ``aim`` (2,)."""
    return shot_gate.shot_features(world.pos[shooter], world.body[shooter], world.pos[goalie], world.ball_pos, aim)


def shot_kick(prev, world, shooter: int, pp):
    """(is a shot, aim point (2,)): did ``shooter``'s kick in the step ``prev`` -> ``world`` send
    the ball towards the goal mouth (see the module docstring)?"""
    b0 = prev.ball_pos
    v = world.ball_pos - prev.ball_pos  # the first cycle's move: the kicked velocity, noise included
    gx = field.HALF_LENGTH
    dx = gx - b0[0]
    vx = jnp.where(jnp.abs(v[0]) > 1e-6, v[0], 1e-6)
    y_cross = b0[1] + v[1] * dx / vx
    reaches = (v[0] > 0.0) & (v[0] / (1.0 - pp.ball_decay) >= dx)
    inside = jnp.abs(y_cross) <= 0.5 * pp.goal_width
    return world.kicked[shooter] & reaches & inside, jnp.stack([jnp.full_like(y_cross, gx), y_cross])


def goalie_speed_params(params, layout, factor: float):
    """``params`` with the goalie's dash power rate scaled by ``factor`` (1: unchanged)."""
    if not (isinstance(factor, (int, float)) and 0.0 < factor <= 1.0):
        raise ValueError(f"goalie_speed = {factor!r}; allowed: a number in (0, 1] (0.5: seed 003's half-speed goalie)")
    pp = params.physics
    rate = np.broadcast_to(np.asarray(pp.dash_power_rate, np.float32), (layout.num_players,)).copy()
    rate[layout.goalie_slot] *= factor
    return params.replace(physics=pp.replace(dash_power_rate=jnp.asarray(rate)))


@dataclasses.dataclass(frozen=True)
class Stationary:
    """The ``stationary`` method's set-up: shooter spots (x, y), aim points (y on the goal line)."""

    spots: Sequence = ((36.5, 0.0), (40.0, -10.0), (40.0, 10.0), (30.0, -5.0), (30.0, 5.0), (45.0, -12.0), (45.0, 12.0), (25.0, 0.0))
    aims: Sequence = tuple(np.round(np.linspace(-6.5, 6.5, 14), 3))
    wait: int = 5


def _stationary_spawn(spots, shooter: int, goalie: int):
    spots_a = np.asarray(spots, np.float32)

    def spawn(key, params, layout):
        k = jax.random.randint(key, (), 0, spots_a.shape[0])
        p = jnp.asarray(spots_a)[k]
        face = vec_angle(jnp.asarray([field.HALF_LENGTH, 0.0]) - p)
        ball = p + 0.6 * jnp.stack([jnp.cos(face), jnp.sin(face)])
        pos = jnp.zeros((layout.num_players, 2)).at[shooter].set(p).at[goalie].set(jnp.asarray([field.HALF_LENGTH, 0.0]))
        body = jnp.zeros((layout.num_players,)).at[shooter].set(face).at[goalie].set(jnp.pi)
        return {"ball_pos": ball, "pos": pos, "body": body, "vel": jnp.zeros((layout.num_players, 2)), "ball_vel": jnp.zeros((2,))}

    return spawn


def _normalise(xy):
    return jnp.stack([2.0 * (xy[0] - X_RANGE[0]) / (X_RANGE[1] - X_RANGE[0]) - 1.0, 2.0 * (xy[1] - Y_RANGE[0]) / (Y_RANGE[1] - Y_RANGE[0]) - 1.0])


def recording_env(method: str, goalie_speed: float = 1.0, stationary: Stationary = Stationary()):
    """(env, params, shooter slot, goalie slot, policy(state) -> action) of a recording method."""
    if method not in METHODS:
        raise ValueError(f"method = {method!r}; allowed: {', '.join(METHODS)}")
    if method == "attack":
        env, params = registry.make("1v1", offense_agents=0, offense_npcs=1, defense_agents=0, defense_npcs=1, offense_team="agent2d", defense_team="agent2d")
        lay = env.layout
        shooter = lay.offense_slots[0]
        none = jnp.zeros((0,), jnp.int32)

        def policy(state):
            return none

    else:
        env0, _ = registry.make("1v1", actions="mid_level")
        lay0 = env0.layout
        shooter, goalie = lay0.agent_slots[0], lay0.goalie_slot
        aims = jnp.asarray(np.asarray(stationary.aims, np.float32))
        wait = int(stationary.wait)
        env, params = registry.make("1v1", actions="mid_level", spawn=_stationary_spawn(stationary.spots, shooter, goalie))
        lay = env.layout

        def policy(state):
            w = state.world
            aim = jnp.stack([jnp.asarray(field.HALF_LENGTH), aims[state.trials % aims.shape[0]]])
            kick = state.trial_time >= wait
            p = jnp.zeros((1, 7)).at[0, 0:2].set(_normalise(aim)).at[0, 2].set(SHOT_SPEED).at[0, 3:5].set(_normalise(w.pos[shooter]))
            return jnp.where(kick, 0, 1).astype(jnp.int32)[None], p

    params = goalie_speed_params(params, lay, goalie_speed)
    return env, params, shooter, lay.goalie_slot, policy


def make_chunk(env, params, shooter: int, goalie: int, policy, num_envs: int, cycles: int):
    """A jitted ``chunk((states, pending), key) -> ((states, pending), (emit, features, label))``
    playing ``cycles`` cycles of ``num_envs`` games; a shot is emitted when it is resolved."""
    F = len(FEATURES)

    def one(carry, key):
        st, pend_on, pend_x = carry
        k_step, k_reset = jax.random.split(key)
        _, new, _, term, trunc, info = env.step_env(k_step, st, policy(st), params)
        w0, w = st.world, new.world
        done = term | trunc
        touched = jnp.any(w.kicked | w.tackled | w.caught)
        resolve = pend_on & (touched | done)
        label = done & (info["status"] == GOAL) & ~touched
        is_shot, aim = shot_kick(w0, w, shooter, params.physics)
        new_shot = is_shot & ~done
        feats = shot_features(w0, shooter, goalie, aim)
        pend_on = jnp.where(resolve, False, pend_on) | new_shot
        emit_x = pend_x
        pend_x = jnp.where(new_shot, feats, pend_x)
        fresh, _ = env.next_trial(k_reset, new, params)
        nxt = jax.tree_util.tree_map(lambda a, b: jnp.where(done, a, b), fresh, new)
        return (nxt, pend_on & ~done, pend_x), (resolve, emit_x, label)

    def chunk(carry, key):
        keys = jax.random.split(key, cycles * num_envs).reshape(cycles, num_envs, -1)
        return jax.lax.scan(lambda c, ks: jax.vmap(one)(c, ks), carry, keys)

    def init(key):
        st, _ = jax.vmap(lambda k: env.reset(k, params)[::-1])(jax.random.split(key, num_envs))
        return st, jnp.zeros((num_envs,), bool), jnp.zeros((num_envs, F), jnp.float32)

    return jax.jit(init), jax.jit(chunk, donate_argnums=0)


def record_shots(
    method: str, shots: int, goalie_speed: float = 1.0, num_envs: int = 1024, cycles: int = 200, seed: int = 0, stationary: Stationary = Stationary(), log=None
) -> Dict:
    """At least ``shots`` resolved shots of ``method``: ``{"x": (N, 5) float32, "y": (N,) int8,
    "shots": N, "goal_share", "env_steps", "wall_s"}`` (the first ``shots`` resolved, in order)."""
    for name, v in (("shots", shots), ("num_envs", num_envs), ("cycles", cycles)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 1:
            raise ValueError(f"record_shots: {name} = {v!r}; allowed: an integer >= 1")
    env, params, shooter, goalie, policy = recording_env(method, goalie_speed, stationary)
    init, chunk = make_chunk(env, params, shooter, goalie, policy, num_envs, cycles)
    key = jax.random.PRNGKey(seed)
    k0, key = jax.random.split(key)
    carry = init(k0)
    xs, ys, n, steps = [], [], 0, 0
    t0 = time.perf_counter()
    while n < shots:
        key, kc = jax.random.split(key)
        carry, (emit, x, y) = chunk(carry, kc)
        emit = np.asarray(emit)
        xs.append(np.asarray(x)[emit])
        ys.append(np.asarray(y)[emit])
        n += int(emit.sum())
        steps += cycles * num_envs
        if log:
            log(f"{method} (goalie speed {goalie_speed:g}): {n:,} / {shots:,} shots, {steps:,} env steps")
        if steps > 2000 * shots * 10:
            raise RuntimeError(f"{method}: only {n} shots in {steps} env steps; the shooter does not shoot")
    x = np.concatenate(xs)[:shots].astype(np.float32)
    y = np.concatenate(ys)[:shots].astype(np.int8)
    return {"x": x, "y": y, "shots": int(len(y)), "goal_share": float(y.mean()), "env_steps": int(steps), "wall_s": round(time.perf_counter() - t0, 1)}
