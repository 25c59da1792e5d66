"""The shot-success models (seed 003 section 4.1), each fitted on a masked subset of one data array
so that many folds train at once under ``jax.vmap`` (static shapes: a fold is a mask, not a slice).

* :func:`fit_logistic`: L2-regularised logistic regression, the objective of scikit-learn's
  ``LogisticRegression(C=C)`` (C x the summed log-loss + 0.5 |w|^2, the intercept not penalised),
  solved by Newton's method (the problem is small and strictly convex, so a fixed number of Newton
  steps reaches the optimum to float precision).
* :class:`ShotNet` / :func:`fit_net`: the seed's network, BatchNorm -> Dense 6 ReLU -> BatchNorm ->
  Dense 3 swish -> Dense 1 sigmoid, trained with mini-batch Adam on the binary cross-entropy over
  the fold's training rows; early stopping on a held-out part of the training rows: the
  parameters after the epoch with the lowest held-out loss are kept.
"""

from __future__ import annotations

from typing import NamedTuple

import flax.linen as nn
import jax
import jax.numpy as jnp
import optax


def standardise(x, mask):
    """(x - mean) / std with the statistics of the rows where ``mask`` holds."""
    w = mask.astype(x.dtype)[:, None]
    n = jnp.maximum(w.sum(), 1.0)
    mu = (x * w).sum(0) / n
    sd = jnp.sqrt(((x - mu) ** 2 * w).sum(0) / n)
    return (x - mu) / jnp.where(sd > 1e-8, sd, 1.0)


class Logistic(NamedTuple):
    coef: jax.Array  # (F,)
    intercept: jax.Array  # ()

    def prob(self, x):
        return jax.nn.sigmoid(x @ self.coef + self.intercept)


def fit_logistic(x, y, mask, C: float = 1.0, iters: int = 30) -> Logistic:
    """Logistic regression on the rows where ``mask`` holds (see the module docstring)."""
    F = x.shape[1]
    xa = jnp.concatenate([x, jnp.ones((x.shape[0], 1), x.dtype)], 1)
    m = mask.astype(x.dtype)
    y = y.astype(x.dtype)
    reg = jnp.concatenate([jnp.ones((F,), x.dtype), jnp.zeros((1,), x.dtype)])

    def newton(theta, _):
        p = jax.nn.sigmoid(xa @ theta)
        g = C * xa.T @ (m * (p - y)) + reg * theta
        h = C * (xa * (m * p * (1.0 - p))[:, None]).T @ xa + jnp.diag(reg)
        return theta - jnp.linalg.solve(h, g), None

    theta, _ = jax.lax.scan(newton, jnp.zeros((F + 1,), x.dtype), None, length=iters)
    return Logistic(theta[:F], theta[F])


class ShotNet(nn.Module):
    """Seed 003's shot-success network (logits out; the sigmoid is in the loss / :func:`net_prob`)."""

    @nn.compact
    def __call__(self, x, train: bool):
        x = nn.BatchNorm(use_running_average=not train, momentum=0.9)(x)
        x = nn.relu(nn.Dense(6)(x))
        x = nn.BatchNorm(use_running_average=not train, momentum=0.9)(x)
        x = nn.swish(nn.Dense(3)(x))
        return nn.Dense(1)(x)[:, 0]


def _bce(logits, y, w):
    loss = optax.sigmoid_binary_cross_entropy(logits, y.astype(logits.dtype))
    return (loss * w).sum() / jnp.maximum(w.sum(), 1.0)


def fit_net(key, x, y, train_mask, val_mask, epochs: int = 30, batch: int = 256, lr: float = 0.003, n_train: int = None):
    """(variables, best held-out loss, its epoch): :class:`ShotNet` fitted with mini-batch Adam on
    ``train_mask``'s rows (``epochs`` passes, each over ``n_train`` rows in a fresh order: a static
    count, at most the fold's training rows; default all of them), the variables after the epoch
    with the lowest loss on ``val_mask``'s rows (early stopping)."""
    net = ShotNet()
    k_init, k_epochs = jax.random.split(key)
    variables = net.init(k_init, x[:2], train=False)
    opt = optax.adam(lr)
    wv = val_mask.astype(x.dtype)
    n = x.shape[0] if n_train is None else int(n_train)
    batch = max(1, min(int(batch), n))  # fewer training rows than a batch: one full batch per epoch
    steps = n // batch

    def loss_fn(p, s, xb, yb):
        logits, upd = net.apply({"params": p, "batch_stats": s}, xb, train=True, mutable=["batch_stats"])
        return _bce(logits, yb, jnp.ones_like(yb)), upd["batch_stats"]

    def sgd(carry, idx):
        p, s, o = carry
        (_, s), g = jax.value_and_grad(loss_fn, has_aux=True)(p, s, x[idx], y[idx])
        u, o = opt.update(g, o, p)
        return (optax.apply_updates(p, u), s, o), None

    def epoch(carry, k):
        p, s, o, best, best_l, best_e, e = carry
        order = jnp.argsort(jnp.where(train_mask, jax.random.uniform(k, train_mask.shape), 2.0))
        (p, s, o), _ = jax.lax.scan(sgd, (p, s, o), order[: steps * batch].reshape(steps, batch))
        vl = _bce(net.apply({"params": p, "batch_stats": s}, x, train=False), y, wv)
        better = vl < best_l
        best = jax.tree_util.tree_map(lambda a, b: jnp.where(better, a, b), {"params": p, "batch_stats": s}, best)
        return (p, s, o, best, jnp.where(better, vl, best_l), jnp.where(better, e, best_e), e + 1), None

    p, s = variables["params"], variables["batch_stats"]
    init = (p, s, opt.init(p), {"params": p, "batch_stats": s}, jnp.asarray(jnp.inf, x.dtype), jnp.asarray(-1), jnp.asarray(0))
    (_, _, _, best, best_l, best_e, _), _ = jax.lax.scan(epoch, init, jax.random.split(k_epochs, epochs))
    return best, best_l, best_e


def net_prob(variables, x):
    return jax.nn.sigmoid(ShotNet().apply(variables, x, train=False))
