"""The greedy evaluation rollout of the training loop's policies (:meth:`Trainer.evaluate`,
:meth:`Trainer.evaluate_batched`): every env counted for its first episode only."""

from __future__ import annotations

import jax
import jax.numpy as jnp

from jaxsoccer.algos import common


def greedy_rollout(trainer, policy, keys, env_params, num_envs: int, max_steps: int, epsilon: float):
    """The evaluation of ``G`` policies (leaves ``(G, ...)``, keys ``(G, 2)``), ``num_envs`` envs
    each; outputs ``(G, num_envs, ...)``. Only the actions are vmapped over ``G``; resets and
    steps run over the flat ``G * num_envs`` envs."""
    env_params = trainer.env_params if env_params is None else env_params
    G, N, A = keys.shape[0], num_envs, trainer.num_agents
    split = jax.vmap(jax.random.split)  # (G, 2) -> (G, 2, 2): each policy's key stream as alone
    ks = split(keys)
    k0, key = ks[:, 0], ks[:, 1]
    flat = lambda x: x.reshape((G * N,) + x.shape[2:])
    unflat = lambda x: x.reshape((G, N) + x.shape[1:])
    env_keys = lambda k: flat(jax.vmap(lambda kk: jax.random.split(kk, N))(k))
    obs, env_state = jax.vmap(trainer.env.reset, in_axes=(0, None))(env_keys(k0), env_params)
    mask = trainer._initial_mask(env_state, env_params, G * N)
    zA = jnp.zeros((G, N, A), jnp.int32)
    carry = dict(
        env_state=env_state,  # flat (G * N, ...)
        stack=unflat(common.stack_reset(obs.astype(trainer.obs_dtype), trainer.k)),
        mask=unflat(mask),
        key=key,
        step=jnp.int32(0),
        finished=jnp.zeros((G, N), bool),
        status=jnp.zeros((G, N), jnp.int32),
        untouched=jnp.zeros((G, N), bool),
        ret=jnp.zeros((G, N, A), jnp.float32),
        out_ret=jnp.zeros((G, N), jnp.float32),
        length=jnp.zeros((G, N), jnp.int32),
        goals=zA,
        passes=zA,
        assists=zA,
    )

    def body(c):
        ks = split(c["key"])
        key, sub = ks[:, 0], ks[:, 1]
        if epsilon > 0:
            ks2 = split(sub)
            sub, k_eps = ks2[:, 0], ks2[:, 1]
            action = jax.vmap(lambda p, st, m, k: trainer.learner.epsilon_greedy(p, st, m, k, epsilon))(policy, c["stack"], c["mask"], k_eps)
        else:
            action = jax.vmap(trainer.learner.greedy)(policy, c["stack"], c["mask"])
        obs, st, r, term, trunc, info = trainer._vstep(env_keys(sub), c["env_state"], jax.tree_util.tree_map(flat, action), env_params)
        obs = obs.astype(trainer.obs_dtype)  # flat (G * N, A, ...) for the frame stacks
        r, term, trunc, info = jax.tree_util.tree_map(unflat, (r, term, trunc, info))
        done = term | trunc
        new = done & ~c["finished"]
        stats = common.info_get(info, "episode_stats", {})
        ret = c["ret"] + r.astype(jnp.float32)
        shape = (G * N, 1, 1) + (1,) * len(trainer.obs_shape)
        stack = jnp.where(flat(done).reshape(shape), common.stack_reset(obs, trainer.k), common.stack_push(flat(c["stack"]), obs))
        nc = dict(c)
        nc.update(
            env_state=st,
            key=key,
            step=c["step"] + 1,
            stack=unflat(stack),
            mask=info["action_mask"] if trainer.has_mask else c["mask"],
            finished=c["finished"] | done,
            status=jnp.where(new, info["status"].astype(jnp.int32), c["status"]),
            untouched=jnp.where(new, common.info_get(info, "untouched_limit", jnp.zeros((G, N), bool)), c["untouched"]),
            out_ret=jnp.where(new, jnp.mean(ret, axis=-1), c["out_ret"]),
            ret=ret,
            length=jnp.where(new, common.info_get(stats, "length", c["step"] + 1).astype(jnp.int32), c["length"]),
        )
        for name in ("goals", "passes", "assists"):
            nc[name] = jnp.where(new[..., None], common.info_get(stats, name, zA).astype(jnp.int32), c[name])
        return nc

    cond = lambda c: (~jnp.all(c["finished"])) & (c["step"] < max_steps)
    return _output(jax.lax.while_loop(cond, body, carry))


def _output(c):
    return {
        "finished": c["finished"],
        "status": c["status"],
        "untouched": c["untouched"],
        "return": c["out_ret"],
        "length": c["length"],
        "goals": c["goals"],
        "passes": c["passes"],
        "assists": c["assists"],
    }
