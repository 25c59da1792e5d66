"""Repeated stratified k-fold cross-validation with every fold trained at once (``vmap`` over fold
masks), the per-fold scores, and the corrected resampled t-test (Nadeau and Bengio, 2003) that
seed 003's Table 4.3 uses to compare two models over the same folds.

The fold assignment is written here (a few lines of numpy: each class shuffled and dealt round-robin
over the k folds, so every fold keeps the class shares to within one row), not taken from
scikit-learn, which is not a dependency; the tests compare it with the properties scikit-learn's
``RepeatedStratifiedKFold`` guarantees.
"""

from __future__ import annotations

from typing import Dict

import jax
import jax.numpy as jnp
import numpy as np
from scipy import stats

from jaxsoccer.shot_predictor.models import fit_logistic, fit_net, net_prob, standardise


def stratified_folds(y, k: int = 10, repeats: int = 10, seed: int = 0):
    """(repeats, N) int: the test fold (0..k-1) of every row in each repetition."""
    y = np.asarray(y)
    if k < 2 or k > len(y):
        raise ValueError(f"folds = {k}; allowed: 2 <= folds <= the number of rows ({len(y)})")
    if repeats < 1:
        raise ValueError(f"repeats = {repeats}; allowed: >= 1")
    rng = np.random.default_rng(seed)
    out = np.zeros((repeats, len(y)), np.int32)
    for r in range(repeats):
        start = 0
        for c in np.unique(y):
            idx = rng.permutation(np.nonzero(y == c)[0])
            out[r, idx] = (start + np.arange(len(idx))) % k
            start += len(idx)  # the next class continues where this one stopped
    return out


def fold_masks(folds, k: int, val_share: float = 0.1, seed: int = 0):
    """(train, val, test) bool masks (repeats * k, N): fold j's test rows, its training rows, and
    a held-out ``val_share`` of the training rows (for early stopping; excluded from training)."""
    R, N = folds.shape
    test = np.stack([folds[r] == j for r in range(R) for j in range(k)])
    rng = np.random.default_rng(seed + 1)
    val = ~test & (rng.random(test.shape) < val_share)
    return ~test & ~val, val, test


def scores(prob, y, test):
    """Per-fold accuracy, precision, recall, F1 and ROC AUC (threshold 0.5) on the test rows."""
    out = {k: [] for k in ("accuracy", "precision", "recall", "f1", "auc")}
    y = np.asarray(y).astype(bool)
    for p, m in zip(np.asarray(prob), np.asarray(test)):
        yt, pt = y[m], p[m]
        pred = pt >= 0.5
        tp, fp, fn = np.sum(pred & yt), np.sum(pred & ~yt), np.sum(~pred & yt)
        prec = tp / max(tp + fp, 1)
        rec = tp / max(tp + fn, 1)
        out["accuracy"].append(float(np.mean(pred == yt)))
        out["precision"].append(float(prec))
        out["recall"].append(float(rec))
        out["f1"].append(float(2 * prec * rec / max(prec + rec, 1e-12)))
        pos, neg = pt[yt], pt[~yt]
        auc = stats.mannwhitneyu(pos, neg).statistic / (len(pos) * len(neg)) if len(pos) and len(neg) else float("nan")
        out["auc"].append(float(auc))
    return {k: np.asarray(v) for k, v in out.items()}


def corrected_t_test(a, b, n_train: int, n_test: int) -> Dict:
    """Nadeau and Bengio's corrected resampled t-test of the paired per-fold scores ``a`` and ``b``
    (J resamples): t = mean(d) / sqrt((1 / J + n_test / n_train) var(d)), J - 1 degrees of freedom,
    two-sided p."""
    d = np.asarray(a, float) - np.asarray(b, float)
    J = len(d)
    var = np.var(d, ddof=1)
    if var == 0.0:
        t = 0.0 if np.mean(d) == 0.0 else float(np.sign(np.mean(d)) * np.inf)
    else:
        t = float(np.mean(d) / np.sqrt((1.0 / J + n_test / n_train) * var))
    p = float(2.0 * stats.t.sf(abs(t), J - 1))
    return {"mean_difference": float(np.mean(d)), "t": t, "df": J - 1, "p": p}


def cross_validate(
    x,
    y,
    k: int = 10,
    repeats: int = 10,
    seed: int = 0,
    net_epochs: int = 30,
    net_batch: int = 256,
    net_lr: float = 0.003,
    val_share: float = 0.1,
    C: float = 1.0,
):
    """Both models on every fold of ``repeats`` x ``k``-fold stratified CV (features standardised
    with each fold's training statistics). Returns per-model test probabilities (folds, N), the
    masks, and the network's best held-out epoch per fold."""
    folds = stratified_folds(y, k, repeats, seed)
    train, val, test = fold_masks(folds, k, val_share, seed)
    xj = jnp.asarray(x, jnp.float32)
    yj = jnp.asarray(y, jnp.float32)

    @jax.jit
    def all_folds(tr, va, keys):
        def one(t, v, key):
            xs = standardise(xj, t | v)
            lr_model = fit_logistic(xs, yj, t | v, C)
            variables, _, best_t = fit_net(key, xs, yj, t, v, net_epochs, net_batch, net_lr, n_train)
            return lr_model.prob(xs), net_prob(variables, xs), best_t

        return jax.vmap(one)(tr, va, keys)

    n_train = int(train.sum(1).min())  # rows per epoch: the smallest fold's training rows
    keys = jax.random.split(jax.random.PRNGKey(seed), train.shape[0])
    p_lr, p_net, best_t = all_folds(jnp.asarray(train), jnp.asarray(val), keys)
    return {"logistic": np.asarray(p_lr), "network": np.asarray(p_net), "train": train, "val": val, "test": test, "best_step": np.asarray(best_t)}
