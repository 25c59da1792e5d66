"""A short physics demo: a player dashes to a resting ball and kicks it, printed cycle by cycle,
then the throughput of the same physics on a batch of worlds.

    python -m jaxsoccer.demo [--worlds 4096] [--cycles 200]
"""

from __future__ import annotations

import argparse
import time

import jax
import jax.numpy as jnp

from jaxsoccer import physics as ph
from jaxsoccer.util import compile_cache


def main(argv=None):
    ap = argparse.ArgumentParser(allow_abbrev=False, prog="python -m jaxsoccer.demo")
    ap.add_argument("--worlds", type=int, default=4096, help="batch size for the throughput figure (>= 1)")
    ap.add_argument("--cycles", type=int, default=200, help="cycles per throughput run (>= 1)")
    a = ap.parse_args(argv)
    compile_cache.enable()  # JAX's persistent compilation cache (JAXSOCCER_COMPILATION_CACHE=0: off)
    if a.worlds < 1 or a.cycles < 1:
        ap.error(f"--worlds and --cycles must be >= 1 (got {a.worlds}, {a.cycles})")
    p = ph.PhysicsParams().deterministic()
    w = ph.place(ph.new_world(1), jnp.array([[40.0, 5.0]]), ball_pos=jnp.array([43.0, 5.0]))
    step = jax.jit(lambda w, c: ph.step(w, c, p))
    print("cycle  command        player (x, y)        ball (x, y)          ball speed")
    for t in range(14):
        near = float(jnp.linalg.norm(w.ball_pos - w.pos[0])) <= 1.085
        c = ph.Commands.make([ph.KICK], 100.0, -5.0) if near else ph.Commands.make([ph.DASH], 100.0, 0.0)
        name = "kick 100 -5" if near else "dash 100"
        w = step(w, c)
        print(
            f"{t + 1:5d}  {name:13s}  ({float(w.pos[0, 0]):7.3f}, {float(w.pos[0, 1]):6.3f})   ({float(w.ball_pos[0]):7.3f}, {float(w.ball_pos[1]):6.3f})   {float(jnp.linalg.norm(w.ball_vel)):.3f}"
        )
    # throughput: a batch of 1 ball + 4 players with random dash/turn/kick commands and full noise
    B, T, P = a.worlds, a.cycles, 4
    params = ph.PhysicsParams()

    def run(key):
        ws = jax.vmap(lambda k: ph.place(ph.new_world(P), jax.random.uniform(k, (P, 2)) * 40.0, ball_pos=jnp.array([20.0, 10.0])))(jax.random.split(key, B))

        def body(c, _):
            ws, key = c
            key, ku, kn = jax.random.split(key, 3)
            u = jax.random.uniform(ku, (B, P, 3))
            kind = jnp.where(u[..., 0] < 0.6, ph.DASH, jnp.where(u[..., 0] < 0.8, ph.TURN, ph.KICK))
            cm = ph.Commands.make(kind, 100.0 * u[..., 1], 360.0 * u[..., 2] - 180.0)
            ws = jax.vmap(lambda w, c, k: ph.step(w, c, params, k))(ws, cm, jax.random.split(kn, B))
            return (ws, key), None

        (ws, _), _ = jax.lax.scan(body, (ws, key), None, length=T)
        return ws.ball_pos.sum()

    f = jax.jit(run)
    t0 = time.perf_counter()
    f = f.lower(jax.random.PRNGKey(0)).compile()
    tc = time.perf_counter() - t0
    jax.block_until_ready(f(jax.random.PRNGKey(1)))
    t0 = time.perf_counter()
    jax.block_until_ready(f(jax.random.PRNGKey(2)))
    dt = time.perf_counter() - t0
    print(
        f"\nthroughput: {B * T / dt:,.0f} world-steps/s ({B} worlds x {T} cycles of 1 ball + {P} players with noise, "
        f"{dt:.2f} s; compile {tc:.1f} s; {jax.devices()[0].platform}, {jax.device_count()} device(s))"
    )


if __name__ == "__main__":
    main()
