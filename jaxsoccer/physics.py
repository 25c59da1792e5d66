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

* smooth: dash power, turn moment, kick power and direction, tackle direction, initial positions
  and velocities, through decay, integration and the kick's distance/angle rate; the dash
  direction (with ``dash_angle_step = 0``) is piecewise smooth: its rate uses ``|direction|``,
  kinked at 0 and +-90 degrees, where autodiff gives one side's derivative;
* zero gradient: the kickable gate, tackle/catch success, the catch teleport target's dependence
  on the ball is smooth but the decision is not, quantised dash directions (45 degrees in v15,
  the default: the gradient w.r.t. the direction is exactly 0, and a gradient through a real dash
  warns once), the power / moment argument clamps outside their
  ranges, the acceleration and speed clamps when they bind (the gradient is that of the clamped
  vector), stamina floors and the dash's stamina limit;
* undefined at, finite near: collision onsets (the hard overlap test and the ``v <- -0.1 v`` flip
  are discontinuous in the state), goal-post bounces, and angle wrapping at +-pi. Zero vectors
  (rest, exact overlap) use the safe-norm pattern, so no NaN ever appears.
"""

from __future__ import annotations

import warnings
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
from jax.custom_derivatives import SymbolicZero

from jaxsoccer.sim.collisions import post_bounce, resolve_collisions
from jaxsoccer.sim.params import PhysicsParams
from jaxsoccer.sim.vecmath import deg2rad, polar, rotate, safe_atan2, safe_norm, safe_pow, safe_unit, vec_angle, wrap_angle
from jaxsoccer.sim.world import CATCH, COMMAND_NAMES, DASH, KICK, LEFT, NONE, RIGHT, TACKLE, TURN, Commands, World, new_world, place

# Number of uniform draws per object per step (one block per step, see ``_draws``).
_N_DRAWS = 12
N_DRAWS = _N_DRAWS

# ------------------------------------------------------------------------------------ internals


def per_player(x, P, dtype):
    """A parameter as a (P,) array (scalars broadcast; per-player arrays pass through)."""
    return jnp.broadcast_to(jnp.asarray(x, dtype), (P,))


def _draws(key, n_obj, dtype):
    """All uniforms of one step in one call: (n_obj, _N_DRAWS) in [0, 1)."""
    return jax.random.uniform(key, (n_obj, _N_DRAWS), dtype)


def _polar_noise(u_r, u_phi, max_r):
    """rcssserver's polar noise: radius U(0, |max_r|), angle U(-pi, pi)."""
    return polar(jnp.abs(max_r) * u_r, (2.0 * u_phi - 1.0) * jnp.pi)


def update_stamina(world: World, params: PhysicsParams) -> World:
    """Spec section 9 (the v13+ model) for every enabled player, after the step's motion."""
    P = world.num_players
    dt = world.stamina.dtype
    pp = lambda x: per_player(x, P, dt)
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


def kickable_area(params: PhysicsParams, num_players: int, dtype=jnp.float32):
    """(P,) the server's kickable area of each player (m): player_size + ball_size + kickable_margin,
    1.085 m by default; the one place every layer takes it from."""
    return per_player(params.player_size + params.ball_size + params.kickable_margin, num_players, dtype)


def kickable(world: World, params: PhysicsParams):
    """(P,) bool: the ball centre is within the player's kickable area (inclusive), enabled only."""
    dist = safe_norm(world.ball_pos[None, :] - world.pos)
    return world.enabled & (dist <= kickable_area(params, world.num_players, world.pos.dtype))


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
#
# One cycle in the server's order (physics spec section 3). Each stage below is a pure function
# of arrays; :func:`step` calls them in this order:
#   1. body commands  (:func:`dash`, :func:`turn`, :func:`kick`, :func:`tackle`, :func:`catch`):
#      read the previous cycle's state, queue accelerations, turn bodies, move a catching goalie;
#   2. the collision check right after a successful catch (:func:`resolve_collisions`);
#   3. accelerations (:func:`accelerate`): clamps, movement noise, wind;
#   4. move (:func:`move`): position update with the goal-post bounce;
#   5. decay (:func:`decay`);
#   6. collisions (:func:`resolve_collisions`);
#   7. counters and stamina (:func:`_finish`, :func:`update_stamina`).


class Relative(NamedTuple):
    """Player -> ball geometry of the previous cycle, shared by the body commands."""

    r: jax.Array  # (P, 2) ball position relative to each player
    dist: jax.Array  # (P,)
    rdir: jax.Array  # (P,) direction of the ball (radians, world frame)
    psize: jax.Array  # (P,) player radius
    speed_rate: jax.Array  # () the ball-speed term of the kick / tackle noise


def _uniforms(world: World, key, uniforms):
    """The step's random numbers ``(P + 1, N_DRAWS)`` (zeros when deterministic) and whether any apply."""
    P, dt = world.num_players, world.pos.dtype
    N = P + 1  # objects: ball first, then players
    use_key = key is not None or uniforms is not None
    if uniforms is not None:
        if uniforms.shape != (N, _N_DRAWS):
            raise ValueError(f"uniforms has shape {uniforms.shape}; expected ({N}, {_N_DRAWS}) for {P} players")
        return jnp.asarray(uniforms, dt), use_key
    return (_draws(key, N, dt) if use_key else jnp.zeros((N, _N_DRAWS), dt)), use_key


def _relative(world: World, params: PhysicsParams, pp) -> Relative:
    r = world.ball_pos[None, :] - world.pos
    speed_rate = 0.5 + 0.5 * safe_norm(world.ball_vel) / (params.ball_speed_max * params.ball_decay)
    return Relative(r=r, dist=safe_norm(r), rdir=vec_angle(r), psize=pp(params.player_size), speed_rate=speed_rate)


DASH_DIRECTION_WARNING = (
    "jaxsoccer: a gradient flows through the dash direction, which is quantised to "
    "PhysicsParams.dash_angle_step degrees (HFO v15's default: 45): where that step is > 0 the "
    "derivative w.r.t. the direction is exactly 0. Set dash_angle_step=0 for a piecewise-smooth "
    "direction (kinks at 0 and +-90 degrees, from the dash rate's |direction|), or "
    "dash_direction_straight_through=1 for a straight-through surrogate of the quantised one."
)
_warned = {"dash_direction": False}


def _warn_dash_direction(quantised_dash):
    """The host side of the warning: ``quantised_dash`` is one flag, or one per game of a vmapped
    batch (one call for the whole batch); returns zeros of its shape (see ``_quantise_jvp``)."""
    flags = np.asarray(quantised_dash)
    if bool(np.any(flags)) and not _warned["dash_direction"]:
        _warned["dash_direction"] = True  # once per process
        warnings.warn(DASH_DIRECTION_WARNING, stacklevel=2)
    return np.zeros(flags.shape, np.float32)


@jax.custom_jvp
def quantise_dash_direction(ddir, step, dashing, through=0.0):
    """The dash direction rounded to multiples of ``step`` degrees (unchanged when ``step`` is 0);
    ``dashing`` (bool, ``ddir``'s shape): who dashes this cycle (only they get the warning);
    ``through`` (PhysicsParams.dash_direction_straight_through): the derivative w.r.t. ``ddir``
    where quantised (0: the true one; 1: straight through). The value never depends on it."""
    step_ok = step >= 1e-10
    sstep = jnp.where(step_ok, step, 1.0)
    return jnp.where(step_ok, sstep * jnp.round(ddir / sstep), ddir)


def _quantise_jvp(primals, tangents):
    ddir, step, dashing, through = primals
    t_dir, t_step, _, _ = tangents
    out = quantise_dash_direction(ddir, step, dashing, through)
    step_ok = step >= 1e-10
    # d/dstep of step * round(dir / step) is round(dir / step) (the round itself is flat)
    via_step = jnp.zeros_like(out) if isinstance(t_step, SymbolicZero) else jnp.where(step_ok, jnp.round(ddir / jnp.where(step_ok, step, 1.0)) * t_step, 0.0)
    if isinstance(t_dir, SymbolicZero):
        return out, via_step
    # differentiated w.r.t. a dash direction: warn (at run time, once) when a player really dashes
    # with a quantised direction, where that derivative is 0 (no straight-through surrogate). A
    # pure callback called once per vmapped batch (a debug callback is unrolled into one call per
    # game: 256 games made an APG segment's gradient 100x slower); its zero output scales the
    # tangent so the call is kept
    flag = jnp.any(step_ok & dashing & (jnp.asarray(through) <= 0.0))
    zero = jax.pure_callback(_warn_dash_direction, jax.ShapeDtypeStruct((), jnp.float32), flag, vmap_method="broadcast_all")
    t_dir = t_dir * (1.0 + zero).astype(t_dir.dtype)
    return out, via_step + jnp.where(step_ok, jnp.asarray(through, t_dir.dtype) * t_dir, t_dir)


quantise_dash_direction.defjvp(_quantise_jvp, symbolic_zeros=True)


def dash(world: World, commands: Commands, params: PhysicsParams, on, pp):
    """Dash (spec 5.1): ``(acceleration (P, 2), stamina (P,), slowness (P,))``; the stamina cost is
    paid now, the acceleration goes to the move."""
    dt = world.pos.dtype
    power = jnp.clip(commands.power, params.min_dash_power, params.max_dash_power)
    ddir = jnp.clip(commands.angle, params.min_dash_angle, params.max_dash_angle)
    ddir = quantise_dash_direction(
        ddir, jnp.asarray(params.dash_angle_step, ddir.dtype), jnp.broadcast_to(on, ddir.shape), jnp.asarray(params.dash_direction_straight_through, ddir.dtype)
    )
    back = power < 0
    cost = jnp.where(back, -2.0 * power, power)
    cost = jnp.minimum(cost, world.stamina + pp(params.extra_stamina))
    stamina = jnp.where(on, jnp.maximum(0.0, world.stamina - cost), world.stamina)
    p_eff = jnp.where(back, -cost / 2.0, cost)
    adir = jnp.abs(ddir)
    rate = jnp.where(
        adir <= 90.0,
        params.side_dash_rate + (1.0 - params.side_dash_rate) * (1.0 - adir / 90.0),
        params.back_dash_rate - (params.back_dash_rate - params.side_dash_rate) * (1.0 - (adir - 90.0) / 90.0),
    )
    rate = jnp.clip(rate, 0.0, 1.0)
    slow_team = jnp.where(world.side == LEFT, params.slowness_on_top_for_left_team, params.slowness_on_top_for_right_team)
    slow = jnp.where(world.pos[:, 1] < 0, slow_team, 1.0).astype(dt)
    dash_a = jnp.abs(world.effort * p_eff * rate * pp(params.dash_power_rate)) / slow
    heading = world.body + deg2rad(ddir) + jnp.where(back, jnp.pi, 0.0)
    return jnp.where(on[:, None], polar(dash_a, heading), 0.0), stamina, slow


def turn(world: World, commands: Commands, params: PhysicsParams, on, u_noise, use_key: bool, pp):
    """Turn (spec 5.2): the new body angle (visible from the move on)."""
    moment = deg2rad(jnp.clip(commands.angle, params.minmoment, params.maxmoment))
    turn_noise = 1.0 + (2.0 * u_noise - 1.0) * params.player_rand if use_key else 1.0
    speed = safe_norm(world.vel)
    turned = wrap_angle(world.body + turn_noise * moment / (1.0 + pp(params.inertia_moment) * speed))
    return jnp.where(on, turned, world.body)


def kick(world: World, commands: Commands, params: PhysicsParams, on, rel: Relative, up, use_key: bool, pp):
    """Kick (spec 6): ``(kicked (P,), can_kick (P,), ball acceleration (2,))``."""
    body = world.body
    can_kick = world.enabled & (rel.dist <= rel.psize + params.ball_size + pp(params.kickable_margin))
    kick_ok = on & can_kick
    kpow = jnp.clip(commands.power, params.minpower, params.maxpower)
    kdir = deg2rad(jnp.clip(commands.angle, params.minmoment, params.maxmoment))
    dir_diff = jnp.abs(wrap_angle(rel.rdir - body))
    dist_ball = rel.dist - rel.psize - params.ball_size
    kmargin = pp(params.kickable_margin)
    eff = kpow * pp(params.kick_power_rate) * (1.0 - 0.25 * dir_diff / jnp.pi - 0.25 * dist_ball / kmargin)
    kick_acc = polar(eff, body + kdir)
    if use_key:
        pos_rate = 0.5 + 0.25 * (dir_diff / jnp.pi + dist_ball / kmargin)
        m = pp(params.kick_rand) * (kpow / params.maxpower) * (pos_rate + rel.speed_rate)
        kick_acc = kick_acc + _polar_noise(up[:, 3], up[:, 4], m)
    return kick_ok, can_kick, jnp.sum(jnp.where(kick_ok[:, None], kick_acc, 0.0), 0)


def tackle(world: World, commands: Commands, params: PhysicsParams, on, can_kick, rel: Relative, up, use_key: bool, pp):
    """Tackle (spec 7.2; the foul variant when an opponent can kick):
    ``(won (P,), ball acceleration (2,), tackle countdowns (P,))``."""
    body = world.body
    opp_kick = jnp.any(can_kick[None, :] & (world.side[None, :] != world.side[:, None]), 1)
    foul_mode = commands.foul & opp_kick
    fail = tackle_fail_prob(world, params, foul=foul_mode)
    possible = fail < 1.0
    t_prob = jnp.where(possible, 1.0 - jnp.minimum(fail, 1.0), 0.0)
    t_win = on & _decide(t_prob, commands.tackle_outcome, up[:, 7], use_key)
    tang = deg2rad(jnp.clip(commands.angle, -180.0, 180.0))
    bb = rotate(rel.r, -body)
    t_eff = (
        params.max_back_tackle_power + (params.max_tackle_power - params.max_back_tackle_power) * (1.0 - jnp.abs(tang) / jnp.pi)
    ) * params.tackle_power_rate
    t_eff = t_eff * (1.0 - 0.5 * jnp.abs(safe_atan2(bb[:, 1], bb[:, 0])) / jnp.pi)
    t_acc = polar(t_eff, body + tang)
    if use_key:
        m = pp(params.kick_rand) * params.tackle_rand_factor * (0.5 + 0.5 * (1.0 - jnp.minimum(fail, 1.0)) + rel.speed_rate)
        t_acc = t_acc + _polar_noise(up[:, 5], up[:, 6], m)
    freeze = on & ~(foul_mode & t_win)
    tackle_cycles = jnp.where(freeze, jnp.asarray(params.tackle_cycles).astype(jnp.int32), world.tackle_cycles)
    return t_win, jnp.sum(jnp.where(t_win[:, None], t_acc, 0.0), 0), tackle_cycles


def catch(world: World, commands: Commands, params: PhysicsParams, on, rel: Relative, u_catch, use_key: bool, pp):
    """Goalie catch (spec 7.3): ``(caught (P,), punched (P,), ball acceleration of the punches (2,),
    catch bans (P,), catch direction (P,))``; a successful catch moves the goalie in :func:`step`."""
    body, bvel = world.body, world.ball_vel
    P = world.num_players
    try_catch = on & world.goalie & (world.catch_ban == 0)
    cdir = jnp.clip(jnp.clip(commands.angle, params.min_catch_angle, params.max_catch_angle), -180.0, 180.0)
    cframe = rotate(rel.r, -(body + deg2rad(cdir)))
    rx, ry = cframe[:, 0], cframe[:, 1]
    delta = params.catchable_area_l * (pp(params.catchable_area_l_stretch) - 1.0)
    lmax, lmin = params.catchable_area_l + delta, params.catchable_area_l - delta
    half_w = params.catchable_area_w / 2.0
    in_max = (rx >= 0) & (rx <= lmax) & (jnp.abs(ry) <= half_w)
    in_min = (rx >= 0) & (rx <= lmin) & (jnp.abs(ry) <= half_w)
    band = jnp.where(lmax > lmin, lmax - lmin, 1.0)
    c_prob = jnp.where(in_min, params.catch_probability, jnp.clip(params.catch_probability * (1.0 - (rx - lmin) / band), 0.0, 1.0))
    c_prob = jnp.where(in_max, c_prob, 0.0)
    c_win = try_catch & in_max & _decide(c_prob, commands.catch_outcome, u_catch, use_key)
    c_punch = try_catch & in_max & ~c_win
    catch_ban = jnp.where(try_catch, jnp.asarray(params.catch_ban_cycle).astype(jnp.int32), world.catch_ban)
    # punch: reflect the ball velocity's component along the catch direction
    cang = body + deg2rad(cdir)
    vloc = rotate(jnp.broadcast_to(bvel, (P, 2)), -cang)
    vref = rotate(jnp.stack([-vloc[:, 0], vloc[:, 1]], -1), cang)
    return c_win, jnp.sum(jnp.where(c_punch[:, None], vref - bvel[None, :], 0.0), 0), catch_ban


def accelerate(ovel, oacc, amax, vmax, params: PhysicsParams, u, use_key: bool, P: int):
    """Accelerations of every object (spec 4): acceleration clamp, speed clamp, movement noise and
    wind. Objects: index 0 the ball, then the players."""
    dt = ovel.dtype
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
    return ovel + jnp.where(wind_on, wind, 0.0)


def move(opos, ovel, radius, enabled, goal_width):
    """Position update of every enabled object with the goal-post bounce (spec 8.2):
    ``(positions, velocities, post hits)``."""
    end, ovel_b, post_hit = post_bounce(opos, ovel, radius, goal_width)
    opos = jnp.where(enabled[:, None], end, opos)
    ovel = jnp.where(enabled[:, None], ovel_b, ovel)
    return opos, ovel, post_hit & enabled


def decay(ovel, enabled, rates):
    """Velocity decay of every enabled object (spec 4)."""
    return jnp.where(enabled[:, None], ovel * rates[:, None], ovel)


def _finish(world: World, params: PhysicsParams, opos, ovel, post_hit, marked, body, stamina, tackle_cycles, catch_ban, kicked, tackled, caught):
    """Write the moved objects back, count the countdowns down and update stamina."""
    en = world.enabled
    tackle_cycles = jnp.maximum(tackle_cycles - 1, 0)
    foul_cycles = jnp.maximum(world.foul_charge_cycles - 1, 0)
    out = world.replace(
        ball_pos=opos[0],
        ball_vel=ovel[0],
        ball_coll_post=post_hit[0],
        pos=opos[1:],
        vel=ovel[1:],
        body=body,
        stamina=stamina,
        tackle_cycles=jnp.where(en, tackle_cycles, world.tackle_cycles),
        foul_charge_cycles=jnp.where(en, foul_cycles, world.foul_charge_cycles),
        catch_ban=catch_ban,
        coll_ball=marked[0, 1:],
        coll_player=jnp.any(marked[1:, 1:], 1),
        coll_post=post_hit[1:],
        kicked=kicked,
        tackled=tackled,
        caught=caught,
        cycle=world.cycle + 1,
    )
    out = update_stamina(out, params)
    return out.replace(catch_ban=jnp.where(en, jnp.maximum(out.catch_ban - 1, 0), out.catch_ban))


def sanitise_commands(commands: Commands):
    """``(commands, invalid)``: a command the server would refuse (a kind outside NONE..CATCH, a
    non-finite power or angle) replaced by no command for that player and flagged in ``invalid``
    (bool, the shape of ``commands.kind``). Valid commands pass through unchanged."""
    invalid = (commands.kind < NONE) | (commands.kind > CATCH) | ~jnp.isfinite(commands.power) | ~jnp.isfinite(commands.angle)
    return (
        commands.replace(
            kind=jnp.where(invalid, NONE, commands.kind).astype(commands.kind.dtype),
            power=jnp.where(invalid, 0.0, commands.power).astype(commands.power.dtype),
            angle=jnp.where(invalid, 0.0, commands.angle).astype(commands.angle.dtype),
        ),
        invalid,
    )


def step(
    world: World,
    commands: Commands,
    params: PhysicsParams,
    key=None,
    *,
    uniforms=None,
    collision_iters: int = 10,
    differentiable: bool = False,
    sanitise: bool = True,
) -> World:
    """Advance ``world`` by one simulator cycle (spec section 3) and return the new world.

    ``commands`` holds one body command per player (see :class:`Commands`). ``key=None`` gives a
    deterministic step; with a ``jax.random`` key the noise model and the random tackle/catch draws
    apply. ``collision_iters`` (static) is the cap of the collision loop (10 in rcssserver).

    ``uniforms`` (optional, ``(P + 1, N_DRAWS)`` in [0, 1)) replaces the key: the step then uses
    these numbers for every random draw (the noise model applies as with a key), so a caller can
    supply a cheaper generator (``jaxsoccer.sim.fastrng``).

    ``differentiable`` (static) selects how the collision loops run: ``False`` (default) stops them
    early as the server does (fast; forward-mode autodiff works), ``True`` runs them a fixed
    ``collision_iters`` times, which gives the same result and supports ``jax.grad`` (reverse mode).

    ``sanitise`` (static, default on): a malformed command (see :func:`sanitise_commands`, which
    also returns the flags) is no command, so no NaN reaches the world; ``False`` skips the check
    for callers whose commands are valid by construction.
    """
    P = world.num_players
    if commands.kind.shape != (P,):
        raise ValueError(f"commands.kind has shape {commands.kind.shape}; expected ({P},) for a world with {P} players")
    if sanitise:
        commands, _ = sanitise_commands(commands)
    dt = world.pos.dtype
    u, use_key = _uniforms(world, key, uniforms)
    up = u[1:]
    pp = lambda x: per_player(x, P, dt)
    en = world.enabled
    u_sep = u[:, 9] if use_key else None

    # 1. body commands (frozen players: tackling or charged with a foul, do nothing)
    frozen = (world.tackle_cycles > 0) | (world.foul_charge_cycles > 0)
    kind = jnp.where(en & ~frozen, commands.kind, NONE)
    rel = _relative(world, params, pp)
    acc, stamina, slow = dash(world, commands, params, kind == DASH, pp)
    new_body = turn(world, commands, params, kind == TURN, up[:, 2], use_key, pp)
    kicked, can_kick, ball_acc = kick(world, commands, params, kind == KICK, rel, up, use_key, pp)
    tackled, t_acc, tackle_cycles = tackle(world, commands, params, kind == TACKLE, can_kick, rel, up, use_key, pp)
    ball_acc = ball_acc + t_acc
    caught, punch_acc, catch_ban = catch(world, commands, params, kind == CATCH, rel, up[:, 8], use_key, pp)
    ball_acc = ball_acc + punch_acc
    # a successful catch: the goalie jumps to touch the ball, faces it, stops
    jump = safe_unit(rel.r) * (rel.dist - params.ball_size - rel.psize)[:, None]
    pos = jnp.where(caught[:, None], world.pos + jump, world.pos)
    new_body = jnp.where(caught, rel.rdir, new_body)
    vel = jnp.where(caught[:, None], 0.0, world.vel)

    # objects: index 0 ball, 1.. players
    N = P + 1
    radius = jnp.concatenate([jnp.asarray(params.ball_size, dt)[None], rel.psize])
    obj_en = jnp.concatenate([jnp.ones((1,), bool), en])
    opos = jnp.concatenate([world.ball_pos[None, :], pos], 0)
    ovel = jnp.concatenate([world.ball_vel[None, :], vel], 0)

    # 2. the collision check right after a successful catch (spec 7.3, recommended rule)
    coll_force = caught & (commands.catch_collision != 0)
    force = jnp.zeros((N, N), bool).at[0, 1:].set(coll_force).at[1:, 0].set(coll_force)
    opos, ovel, cmarked = resolve_collisions(
        opos, ovel, radius, obj_en, collision_iters, force=force, u_sep=u_sep, early_exit=not differentiable, active=jnp.any(caught)
    )

    # 3-5. accelerations, move, decay
    oacc = jnp.concatenate([ball_acc[None, :], acc], 0)
    slow_o = jnp.concatenate([jnp.ones((1,), dt), slow])
    amax = jnp.concatenate([jnp.asarray(params.ball_accel_max, dt)[None], pp(params.player_accel_max)]) * slow_o
    vmax = jnp.concatenate([jnp.asarray(params.ball_speed_max, dt)[None], pp(params.player_speed_max)]) * slow_o
    ovel = accelerate(ovel, oacc, amax, vmax, params, u, use_key, P)
    opos, ovel, post_hit = move(opos, ovel, radius, obj_en, jnp.asarray(params.goal_width, dt))
    ovel = decay(ovel, obj_en, jnp.concatenate([jnp.asarray(params.ball_decay, dt)[None], pp(params.player_decay)]))

    # 6. collisions
    opos, ovel, marked = resolve_collisions(opos, ovel, radius, obj_en, collision_iters, u_sep=u_sep, early_exit=not differentiable)

    # 7. counters and stamina
    return _finish(world, params, opos, ovel, post_hit, marked | cmarked, new_body, stamina, tackle_cycles, catch_ban, kicked, tackled, caught)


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
    "kickable_area",
    "per_player",
    "tackle_fail_prob",
    "resolve_collisions",
    "post_bounce",
    "update_stamina",
    "dash",
    "turn",
    "kick",
    "tackle",
    "catch",
    "accelerate",
    "move",
    "decay",
    "state_flags",
]
