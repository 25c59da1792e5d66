"""Pure-JAX replay: a circular buffer with O(batch) sampling and seed 002's success replay.

Layout. Every vectorised env step writes one *row* of ``n = num_envs * num_agents`` transitions
(one per stream: env ``e``, agent ``a`` at column ``e * A + a``), so the buffer is a pytree of
``(rows, n, ...)`` arrays plus a write pointer. The previous transition of a stream is the same
column one row earlier, which lets the buffer store *raw* observations and rebuild frame stacks of
any depth ``k`` at sampling time (k gathers of ``batch`` rows): memory does not grow with ``k``.
Each transition stores ``t``, its step index within the episode; frames before the episode start
are replaced by the episode's first observation ("a new stack starts from the reset
observation"), and the next-observation stack is the observation stack shifted by one with
``next_obs`` (= ``info["final_obs"]`` at an episode end) as the newest frame.

Success replay (seed 002). A transition's episode is known to succeed only at its end, so each
env has its own ring ``(C, A, ...)``: the running episode is written *tentatively* after the
committed rows (``pending`` of them); on GOAL the pointer advances over them (commit), on any other
end they are dropped. Tentative rows may overwrite the oldest committed rows, so the committed size
shrinks accordingly and no overwritten row is ever sampled. Cost per step: O(num_envs * A).

n-step returns. With ``n_step = n > 1`` a sampled transition at row ``i`` reads the rows
``i .. i + n - 1`` of its stream and stops early at the first episode end (terminated or
truncated) or at the newest stored row: its reward is ``sum_j gamma^j r_{i+j}`` over the ``m``
rows read, its next-observation stack, flags and legal mask are those of the last row read, and
``Batch.discount = gamma^m`` replaces ``gamma`` in the learner's bootstrap. The window never
crosses an episode end, so the success rings (whose committed episodes all end) need no extra
bookkeeping. Uncorrected for the off-policy actions inside the window, as in Rainbow.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
from flax import struct


@struct.dataclass
class Transition:
    """One transition per leading index (shapes below are per transition)."""

    obs: jax.Array  # (*obs_shape) raw observation
    action: jax.Array  # () int32 or (m,) float32 (DDPG: the full actor output)
    reward: jax.Array  # () float32
    next_obs: jax.Array  # (*obs_shape) raw next observation (final_obs at an episode end)
    terminated: jax.Array  # () bool
    truncated: jax.Array  # () bool (OUT_OF_TIME by either rule)
    next_mask: jax.Array  # (n_actions,) bool legal actions in the next state (final mask at an end)
    t: jax.Array  # () int32 step of ``obs`` within its episode (0 = reset observation)
    untouched: jax.Array  # () bool the truncation was HFO's untouched-ball rule, not its frame limit
    mask: jax.Array = None  # (n_actions,) bool legal actions at ``obs``; stored only when a learner needs it


@struct.dataclass
class Batch:
    """A sampled minibatch with frame stacks ``(B, k, *obs_shape)``."""

    obs: jax.Array
    action: jax.Array
    reward: jax.Array
    next_obs: jax.Array
    terminated: jax.Array
    truncated: jax.Array
    next_mask: jax.Array
    untouched: jax.Array  # (B,) bool: the truncation is the untouched-ball rule (see Transition)
    discount: jax.Array = None  # (B,) gamma^m of an n-step sample; None (one-step): the learner's gamma
    mask: jax.Array = None  # (B, n_actions) legal actions at ``obs`` when the replay stores them


@struct.dataclass
class ReplayBuffer:
    data: Transition  # leaves (rows, n, ...)
    ptr: jax.Array  # () int32 next row to write
    size: jax.Array  # () int32 rows holding data


def num_rows(capacity: int, streams: int) -> int:
    """Rows needed for at least ``capacity`` transitions with ``streams`` per row."""
    if capacity < 1 or streams < 1:
        raise ValueError(f"capacity and streams must be >= 1, got {capacity}, {streams}")
    return -(-capacity // streams)


def init(example: Transition, rows: int) -> ReplayBuffer:
    """Empty buffer of ``rows`` rows shaped like ``example`` (leaves ``(n, ...)``: one row)."""
    if rows < 1:
        raise ValueError(f"rows must be >= 1, got {rows}")
    data = jax.tree_util.tree_map(lambda x: jnp.zeros((rows,) + x.shape, x.dtype), example)
    return ReplayBuffer(data=data, ptr=jnp.int32(0), size=jnp.int32(0))


def capacity_rows(buf: ReplayBuffer) -> int:
    return buf.data.reward.shape[0]


def add(buf: ReplayBuffer, row: Transition) -> ReplayBuffer:
    """Write one row (leaves ``(n, ...)``) at the pointer, overwriting the oldest when full. O(n)."""
    rows = capacity_rows(buf)
    # A scatter, not a dynamic-update-slice: XLA fuses a dynamic-update-slice into the sampling
    # gather that reads the updated buffer, and must then copy the whole buffer every step to
    # keep the old value alive; a scatter is not fused that way and stays in place.
    cols = jnp.arange(buf.data.reward.shape[1])
    data = jax.tree_util.tree_map(
        lambda d, x: d.at[buf.ptr, cols].set(x.astype(d.dtype), unique_indices=True, indices_are_sorted=True, mode="promise_in_bounds"), buf.data, row
    )
    return ReplayBuffer(data=data, ptr=(buf.ptr + 1) % rows, size=jnp.minimum(buf.size + 1, rows))


def _stacks(obs_at, next_obs, t, age, k: int):
    """Observation and next-observation stacks from ``obs_at(back) -> (B, *obs)`` (``back`` steps
    earlier in the same stream), clamped at the episode start (``t``) and the oldest stored row
    (``age``)."""
    limit = jnp.minimum(t, age)
    frames = [obs_at(jnp.minimum(k - 1 - f, limit)) for f in range(k)]  # oldest first
    obs = jnp.stack(frames, axis=1)
    nxt = jnp.concatenate([obs[:, 1:], next_obs[:, None]], axis=1)
    return obs, nxt


def _window(n: int, gamma, field_at, valid_at):
    """The n-step window of a batch of samples: ``field_at(j, name)`` reads a field ``j`` rows
    after the sampled one, ``valid_at(j)`` says whether that row is stored. Returns ``(reward sum,
    index of the last row read (B,), discount gamma^m (B,))``."""
    total = field_at(0, "reward").astype(jnp.float32)
    disc = jnp.full(total.shape, gamma, jnp.float32)
    last = jnp.zeros(total.shape, jnp.int32)
    alive = ~(field_at(0, "terminated") | field_at(0, "truncated"))
    for j in range(1, n):
        take = alive & valid_at(j)
        total = total + jnp.where(take, disc * field_at(j, "reward"), 0.0)
        last = jnp.where(take, j, last)
        disc = jnp.where(take, disc * gamma, disc)
        alive = take & ~(field_at(j, "terminated") | field_at(j, "truncated"))
    return total, last, disc


def _batch(obs_at, field, age, k: int, n: int, gamma, valid_at) -> Batch:
    """A :class:`Batch` from per-store accessors: ``obs_at(back, fwd)`` the raw observation
    ``back`` rows before / ``fwd`` rows after each sample, ``field(name, fwd)`` any field ``fwd``
    rows after (None for a field the store does not hold), ``valid_at(j)`` whether the row ``j``
    after is stored; ``fwd`` is an int or a per-sample array. ``n == 1``: the one-step batch
    (``discount`` None)."""
    next_obs, t = (lambda fwd: field("next_obs", fwd)), (lambda fwd: field("t", fwd))
    obs, nxt = _stacks(lambda back: obs_at(back, 0), next_obs(0), t(0), age, k)
    mask = field("mask", 0)
    if n == 1:
        return Batch(
            obs=obs,
            action=field("action", 0),
            reward=field("reward", 0),
            next_obs=nxt,
            terminated=field("terminated", 0),
            truncated=field("truncated", 0),
            next_mask=field("next_mask", 0),
            untouched=field("untouched", 0),
            mask=mask,
        )
    reward, last, disc = _window(n, gamma, lambda j, name: field(name, j), valid_at)
    _, nxt = _stacks(lambda back: obs_at(back, last), next_obs(last), t(last), age + last, k)
    return Batch(
        obs=obs,
        action=field("action", 0),
        reward=reward,
        next_obs=nxt,
        terminated=field("terminated", last),
        truncated=field("truncated", last),
        next_mask=field("next_mask", last),
        untouched=field("untouched", last),
        discount=disc,
        mask=mask,
    )


def _at(x, index):
    """``index(x)``, or None for a field the store does not hold."""
    return None if x is None else index(x)


def gather(buf: ReplayBuffer, rows, cols, k: int = 1, age=None, n_step: int = 1, gamma=None) -> Batch:
    """Transitions at ``(rows, cols)`` with frame stacks of depth ``k`` (and ``n_step`` returns
    discounted by ``gamma``, see the module doc). ``age``: rows between the oldest stored row and
    ``rows`` (defaults to the true age)."""
    r = capacity_rows(buf)
    d = buf.data
    if age is None:
        age = (rows - (buf.ptr - buf.size)) % r

    def row(fwd):
        return (rows + fwd) % r

    return _batch(
        obs_at=lambda back, fwd: d.obs[(rows + fwd - back) % r, cols],
        field=lambda name, fwd: _at(getattr(d, name), lambda x: x[row(fwd), cols]),
        age=age,
        k=k,
        n=n_step,
        gamma=gamma,
        valid_at=lambda j: age + j < buf.size,
    )


def sample_indices(buf: ReplayBuffer, key, batch: int, k: int = 1):
    """Uniform ``(rows, cols, age)`` of ``batch`` stored transitions. When the buffer is full the
    oldest ``k - 1`` rows are skipped (their stacks would reach overwritten frames)."""
    r = capacity_rows(buf)
    n = buf.data.reward.shape[1]
    lo = jnp.where(buf.size >= r, jnp.minimum(k - 1, r - 1), 0)
    hi = jnp.maximum(buf.size, lo + 1)
    draw = jax.random.randint(key, (batch, 2), jnp.stack([lo, 0]), jnp.stack([hi, jnp.int32(n)]))
    age, cols = draw[:, 0], draw[:, 1]
    rows = (buf.ptr - buf.size + age) % r
    return rows, cols, age


def sample(buf: ReplayBuffer, key, batch: int, k: int = 1, n_step: int = 1, gamma=None) -> Batch:
    """A uniform minibatch; O(batch * (k + n_step)), independent of the capacity."""
    rows, cols, age = sample_indices(buf, key, batch, k)
    return gather(buf, rows, cols, k, age, n_step, gamma)


# ---------------------------------------------------------------------------------------------
# Success-experience replay
# ---------------------------------------------------------------------------------------------
@struct.dataclass
class SuccessBuffer:
    data: Transition  # leaves (E, C, A, ...)
    head: jax.Array  # (E,) int32 position after the newest committed row
    pending: jax.Array  # (E,) int32 rows of the running episode written after head
    size: jax.Array  # (E,) int32 committed rows still intact


def success_init(example: Transition, capacity_per_env: int) -> SuccessBuffer:
    """Empty success rings; ``example`` leaves are ``(E, A, ...)`` (one env step)."""
    if capacity_per_env < 1:
        raise ValueError(f"capacity_per_env must be >= 1, got {capacity_per_env}")
    e = example.reward.shape[0]
    data = jax.tree_util.tree_map(lambda x: jnp.zeros((x.shape[0], capacity_per_env) + x.shape[1:], x.dtype), example)
    z = jnp.zeros((e,), jnp.int32)
    return SuccessBuffer(data=data, head=z, pending=z, size=z)


def success_add(sb: SuccessBuffer, step: Transition, done, goal) -> SuccessBuffer:
    """Stage one env step (leaves ``(E, A, ...)``); commit an env's episode when it ends in GOAL,
    drop it when it ends otherwise. ``done``, ``goal``: ``(E,)`` bool."""
    c = sb.data.reward.shape[1]
    e = sb.head.shape[0]
    pos = (sb.head + sb.pending) % c
    data = jax.tree_util.tree_map(lambda d, x: d.at[jnp.arange(e), pos].set(x.astype(d.dtype)), sb.data, step)
    pending = sb.pending + 1
    size = jnp.minimum(sb.size, jnp.maximum(c - pending, 0))
    commit = done & goal
    head = jnp.where(commit, (sb.head + pending) % c, sb.head)
    size = jnp.where(commit, jnp.minimum(size + pending, c), size)
    pending = jnp.where(done, 0, pending)
    return SuccessBuffer(data=data, head=head, pending=pending, size=size)


def success_total(sb: SuccessBuffer):
    return jnp.sum(sb.size)


def success_committed(sb: SuccessBuffer, env: int):
    """The committed transitions of one env, oldest first (host-side helper for tests/inspection)."""
    c = sb.data.reward.shape[1]
    size, head = int(sb.size[env]), int(sb.head[env])
    idx = (np.arange(size) + head - size) % c
    return jax.tree_util.tree_map(lambda x: np.asarray(x[env])[idx], sb.data)


def success_sample(sb: SuccessBuffer, key, batch: int, k: int = 1, n_step: int = 1, gamma=None) -> Batch:
    """Uniform over the committed success transitions (garbage-free but meaningless when empty:
    callers mix it in only when :func:`success_total` > 0)."""
    c = sb.data.reward.shape[1]
    a_n = sb.data.reward.shape[2]
    ku, ka = jax.random.split(key)
    total = jnp.maximum(jnp.sum(sb.size), 1)
    u = jax.random.randint(ku, (batch,), 0, total)
    cum = jnp.cumsum(sb.size)
    env = jnp.minimum(jnp.searchsorted(cum, u, side="right"), sb.size.shape[0] - 1)
    off = u - (cum[env] - sb.size[env])  # from the oldest committed row of that env
    pos = (sb.head[env] - sb.size[env] + off) % c
    agent = jax.random.randint(ka, (batch,), 0, a_n)
    d = sb.data

    def at(fwd):
        return (pos + fwd) % c

    return _batch(
        obs_at=lambda back, fwd: d.obs[env, (pos + fwd - back) % c, agent],
        field=lambda name, fwd: _at(getattr(d, name), lambda x: x[env, at(fwd), agent]),
        age=off,
        k=k,
        n=n_step,
        gamma=gamma,
        valid_at=lambda j: off + j < sb.size[env],
    )


def mix(key, main: Batch, success: Batch, prob, success_available) -> Batch:
    """Per sample, take the success batch's entry with probability ``prob`` (if any success exists)."""
    b = main.reward.shape[0]
    pick = (jax.random.uniform(key, (b,)) < prob) & success_available

    def sel(x, y):
        m = pick.reshape((b,) + (1,) * (x.ndim - 1))
        return jnp.where(m, y, x)

    return jax.tree_util.tree_map(sel, main, success)
