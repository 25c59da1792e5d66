"""Where a training iteration's time goes: each stage of the compiled loop's iteration timed on
its own at a config's shapes (one seed, one device), next to the whole fused iteration.

An off-policy iteration (DQN family, DDPG) is ``train_every`` vectorised env steps, each of them
*act* (the learner's exploring action for ``num_envs`` envs), *env* (``env.step`` vmapped over the
envs) and *replay add*, then ``gradient_steps`` updates, each *replay sample* (a batch drawn from a
full replay) and *update* (loss, gradient, Adam; the target network's Polyak step or hard copy and
the policy average are part of the learner's update, and *target* times the Polyak step alone).
*rest* is the whole iteration minus the stages: frame stacks, episode statistics and the metric
accumulators, key splitting, and what fusing saves. A PQN iteration is ``rollout_steps`` env steps
(act, env) and the learner's update on the rollout (lambda-returns, epochs x minibatches).

Every stage runs ``--reps`` times inside one compiled ``fori_loop`` whose carry feeds its output back
in (so nothing is hoisted out of the loop), from mid-game states; the table gives us per iteration
and per env step. Results: benchmarks/results/profile_train.json (``--out`` for another name).

    python -m benchmarks.profile_train [--config configs/dqn_1v0.yaml] [--set KEY=VALUE ...]
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

import jax
import jax.numpy as jnp

import jaxsoccer  # noqa: F401  (one CPU device per core)
from benchmarks.common import machine_info, write_json
from jaxsoccer.algos import buffer as B
from jaxsoccer.algos import common
from jaxsoccer.algos.config import load_config
from jaxsoccer.algos.loop import make_train

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _time(fn, carry, reps, runs=3):
    """Compile ``fn(carry) -> carry`` looped ``reps`` times; median seconds per repetition."""
    # the carry is donated and each call's output is the next call's input, as in the training
    # loop (whose chunk donates its runner): no copy of the replay per call
    looped = jax.jit(lambda c: jax.lax.fori_loop(0, reps, lambda i, x: fn(x), c), donate_argnums=0)
    carry = jax.tree_util.tree_map(jnp.copy, carry)
    t0 = time.perf_counter()
    compiled = looped.lower(carry).compile()
    compile_s = time.perf_counter() - t0
    carry = jax.block_until_ready(compiled(carry))
    times = []
    for _ in range(runs):
        t0 = time.perf_counter()
        carry = jax.block_until_ready(compiled(carry))
        times.append(time.perf_counter() - t0)
    return statistics.median(times) / reps, compile_s


def _warm_runner(trainer, hp, iters):
    """A runner after ``iters`` iterations with ``learning_starts`` = 0 semantics: mid-game envs and
    (off-policy) a replay with rows in it; its replay is then marked full so sampling spans it."""
    runner = jax.jit(trainer.init)(jax.random.PRNGKey(0), hp, trainer.env_params)
    it = jax.jit(lambda r: trainer._iteration(hp, trainer.env_params, (r, trainer._zero_acc()), None)[0][0])
    for _ in range(iters):
        runner = it(runner)
    if runner.buffer is not None:
        rows = B.capacity_rows(runner.buffer)
        runner = runner.replace(buffer=runner.buffer.replace(size=jnp.int32(rows)))
    return jax.block_until_ready(runner)


def profile(cfg, reps):
    trainer = make_train(cfg)
    a = cfg.algo
    hp = trainer.default_hparams()
    ep = trainer.env_params
    L = trainer.learner
    runner = _warm_runner(trainer, hp, 3)
    E = trainer.E
    on_policy = trainer.on_policy
    steps = a.pqn.rollout_steps if on_policy else a.train_every
    updates = 1 if on_policy else a.gradient_steps
    key = jax.random.PRNGKey(1)

    def act(c):
        k, s = c
        k, sub = jax.random.split(k)
        env_a, _, _, _ = L.act(runner.learner, hp, runner.stack, runner.mask, sub, runner.env_steps, runner.noise)
        return k, s + jnp.sum(env_a).astype(jnp.float32)

    env_a = L.act(runner.learner, hp, runner.stack, runner.mask, key, runner.env_steps, runner.noise)[0]

    def env(c):
        k, st = c
        k, sub = jax.random.split(k)
        out = trainer._vstep(jax.random.split(sub, E), st, env_a, ep)
        return k, out[1]

    rows = {}
    t_act, c_act = _time(act, (key, jnp.float32(0)), reps)
    t_env, c_env = _time(env, (key, runner.env_state), reps)
    rows["act"] = (t_act * steps, c_act)
    rows["env"] = (t_env * steps, c_env)
    if not on_policy:
        # one step's transitions, as the loop stores them
        _, _, row = trainer._env_step(runner, jax.random.split(key, E + 1), hp, ep, trainer._zero_acc())
        flat = jax.tree_util.tree_map(lambda x: x.reshape((x.shape[0] * x.shape[1],) + x.shape[2:]), row)

        def add(buf):
            return B.add(buf, flat)

        def sample(c):
            k, s = c
            k, sub = jax.random.split(k)
            b = B.sample(runner.buffer, sub, a.batch_size, trainer.k, a.n_step, hp.gamma)
            # every field of the batch feeds the carry, so none of the gathers is dead code
            leaves = jax.tree_util.tree_leaves(b)
            return k, s + sum(jnp.sum(x.astype(jnp.float32)) for x in leaves)

        batch = B.sample(runner.buffer, key, a.batch_size, trainer.k, a.n_step, hp.gamma)

        def update(ls):
            return L.update(ls, hp, batch)[0]

        params = L.policy_params(runner.learner)

        def target(tp):
            return common.polyak(tp, params, hp.tau)

        t_add, c_add = _time(add, runner.buffer, reps)
        t_smp, c_smp = _time(sample, (key, jnp.float32(0)), reps)
        t_upd, c_upd = _time(update, runner.learner, reps)
        t_tgt, c_tgt = _time(target, params, reps)
        rows["replay add"] = (t_add * steps, c_add)
        rows["replay sample"] = (t_smp * updates, c_smp)
        rows["update (incl. target)"] = (t_upd * updates, c_upd)
        rows["target (Polyak step alone)"] = (t_tgt * updates, c_tgt)
    else:
        stacks = jnp.broadcast_to(runner.stack, (steps,) + runner.stack.shape)
        _, _, row = trainer._env_step(runner, jax.random.split(key, E + 1), hp, ep, trainer._zero_acc())
        rep = lambda x: jnp.broadcast_to(x, (steps,) + x.shape)
        from jaxsoccer.algos.pqn import Rollout

        ro = Rollout(
            stack=stacks,
            action=rep(row.action),
            reward=rep(row.reward),
            next_obs=rep(row.next_obs),
            next_mask=rep(row.next_mask),
            terminated=rep(row.terminated),
            truncated=rep(row.truncated),
            untouched=rep(row.untouched),
        )

        def update(c):
            ls, k = c
            k, sub = jax.random.split(k)
            return L.update(ls, hp, ro, sub)[0], k

        t_upd, c_upd = _time(update, (runner.learner, key), max(1, reps // 8))
        rows["update (rollout)"] = (t_upd, c_upd)

    def whole(r):
        return trainer._iteration(hp, ep, (r, trainer._zero_acc()), None)[0][0]

    t_whole, c_whole = _time(whole, runner, max(1, reps // 4))
    parts = sum(v[0] for k, v in rows.items() if not k.startswith("target"))
    rows["rest (stacks, statistics, keys; minus fusion)"] = (t_whole - parts, None)
    per_iter_steps = steps * E
    out = []
    for name, (t, c) in rows.items():
        out.append(
            dict(
                stage=name,
                us_per_iteration=t * 1e6,
                us_per_env_step=t * 1e6 / per_iter_steps,
                share_of_iteration=t / t_whole,
                compile_s=c,
            )
        )
    return dict(
        algo=a.name,
        scenario=cfg.env.scenario,
        num_envs=E,
        env_steps_per_iteration=per_iter_steps,
        updates_per_iteration=updates,
        batch_size=None if on_policy else a.batch_size,
        whole_iteration_us=t_whole * 1e6,
        whole_iteration_compile_s=c_whole,
        env_steps_per_s=per_iter_steps / t_whole,
        stages=out,
    )


def print_table(res):
    print(
        f"{res['algo']} on {res['scenario']}: {res['num_envs']} envs, {res['env_steps_per_iteration']} env steps and "
        f"{res['updates_per_iteration']} update(s) per iteration; whole iteration {res['whole_iteration_us']:,.0f} us "
        f"({res['env_steps_per_s']:,.0f} env-steps/s)"
    )
    print("| stage | us / iteration | us / env step | share |")
    print("|---|---|---|---|")
    for s in res["stages"]:
        print(f"| {s['stage']} | {s['us_per_iteration']:,.0f} | {s['us_per_env_step']:.2f} | {100 * s['share_of_iteration']:.0f} % |")


def main(argv=None):
    ap = argparse.ArgumentParser(allow_abbrev=False, description=__doc__.split("\n\n")[0])
    ap.add_argument("--config", default=os.path.join(ROOT, "configs", "dqn_1v0.yaml"))
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="config override (repeatable)")
    ap.add_argument("--reps", type=int, default=64, help="repetitions of each stage per timed call (default 64)")
    ap.add_argument("--out", default="profile_train.json", help="results file name under benchmarks/results/")
    a = ap.parse_args(argv)
    if a.reps < 1:
        ap.error(f"--reps must be >= 1, got {a.reps}")
    cfg = load_config(a.config, list(a.set) + ["train.seeds=1", "algo.learning_starts=0"])
    res = profile(cfg, a.reps)
    res["config_file"] = os.path.relpath(a.config, ROOT)
    res["overrides"] = list(a.set)
    print_table(res)
    path = write_json(a.out, {"benchmark": "profile_train", "machine": machine_info(), "results": [res]})
    print("wrote", path)
    return res


if __name__ == "__main__":
    main()
