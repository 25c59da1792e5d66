"""HFO's referee (spec hfo.md section 1, physics.md section 12): trial spawn, and the per-cycle
analysis in HFO's order: GOAL -> OUT_OF_BOUNDS (of the previous cycle's ball position) ->
CAPTURED_BY_DEFENSE (two defender touches; the goalie at once) -> OUT_OF_TIME.

Pure functions of ``EnvState``; the environment calls ``analyse`` after every physics step and
``spawn`` at each trial start (same-step autoreset: HFO's dead frame and hidden NOOP cycles are
not reproduced).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from jaxsoccer import physics as ph
from jaxsoccer.behaviours.context import MEMORY_WIDTH
from jaxsoccer.game import hooks, skill_tasks
from jaxsoccer.game.params import EnvParams, Layout
from jaxsoccer.game.state import CAPTURED_BY_DEFENSE, GOAL, IN_GAME, OUT_OF_BOUNDS, OUT_OF_TIME, EnvState, EpisodeStats, RewardMemory
from jaxsoccer.sim import field
from jaxsoccer.sim.vecmath import safe_norm

# The offense offset table of the reset, permuted each trial (in units of 10.5 m).
OFFSETS = ((-1, -1), (-1, 1), (1, 1), (1, -1), (0, 2), (0, -2), (-2, -2), (-2, 2), (2, 2), (2, -2))
SPAWN_STEP = 10.5  # 0.1 x pitch length, used for both axes
OFFENSE_X_RANGE = (-0.1, field.HALF_LENGTH)
SPAWN_Y_LIMIT = 27.2  # 0.8 x half width
DEFENDER_X_RANGE = (42.0, field.HALF_LENGTH)
GOALIE_SPAWN = (field.HALF_LENGTH, 0.0)


def goal_crossed(p_prev, p, ball_size=0.085, goal_width=field.GOAL_WIDTH):
    """True when the ball's path p_prev -> p enters the right goal (x = +52.5) this cycle.

    The ball must be entirely over the line (x > 52.5 + ball_size) now and not before, in the right
    half, not coming from behind the posts, and cross x = 52.5 + ball_size within
    |y| <= goal_width/2 + post radius (7.07 m).
    """
    X = field.HALF_LENGTH + ball_size
    px, py = p_prev[..., 0], p_prev[..., 1]
    x, y = p[..., 0], p[..., 1]
    mouth = goal_width / 2 + field.GOAL_POST_RADIUS
    moved = px != x
    dx = jnp.where(moved, x - px, 1.0)
    y_star = py + (y - py) * (X - px) / dx
    return moved & (jnp.abs(x) > X) & ~(jnp.abs(px) > X) & (x > 0) & ~((jnp.abs(py) > mouth) & (jnp.abs(px) > field.HALF_LENGTH)) & (jnp.abs(y_star) <= mouth)


def in_hfo_area(p):
    """0 <= x <= 52.5 and |y| <= 34 (ball centre, no radius margin)."""
    return (p[..., 0] >= 0.0) & (p[..., 0] <= field.HALF_LENGTH) & (jnp.abs(p[..., 1]) <= field.HALF_WIDTH)


def server_kickable_area(params: EnvParams, num_players: int):
    pp = params.physics
    return jnp.broadcast_to(jnp.asarray(pp.player_size + pp.ball_size + pp.kickable_margin), (num_players,))


def spawn(key, world: ph.World, params: EnvParams, layout: Layout) -> ph.World:
    """HFO's trial reset (spec 1.2): ball, offense (one optionally on the ball, the others at
    permuted offsets around it), goalie on the goal line centre, defenders near the goal; zero
    velocities, stamina recovered, body angles and countdowns kept."""
    kb, kp, ko, kx, kd = jax.random.split(key, 5)
    dt = world.pos.dtype
    u = jax.random.uniform(kb, (2,), dt)
    bx = (params.ball_x_min + (params.ball_x_max - params.ball_x_min) * u[0]) * field.HALF_LENGTH
    by = (params.ball_y_min + (params.ball_y_max - params.ball_y_min) * u[1]) * field.HALF_WIDTH
    ball = jnp.stack([bx, by])
    n_off = len(layout.offense_slots)
    offs = jnp.asarray(OFFSETS, dt)[jax.random.permutation(kp, len(OFFSETS))][:n_off]
    k = jnp.asarray(params.offense_on_ball, jnp.int32)
    rand_idx = jax.random.randint(ko, (), 0, n_off)
    on_ball = jnp.where(k > n_off, rand_idx, k - 1)
    on_ball = jnp.where(k <= 0, -1, on_ball)
    uo = jax.random.uniform(kx, (n_off, 2), dt)
    ox = jnp.clip(bx + SPAWN_STEP * (uo[:, 0] + offs[:, 0]), *OFFENSE_X_RANGE)
    oy = jnp.clip(by + SPAWN_STEP * (uo[:, 1] + offs[:, 1]), -SPAWN_Y_LIMIT, SPAWN_Y_LIMIT)
    opos = jnp.stack([ox, oy], -1)
    idx = jnp.arange(n_off)
    opos = jnp.where((idx == on_ball)[:, None], jnp.stack([bx - 0.1, by]), opos)
    n_def = len(layout.defense_slots)
    ud = jax.random.uniform(kd, (n_def, 2), dt)
    dpos = jnp.stack([DEFENDER_X_RANGE[0] + (DEFENDER_X_RANGE[1] - DEFENDER_X_RANGE[0]) * ud[:, 0], -SPAWN_Y_LIMIT + 2 * SPAWN_Y_LIMIT * ud[:, 1]], -1)
    goalie = jnp.asarray([layout.goalie[s] for s in layout.defense_slots], bool) if n_def else jnp.zeros((0,), bool)
    dpos = jnp.where(goalie[:, None], jnp.asarray(GOALIE_SPAWN, dt), dpos)
    pos = jnp.concatenate([opos, dpos], 0) if n_def else opos
    w = ph.place(world, pos, ball_pos=ball, recover=True, params=params.physics)
    return w.replace(vel=jnp.zeros_like(w.vel))


def hooked_spawn(name: str, key, world: ph.World, params: EnvParams, layout: Layout) -> ph.World:
    """The trial reset of the spawn hook registered as ``name`` (see :mod:`jaxsoccer.game.hooks`):
    its ball and player positions (and velocities / body angles where it gives them), stamina
    recovered as in HFO's reset."""
    fn = hooks.get("spawn", name)
    if fn is None:
        raise ValueError(f"unknown spawn {name!r}; 'hfo' or a registered spawn hook: {', '.join(hooks.registered('spawn')) or 'none registered'}")
    out = fn(key, params, layout)
    if not isinstance(out, dict) or not {"ball_pos", "pos"} <= set(out):
        raise ValueError(f"spawn hook {name!r} must return a dict with 'ball_pos' (2,) and 'pos' (P, 2), got {type(out).__name__}")
    extra = sorted(set(out) - set(hooks.SPAWN_KEYS))
    if extra:
        raise ValueError(f"spawn hook {name!r} returned unknown key(s) {extra}; allowed: {', '.join(hooks.SPAWN_KEYS)}")
    P, dt = layout.num_players, world.pos.dtype
    want = {"ball_pos": (2,), "ball_vel": (2,), "pos": (P, 2), "vel": (P, 2), "body": (P,)}
    for k, v in out.items():
        if jnp.shape(v) != want[k]:
            raise ValueError(f"spawn hook {name!r}: {k} has shape {jnp.shape(v)}; this game ({P} players) needs {want[k]}")
    w = ph.place(world, jnp.asarray(out["pos"], dt), ball_pos=jnp.asarray(out["ball_pos"], dt), recover=True, params=params.physics)
    w = w.replace(vel=jnp.asarray(out["vel"], dt) if "vel" in out else jnp.zeros_like(w.vel))
    if "ball_vel" in out:
        w = w.replace(ball_vel=jnp.asarray(out["ball_vel"], dt))
    if "body" in out:
        w = w.replace(body=jnp.asarray(out["body"], dt))
    return w


def start_trial(key, state: EnvState, params: EnvParams, layout: Layout, spawn_name: str = "hfo") -> EnvState:
    """Spawn a new trial from ``state`` (keeping body angles and countdowns) and reset counters;
    ``spawn_name``: HFO's spawn (``"hfo"``) or a registered spawn hook."""
    if spawn_name == "hfo":
        w = spawn(key, state.world, params, layout)
    elif spawn_name in skill_tasks.SPAWNS:
        w = skill_tasks.spawn(spawn_name, key, state.world, params, layout)
    else:
        w = hooked_spawn(spawn_name, key, state.world, params, layout)
    w = w.replace(
        coll_ball=jnp.zeros_like(w.coll_ball),
        coll_player=jnp.zeros_like(w.coll_player),
        coll_post=jnp.zeros_like(w.coll_post),
        kicked=jnp.zeros_like(w.kicked),
        tackled=jnp.zeros_like(w.tackled),
        caught=jnp.zeros_like(w.caught),
        ball_coll_post=jnp.asarray(False),
    )
    return state.replace(
        **_trial_start_fields(w, layout),
        trials=state.trials + 1,
        npc_memory=jnp.zeros_like(state.npc_memory),
    )


def _trial_start_fields(w, layout: Layout) -> dict:
    """The EnvState fields every trial starts from, for the spawned world ``w``."""
    return dict(
        world=w,
        ball_prev=w.ball_pos,
        take_time=jnp.asarray(0, jnp.int32),
        untouched=jnp.asarray(0, jnp.int32),
        holder=jnp.asarray(-1, jnp.int32),
        trial_time=jnp.asarray(0, jnp.int32),
        first_obs=jnp.asarray(True),
        stats=EpisodeStats.zeros(layout.num_players),
    )


def timeout_causes(state: EnvState, params: EnvParams):
    """The two rules behind HFO's OUT_OF_TIME, as () bools for the cycle after ``state``: the
    frame limit (the trial's cycle count exceeds ``frames_per_trial``, a time limit) and the
    untouched-ball rule (nobody had the ball within the kickable area for more than
    ``untouched_time`` cycles, a failure of play). Both may hold at once. The status is
    OUT_OF_TIME when either holds and no earlier rule (goal, out of bounds, capture) fired."""
    U = jnp.asarray(params.untouched_time)
    F = jnp.asarray(params.frames_per_trial)
    return (F > 0) & (state.trial_time + 1 > F), (U > 0) & (state.untouched > U)


def analyse(state: EnvState, world: ph.World, params: EnvParams, layout: Layout):
    """The referee's analysis after a physics step that produced ``world`` (spec 1.3).

    Returns (status, new state): counters, holder, previous ball position and episode statistics
    updated; ``state.world`` is replaced by ``world``. The caller starts a new trial when the
    status is terminal.
    """
    ball = world.ball_pos
    b_prev = state.ball_prev
    pp = params.physics
    goal = goal_crossed(b_prev, ball, pp.ball_size, pp.goal_width)
    oob = ~in_hfo_area(b_prev)
    captured_take = state.take_time >= 2
    trial_time = state.trial_time + 1
    frame_limit, untouched_limit = timeout_causes(state, params)
    timeout = frame_limit | untouched_limit

    # in-game scan: offense in slot order, then defense; the first defender in range stops it
    P = layout.num_players
    side = jnp.asarray(layout.side)
    dist = safe_norm(ball[None, :] - world.pos)
    near = world.enabled & (dist < server_kickable_area(params, P))
    off_near = near & (side > 0)
    def_near = near & (side < 0)
    any_def = jnp.any(def_near)
    any_off = jnp.any(off_near)
    idx = jnp.arange(P)
    first_def = jnp.min(jnp.where(def_near, idx, P))
    last_off = jnp.max(jnp.where(off_near, idx, -1))
    scan_holder = jnp.where(any_def, first_def, jnp.where(any_off, last_off, state.holder))
    scan_take = jnp.where(any_def, state.take_time + 1, jnp.where(any_off, 0, state.take_time))
    scan_untouched = jnp.where(any_def | any_off, 0, state.untouched + 1)
    goalie_holds = (layout.goalie_slot >= 0) & (scan_holder == layout.goalie_slot)

    status = jnp.where(
        goal,
        GOAL,
        jnp.where(
            oob,
            OUT_OF_BOUNDS,
            jnp.where(captured_take, CAPTURED_BY_DEFENSE, jnp.where(timeout, OUT_OF_TIME, jnp.where(goalie_holds, CAPTURED_BY_DEFENSE, IN_GAME))),
        ),
    ).astype(jnp.int32)
    scanned = ~(goal | oob | captured_take | timeout)
    holder = jnp.where(scanned, scan_holder, state.holder).astype(jnp.int32)
    take = jnp.where(scanned, scan_take, state.take_time).astype(jnp.int32)
    untouched = jnp.where(scanned, scan_untouched, state.untouched).astype(jnp.int32)

    # statistics: kicks, completed passes (holder changes between offense players after a kick
    # by the previous holder), goals credited to the holder, assists to whoever passed to them
    st = state.stats
    kicked_any = jnp.any(world.kicked)
    kicker = jnp.where(kicked_any, jnp.argmax(world.kicked), st.last_kicker).astype(jnp.int32)
    prev_h = state.holder
    changed = scanned & (holder != prev_h) & (holder >= 0)
    is_off = lambda i: (i >= 0) & (jnp.asarray(layout.side)[jnp.clip(i, 0, P - 1)] > 0)
    completed = changed & is_off(prev_h) & is_off(holder) & (st.last_kicker == prev_h)
    passes = st.passes.at[jnp.clip(prev_h, 0, P - 1)].add(jnp.where(completed, 1, 0))
    pass_from = jnp.where(completed, prev_h, jnp.where(changed, -1, st.pass_from)).astype(jnp.int32)
    scorer = jnp.clip(state.holder, 0, P - 1)
    credited = (status == GOAL) & (state.holder >= 0)
    goals = st.goals.at[scorer].add(jnp.where(credited, 1, 0))
    assisted = credited & (st.pass_from >= 0) & (st.pass_from != state.holder) & is_off(state.holder)
    assists = st.assists.at[jnp.clip(st.pass_from, 0, P - 1)].add(jnp.where(assisted, 1, 0))
    stats = st.replace(
        length=st.length + 1,
        goals=goals,
        passes=passes,
        assists=assists,
        last_touch=holder,
        last_kicker=kicker,
        pass_from=pass_from,
    )
    new = state.replace(
        world=world,
        ball_prev=ball,
        take_time=take,
        untouched=untouched,
        holder=holder,
        trial_time=trial_time,
        first_obs=jnp.asarray(False),
        stats=stats,
    )
    return status, new


def new_state(key, params: EnvParams, layout: Layout, dtype=None, spawn_name: str = "hfo") -> EnvState:
    """The state at the start of the first trial: a fresh world (body angles uniform in [-pi, pi),
    since there is no previous trial to inherit them from), counters zero, first trial spawned."""

    kb, ks = jax.random.split(key)
    side, unum, goalie, _ = layout.arrays()
    P = layout.num_players
    w = ph.new_world(P, side=side, unum=unum, goalie=goalie, params=params.physics, dtype=dtype)
    w = w.replace(body=jax.random.uniform(kb, (P,), w.body.dtype, -jnp.pi, jnp.pi))
    A = layout.num_agents
    st = EnvState(
        **_trial_start_fields(w, layout),
        trials=jnp.asarray(0, jnp.int32),
        last_action_ok=jnp.zeros((A,), bool),
        npc_memory=jnp.zeros((P, MEMORY_WIDTH), w.pos.dtype),
        reward_mem=RewardMemory.zeros(A),
    )
    return start_trial(ks, st, params, layout, spawn_name)
