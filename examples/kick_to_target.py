"""Gradient descent through the physics: the kick that puts the ball on a target point.

    python examples/kick_to_target.py                       # target 10 m ahead, 4 m to the side
    python examples/kick_to_target.py --target 25 -6 --ball-rel 0.4 0.3 --cycles 10

One player stands still, facing +x, with the ball at a known position relative to it (inside the
kickable area). In cycle 0 it kicks with power ``p`` and direction ``d`` (degrees, relative to
the body); the ball then rolls freely. ``jax.grad`` of the squared miss distance after
``--cycles`` cycles, taken through ``physics.rollout(..., differentiable=True)`` (noise off), drives
plain gradient descent on ``(p, d)``.

The analytic answer comes from the kick formula of :func:`jaxsoccer.physics.step` (rcssserver's):

    v0 = p * kick_power_rate * (1 - 0.25 * dir_diff / pi - 0.25 * dist_ball / kickable_margin)

with ``dir_diff`` the angle between the body and the ball's direction from the player and
``dist_ball`` the gap between player and ball (centre distance - player_size - ball_size). The
kick sets the ball's velocity to ``v0`` (ball at rest, below ball_accel_max / ball_speed_max);
each cycle the ball moves by its velocity, which then decays by ``ball_decay``, so after n cycles

    distance = v0 * (1 + decay + ... + decay^(n-1)) = v0 * (1 - decay^n) / (1 - decay).

Hence ``d = atan2(target - ball) - body`` and ``p = distance / (S_n * kick_power_rate * factor)``.
"""

from __future__ import annotations

import argparse
import math
from typing import Dict, List, Optional

import jax
import jax.numpy as jnp

from jaxsoccer import physics as ph

PLAYER = (10.0, 0.0)  # far from the goal posts and the lines


def analytic(target, ball_rel, cycles: int, params: ph.PhysicsParams, body: float = 0.0) -> Dict[str, float]:
    """The exact kick (power, direction in degrees) from the closed form (see the module docstring)."""
    bx, by = PLAYER[0] + ball_rel[0], PLAYER[1] + ball_rel[1]
    dx, dy = target[0] - bx, target[1] - by
    dist = math.hypot(dx, dy)
    r = math.hypot(*ball_rel)
    dir_diff = abs(math.remainder(math.atan2(ball_rel[1], ball_rel[0]) - body, 2 * math.pi))
    dist_ball = r - float(params.player_size) - float(params.ball_size)
    factor = 1.0 - 0.25 * dir_diff / math.pi - 0.25 * dist_ball / float(params.kickable_margin)
    decay = float(params.ball_decay)
    series = (1.0 - decay**cycles) / (1.0 - decay)
    v0 = dist / series
    return {
        "power": v0 / (float(params.kick_power_rate) * factor),
        "direction": math.degrees(math.atan2(dy, dx) - body),
        "factor": factor,
        "v0": v0,
        "series": series,
    }


def make_loss(target, ball_rel, cycles: int, params: ph.PhysicsParams):
    """``loss(power, direction) -> (squared miss distance, final ball position)``."""
    world = ph.new_world(1, params=params)
    world = ph.place(world, jnp.asarray([PLAYER]), ball_pos=jnp.asarray([PLAYER[0] + ball_rel[0], PLAYER[1] + ball_rel[1]]), body=jnp.zeros((1,)))
    target = jnp.asarray(target, world.pos.dtype)
    first = (jnp.arange(cycles) == 0)[:, None]  # (T, 1): kick in cycle 0, then no command

    def loss(power, direction):
        cmd = ph.Commands.make(jnp.where(first, ph.KICK, ph.NONE), jnp.where(first, power, 0.0), jnp.where(first, direction, 0.0))
        final, _ = ph.rollout(world, cmd, params, None, differentiable=True)  # key=None: no noise
        err = final.ball_pos - target
        return jnp.sum(err**2), final.ball_pos

    return loss


def optimise(target, ball_rel, cycles: int = 10, steps: int = 60, lr: float = 15.0, init=(50.0, 0.0), params: Optional[ph.PhysicsParams] = None):
    """Gradient descent on (power, direction); returns (power, direction, miss distance, loss history)."""
    params = ph.PhysicsParams() if params is None else params
    loss = make_loss(target, ball_rel, cycles, params)
    grad = jax.value_and_grad(lambda x: loss(x[0], x[1])[0])

    @jax.jit
    def run(x0):
        def body(x, _):
            v, g = grad(x)
            return x - lr * g, v

        return jax.lax.scan(body, x0, None, length=steps)

    x, history = run(jnp.asarray(init, jnp.float32))
    miss = float(jnp.sqrt(loss(x[0], x[1])[0]))
    return float(x[0]), float(x[1]), miss, history


def main(argv: Optional[List[str]] = None) -> Dict[str, float]:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--target", type=float, nargs=2, default=(20.5, 4.0), metavar=("X", "Y"), help="target point (m)")
    ap.add_argument(
        "--ball-rel",
        type=float,
        nargs=2,
        default=(0.4, 0.3),
        metavar=("DX", "DY"),
        help="ball position relative to the player (m), inside the 1.085 m kickable area",
    )
    ap.add_argument("--cycles", type=int, default=10)
    ap.add_argument("--steps", type=int, default=60, help="gradient-descent steps")
    ap.add_argument("--lr", type=float, default=15.0)
    args = ap.parse_args(argv)
    params = ph.PhysicsParams()
    if math.hypot(*args.ball_rel) > float(params.kickable_area):
        ap.error(f"--ball-rel {args.ball_rel} is outside the kickable area ({float(params.kickable_area):.3f} m)")
    exact = analytic(args.target, args.ball_rel, args.cycles, params)
    if exact["power"] > float(params.maxpower):
        ap.error(f"the target needs power {exact['power']:.1f} > maxpower {float(params.maxpower):g}; bring it closer")
    power, direction, miss, hist = optimise(args.target, args.ball_rel, args.cycles, args.steps, args.lr)
    print(
        f"ball at {PLAYER[0] + args.ball_rel[0]:.2f}, {PLAYER[1] + args.ball_rel[1]:.2f}; target {args.target[0]:g}, "
        f"{args.target[1]:g}; {args.cycles} cycles; kick factor {exact['factor']:.5f}, "
        f"series (1 - {float(params.ball_decay):g}^{args.cycles}) / (1 - {float(params.ball_decay):g}) = {exact['series']:.5f}"
    )
    print(
        f"gradient descent ({args.steps} steps, loss {float(hist[0]):.3g} -> {float(hist[-1]):.3g} m^2): "
        f"power {power:.4f}, direction {direction:.4f} deg, miss {miss * 1000:.4f} mm"
    )
    print(f"analytic:                                           power {exact['power']:.4f}, direction {exact['direction']:.4f} deg")
    err_p, err_d = power - exact["power"], direction - exact["direction"]
    print(f"error: power {err_p:+.2e} ({abs(err_p) / exact['power']:.2e} relative), direction {err_d:+.2e} deg")
    return {
        "power": power,
        "direction": direction,
        "miss": miss,
        "analytic_power": exact["power"],
        "analytic_direction": exact["direction"],
        "power_error": err_p,
        "direction_error": err_d,
    }


if __name__ == "__main__":
    main()
