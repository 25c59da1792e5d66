"""Seed 003's low-level skill tasks (issue 20): where a trial starts, when it succeeds, and what
the agent observes. Built-in scenarios: ``skill_go_to_ball`` (:mod:`jaxsoccer.game.scenarios`).

**Go to ball** (``EnvConfig.task = "go_to_ball"``): one player, nobody else. Spawn
(``EnvConfig.spawn = "skill_go_to_ball"``): the ball uniform in the rectangle of
``EnvParams.ball_x_min/max`` x ``ball_y_min/max`` (fractions of the half length / width; the
scenario's defaults cover the whole offensive half), at rest or rolling in a uniform direction at a
speed uniform in [0, ``EnvParams.ball_speed_max``] m/cycle (0 by default: at rest); the player
uniform in the same rectangle with a uniform body angle, and at least ``MIN_START_DIST`` metres
from the ball (a closer draw is pushed away along the ball-player line). Success (reported as
HFO's GOAL status, so every goal-rate figure reads as the success rate): the ball within the
server's kickable area of the player (``player_size + ball_size + kickable_margin`` of the
physics params, 1.085 m by default). The trial also ends, as a failure, when the ball leaves the
HFO area or rolls into the goal (both OUT_OF_BOUNDS), or at ``frames_per_trial`` (OUT_OF_TIME; 330
in the scenario); the untouched-ball rule is off.

Observation ``obs = "skill_go_to_ball"`` (seed 003's eq. 3.5, rcssserver units), per agent:
``[sin(ball angle), cos(ball angle), ball distance (m), own velocity x, y in the body frame
(m/cycle), stamina / stamina_max]``; the ball angle is the ball's direction relative to the body.

**Shoot to goal** (``EnvConfig.task = "shoot_to_goal"``): HFO's own statuses (success = GOAL;
a miss ends the trial when the ball leaves the HFO area, OUT_OF_BOUNDS; a scripted goalie's catch
is CAPTURED_BY_DEFENSE; ``frames_per_trial`` 100 in the scenarios). Spawn
(``spawn = "skill_shoot_to_goal"``): the ball at rest, uniform over the points of the offensive
half within ``SHOOT_RADIUS`` (30 m) of the goal centre; the player at a uniform distance in
``[0.4, 0.9]`` m from it (inside HFO's 1.03 m kickable test) in a uniform direction, with a
uniform body angle; a defender (the scripted goalie of ``skill_shoot_vs_keeper``) on the goal
line centre, others at uniform points of the same area. Observation ``obs = "skill_shoot"`` (seed
003's eq. 3.11), per agent: ``[ball x, y relative to the player in its body frame (m), ball
velocity x, y in the body frame (m/cycle), distance from the ball to the goal centre (m),
sin, cos of the angle to the left post, sin, cos of the angle to the right post]`` (the posts'
directions from the player, relative to its body).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from jaxsoccer import physics as ph
from jaxsoccer.game.state import GOAL, IN_GAME, OUT_OF_BOUNDS
from jaxsoccer.sim import field
from jaxsoccer.sim.vecmath import rotate, safe_norm, vec_angle, wrap_angle

TASKS = ("hfo", "go_to_ball", "shoot_to_goal")
SPAWNS = ("skill_go_to_ball", "skill_shoot_to_goal")
OBS = {"skill_go_to_ball": 6, "skill_shoot": 9}  # obs mode -> features per agent
MIN_START_DIST = 2.0  # metres between the player and the ball at a go-to-ball spawn
SHOOT_RADIUS = 30.0  # metres from the goal centre: where a shooting trial starts
SHOOT_BALL_DIST = (0.4, 0.9)  # metres between the player and the ball at a shooting spawn
MAX_DIST = 2.0 * float(np.hypot(field.HALF_LENGTH, field.HALF_WIDTH))


def _uniform_in_range(key, params, n, dt):
    """``n`` points uniform in the ball spawn rectangle (metres)."""
    u = jax.random.uniform(key, (n, 2), dt)
    x = (params.ball_x_min + (params.ball_x_max - params.ball_x_min) * u[:, 0]) * field.HALF_LENGTH
    y = (params.ball_y_min + (params.ball_y_max - params.ball_y_min) * u[:, 1]) * field.HALF_WIDTH
    return jnp.stack([x, y], -1)


def go_to_ball_spawn(key, world: ph.World, params, layout) -> ph.World:
    """The go-to-ball trial start (module docstring); other players, if any, uniform in the same rectangle."""
    kb, kp, kv, kd, kbody = jax.random.split(key, 5)
    dt = world.pos.dtype
    P = layout.num_players
    ball = _uniform_in_range(kb, params, 1, dt)[0]
    pos = _uniform_in_range(kp, params, P, dt)
    rel = pos[0] - ball
    d = safe_norm(rel)
    away = jnp.where(d > 1e-6, rel / jnp.maximum(d, 1e-6), jnp.array([-1.0, 0.0], dt))
    pos = pos.at[0].set(jnp.where(d < MIN_START_DIST, ball + MIN_START_DIST * away, pos[0]))
    speed = jax.random.uniform(kv, (), dt) * params.ball_speed_max
    heading = jax.random.uniform(kd, (), dt, -jnp.pi, jnp.pi)
    ball_vel = speed * jnp.stack([jnp.cos(heading), jnp.sin(heading)])
    w = ph.place(world, pos, ball_pos=ball, ball_vel=ball_vel, recover=True, params=params.physics)
    body = jax.random.uniform(kbody, (P,), dt, -jnp.pi, jnp.pi)
    return w.replace(vel=jnp.zeros_like(w.vel), body=body)


def shoot_spawn(key, world: ph.World, params, layout) -> ph.World:
    """The shooting trial start (module docstring)."""
    kb, kr, ka, kbody, ko = jax.random.split(key, 5)
    dt = world.pos.dtype
    P = layout.num_players
    goal = jnp.array([field.HALF_LENGTH, 0.0], dt)
    # uniform in the half disc's part of the half: polar draws (sqrt for area), the few outside rejected by folding in
    u = jax.random.uniform(kb, (2,), dt)
    r = SHOOT_RADIUS * jnp.sqrt(u[0])
    a = jnp.pi / 2 + jnp.pi * u[1]  # pointing away from the goal line, into the field
    ball = goal + r * jnp.stack([jnp.cos(a), jnp.sin(a)])
    ball = ball.at[1].set(jnp.clip(ball[1], -field.HALF_WIDTH + 1.0, field.HALF_WIDTH - 1.0))
    d = jax.random.uniform(kr, (), dt, *SHOOT_BALL_DIST)
    th = jax.random.uniform(ka, (), dt, -jnp.pi, jnp.pi)
    me = ball - d * jnp.stack([jnp.cos(th), jnp.sin(th)])
    others = goal - jnp.array([SHOOT_RADIUS / 2, 0.0], dt) + jax.random.uniform(ko, (P, 2), dt, -10.0, 10.0)
    pos = others.at[0].set(me)
    if layout.defense_slots:
        pos = pos.at[layout.defense_slots[0]].set(jnp.array([field.HALF_LENGTH - 1.0, 0.0], dt))
    w = ph.place(world, pos, ball_pos=ball, ball_vel=jnp.zeros(2, dt), recover=True, params=params.physics)
    body = jax.random.uniform(kbody, (P,), dt, -jnp.pi, jnp.pi)
    return w.replace(vel=jnp.zeros_like(w.vel), body=body)


def spawn(name: str, key, world: ph.World, params, layout) -> ph.World:
    if name == "skill_go_to_ball":
        return go_to_ball_spawn(key, world, params, layout)
    if name == "skill_shoot_to_goal":
        return shoot_spawn(key, world, params, layout)
    raise ValueError(f"unknown skill spawn {name!r}; built in: {', '.join(SPAWNS)}")


def reached_ball(world: ph.World, layout, params):
    """() bool: the first controlled player has the ball within the server's kickable area."""
    slot = layout.agent_slots[0]
    pp = params.physics
    area = pp.player_size + pp.ball_size + pp.kickable_margin
    return safe_norm(world.ball_pos - world.pos[slot]) < area


def task_status(task: str, status, world: ph.World, layout, params):
    """The cycle's status with the task's success rule applied (success = GOAL) where the game
    is still on."""
    if task in ("hfo", "shoot_to_goal"):  # shooting: HFO's statuses, GOAL the success
        return status
    if task == "go_to_ball":  # a rolling ball that crosses the goal line has left play: a failure
        status = jnp.where(status == GOAL, OUT_OF_BOUNDS, status)
        return jnp.where((status == IN_GAME) & reached_ball(world, layout, params), GOAL, status).astype(status.dtype)
    raise ValueError(f"unknown task {task!r}; allowed: {', '.join(TASKS)}")


def go_to_ball_features(world: ph.World, slot: int, physics) -> jnp.ndarray:
    """Seed 003's eq. 3.5 observation of player ``slot`` (module docstring)."""
    rel = world.ball_pos - world.pos[slot]
    ang = wrap_angle(vec_angle(rel) - world.body[slot])
    v = rotate(world.vel[slot], -world.body[slot])
    stamina = world.stamina[slot] / physics.stamina_max
    return jnp.stack([jnp.sin(ang), jnp.cos(ang), safe_norm(rel), v[0], v[1], stamina]).astype(jnp.float32)


def shoot_features(world: ph.World, slot: int, physics) -> jnp.ndarray:
    """Seed 003's eq. 3.11 observation of player ``slot`` (module docstring)."""
    me, body = world.pos[slot], world.body[slot]
    ball = rotate(world.ball_pos - me, -body)
    bvel = rotate(world.ball_vel - world.vel[slot], -body)
    half = physics.goal_width / 2.0
    d_goal = safe_norm(world.ball_pos - jnp.array([field.HALF_LENGTH, 0.0], world.pos.dtype))
    posts = []
    for y in (-half, half):  # left post (y < 0, the attacking side's left), then right
        ang = wrap_angle(vec_angle(jnp.stack([field.HALF_LENGTH - me[0], y - me[1]])) - body)
        posts += [jnp.sin(ang), jnp.cos(ang)]
    return jnp.stack([ball[0], ball[1], bvel[0], bvel[1], d_goal] + posts).astype(jnp.float32)


def observe(obs: str, state, layout, physics) -> jnp.ndarray:
    """``(A, OBS[obs])`` float32 skill observations of the controlled agents."""
    if obs not in OBS:
        raise ValueError(f"unknown skill observation {obs!r}; built in: {', '.join(OBS)}")
    fn = go_to_ball_features if obs == "skill_go_to_ball" else shoot_features
    rows = [fn(state.world, s, physics) for s in layout.agent_slots]
    return jnp.stack(rows) if rows else jnp.zeros((0, OBS[obs]), jnp.float32)


def bounds(obs: str, num_agents: int):
    """``(low, high)`` (A, n) arrays covering every value of a skill observation."""
    if obs == "skill_shoot":
        lo = np.array([-MAX_DIST, -MAX_DIST, -6.0, -6.0, 0.0, -1.0, -1.0, -1.0, -1.0], np.float32)
        hi = np.array([MAX_DIST, MAX_DIST, 6.0, 6.0, MAX_DIST, 1.0, 1.0, 1.0, 1.0], np.float32)
        return np.tile(lo, (num_agents, 1)), np.tile(hi, (num_agents, 1))
    lo = np.array([-1.0, -1.0, 0.0, -3.0, -3.0, 0.0], np.float32)
    hi = np.array([1.0, 1.0, MAX_DIST, 3.0, 3.0, 1.0], np.float32)
    return np.tile(lo, (num_agents, 1)), np.tile(hi, (num_agents, 1))
