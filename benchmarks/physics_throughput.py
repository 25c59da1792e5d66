"""Physics-only throughput: world-steps per second of ``physics.step`` in a jitted ``lax.scan``.

Worlds of 1 ball + 4 players and 1 ball + 10 players, batches 1 .. 16384, random commands drawn
inside the scan (one ``jax.random.uniform`` per step for the whole batch), deterministic physics
(no key) and the full noise model (a key per world per step). Compile time is reported apart.
Results: benchmarks/results/physics.json.

    python -m benchmarks.physics_throughput [--quick]
"""

from __future__ import annotations

import argparse

import jax
import jax.numpy as jnp

from benchmarks.common import machine_info, rate, time_compiled, write_json
from jaxsoccer import physics as ph


def make_run(B, T, P, noise):
    params = ph.PhysicsParams()

    def init(key):
        k1, k2 = jax.random.split(key)
        w = ph.new_world(P, side=jnp.where(jnp.arange(P) < P // 2, 1, -1))
        pos = jax.random.uniform(k1, (B, P, 2), minval=jnp.array([0.0, -30.0]), maxval=jnp.array([52.0, 30.0]))
        ball = jax.random.uniform(k2, (B, 2), minval=jnp.array([0.0, -30.0]), maxval=jnp.array([52.0, 30.0]))
        ws = jax.vmap(lambda p, b: ph.place(w, p, ball_pos=b))(pos, ball)
        return ws

    def commands(u):  # u: (B, P, 3) uniforms -> dash / turn / kick mix
        kind = jnp.where(u[..., 0] < 0.6, ph.DASH, jnp.where(u[..., 0] < 0.8, ph.TURN, ph.KICK))
        return ph.Commands.make(kind, 100.0 * u[..., 1], 360.0 * u[..., 2] - 180.0)

    def run(key):
        ws = init(key)

        def body(carry, _):
            ws, key = carry
            key, ku, kn = jax.random.split(key, 3)
            c = commands(jax.random.uniform(ku, (B, P, 3)))
            if noise:
                ws = jax.vmap(lambda w, c, k: ph.step(w, c, params, k))(ws, c, jax.random.split(kn, B))
            else:
                ws = jax.vmap(lambda w, c: ph.step(w, c, params))(ws, c)
            return (ws, key), None

        (ws, _), _ = jax.lax.scan(body, (ws, key), None, length=T)
        return jnp.sum(ws.ball_pos) + jnp.sum(ws.pos)

    return jax.jit(run)


def main(argv=None):
    ap = argparse.ArgumentParser(allow_abbrev=False)
    ap.add_argument("--quick", action="store_true", help="one batch size, fewer steps, noise on only")
    ap.add_argument("--steps", type=int, default=1000)
    a = ap.parse_args(argv)
    batches = [1024] if a.quick else [1, 64, 1024, 4096, 16384]
    rows = []
    for P in (4, 10):
        for noise in (True,) if a.quick else (False, True):  # quick: the env's setting (noise on)
            for B in batches:
                T = a.steps if not a.quick else 200
                budget = 1_000_000 if P <= 4 else 300_000  # world-steps per timed run: 1-5 s here
                if B * T > budget:
                    T = max(20, budget // B)
                t = time_compiled(make_run(B, T, P, noise), jax.random.PRNGKey(0))
                r = rate(B * T, t)
                row = dict(players=P, noise=noise, batch=B, steps=T, world_steps_per_s=r, compile_s=t["compile_s"], run_s=t["median_s"])
                rows.append(row)
                print(
                    f"players={P:2d} noise={int(noise)} B={B:6d} T={T:5d}  {r['median']:12,.0f} world-steps/s  (min {r['min']:,.0f}, max {r['max']:,.0f}; compile {t['compile_s']:.1f} s)",
                    flush=True,
                )
    path = write_json("physics_quick.json" if a.quick else "physics.json", {"benchmark": "physics_throughput", "machine": machine_info(), "results": rows})
    print("wrote", path)


if __name__ == "__main__":
    main()
