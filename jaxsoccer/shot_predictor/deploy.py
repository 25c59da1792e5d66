"""AttackNN (seed 003 section 4.1): the scripted agent2d attacker with its shots gated by a fitted
shot-success model, against the scripted goalie, next to the ungated attacker.

:func:`fit_gate` fits a model on a whole recorded dataset (the features standardised with its
statistics; the network early-stopped on a held-out tenth) and returns the gate's parameters;
:func:`register_gates` registers the two shot-gate hooks (``game.shot_gate``):
``shot_predictor.network`` and ``shot_predictor.logistic``. :func:`play` plays HFO's 1v1 with both
players scripted, each game's first trials (no length bias), and returns the outcome shares;
:func:`compare` adds the two-proportion test of the goal rates (the chi-square test of the 2 x 2
table without continuity correction, ``scipy.stats.chi2_contingency``: the two-sided z test).
"""

from __future__ import annotations

import math
import time
from typing import Dict, Optional

import jax
import jax.numpy as jnp
import numpy as np
from scipy import stats

from jaxsoccer import registry
from jaxsoccer.game import hooks
from jaxsoccer.game.state import CAPTURED_BY_DEFENSE, GOAL, IN_GAME, OUT_OF_BOUNDS, OUT_OF_TIME
from jaxsoccer.shot_predictor.models import fit_logistic, fit_net, net_prob
from jaxsoccer.shot_predictor.record import goalie_speed_params
from jaxsoccer.util.stats import wilson_interval

MODELS = ("network", "logistic")
OUTCOMES = {"goal": GOAL, "captured": CAPTURED_BY_DEFENSE, "out_of_bounds": OUT_OF_BOUNDS, "out_of_time": OUT_OF_TIME}


def _network_gate(gp, f):
    return net_prob(gp["net"], ((f - gp["mu"]) / gp["sd"])[None])[0]


def _logistic_gate(gp, f):
    return jax.nn.sigmoid(((f - gp["mu"]) / gp["sd"]) @ gp["coef"] + gp["intercept"])


GATES = {"network": _network_gate, "logistic": _logistic_gate}


def register_gates():
    """Register the ``shot_predictor.network`` / ``.logistic`` shot-gate hooks; returns their names."""
    return {m: hooks.register_shot_gate(f"shot_predictor.{m}", fn, overwrite=True) for m, fn in GATES.items()}


def fit_gate(model: str, x, y, seed: int = 0, epochs: int = 30, batch: int = 256, lr: float = 0.003, C: float = 1.0):
    """The gate parameters of ``model`` fitted on every row of (``x``, ``y``)."""
    if model not in MODELS:
        raise ValueError(f"model = {model!r}; allowed: {', '.join(MODELS)}")
    x = jnp.asarray(x, jnp.float32)
    y = jnp.asarray(y, jnp.float32)
    mu, sd = x.mean(0), x.std(0)
    sd = jnp.where(sd > 1e-8, sd, 1.0)
    xs = (x - mu) / sd
    if model == "logistic":
        lr_m = fit_logistic(xs, y, jnp.ones(x.shape[0], bool), C)
        return {"mu": mu, "sd": sd, "coef": lr_m.coef, "intercept": lr_m.intercept}
    val = np.random.default_rng(seed).random(x.shape[0]) < 0.1
    variables, _, _ = jax.jit(lambda k: fit_net(k, xs, y, jnp.asarray(~val), jnp.asarray(val), epochs, batch, lr, int((~val).sum())))(jax.random.PRNGKey(seed))
    return {"mu": mu, "sd": sd, "net": variables}


def play(trials: int, goalie_speed: float = 1.0, gate: Optional[str] = None, gate_params=None, num_envs: int = 500, chunk: int = 200, seed: int = 0) -> Dict:
    """Outcome shares (percent) of the scripted 1v1 over ``trials`` trials: each of ``num_envs``
    games' first ceil(trials / num_envs) trials."""
    extra = {} if gate is None else {"shot_gate": gate}
    env, params = registry.make(
        "1v1", offense_agents=0, offense_npcs=1, defense_agents=0, defense_npcs=1, offense_team="agent2d", defense_team="agent2d", **extra
    )
    params = goalie_speed_params(params, env.layout, goalie_speed)
    if gate is not None:
        params = params.replace(shot_gate_params=gate_params)
    none = jnp.zeros((0,), jnp.int32)
    num_envs = max(1, min(int(num_envs), int(trials)))  # never more games than trials asked for
    per = int(math.ceil(trials / num_envs))

    def one(st, key):
        _, st, _, term, trunc, info = env.step(key, st, none, params)
        return st, jnp.where(term | trunc, info["status"], IN_GAME)

    init = jax.jit(lambda k: jax.vmap(lambda kk: env.reset(kk, params)[1])(jax.random.split(k, num_envs)))
    run = jax.jit(lambda st, k: jax.lax.scan(lambda s, kk: jax.vmap(one)(s, jax.random.split(kk, num_envs)), st, jax.random.split(k, chunk)))
    key = jax.random.PRNGKey(seed)
    k0, key = jax.random.split(key)
    st = init(k0)
    outs = [[] for _ in range(num_envs)]
    t0 = time.perf_counter()
    while min(len(o) for o in outs) < per:
        key, kc = jax.random.split(key)
        st, status = run(st, kc)
        status = np.asarray(status)
        for t, b in sorted(zip(*np.nonzero(status != IN_GAME)), key=lambda z: (z[1], z[0])):
            if len(outs[b]) < per:
                outs[b].append(int(status[t, b]))
    flat = np.asarray([s for o in outs for s in o])
    res = {"trials": int(len(flat)), "wall_s": round(time.perf_counter() - t0, 1)}
    for name, code in OUTCOMES.items():
        res[name] = 100.0 * float(np.mean(flat == code))
    k = int(np.sum(flat == GOAL))
    lo, hi = wilson_interval(k, len(flat))
    res["goals"] = k
    res["goal_ci95"] = [100.0 * lo, 100.0 * hi]
    return res


def compare(base: Dict, gated: Dict) -> Dict:
    """The two-proportion test (two-sided) of the goal rates of two :func:`play` results."""
    table = [[base["goals"], base["trials"] - base["goals"]], [gated["goals"], gated["trials"] - gated["goals"]]]
    chi2, p, _, _ = stats.chi2_contingency(table, correction=False)
    return {"difference": gated["goal"] - base["goal"], "chi2": float(chi2), "p": float(p)}
