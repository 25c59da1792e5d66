"""Flax networks of the learners: a pluggable torso, an MLP, the (dueling) Q head, actor and critic.

Inputs are frame stacks ``(..., k, *obs_shape)``. A *torso* turns one stack into a feature vector;
``"mlp"`` (the default) just flattens it, and image torsos (e.g. a CNN for 84x84 pixel
observations) plug in with :func:`register_torso` without touching the learners. The MLP hidden
layers of the config follow the torso. Built in: ``"nature_cnn"`` (Mnih et al. 2015: conv 8x8/4 32,
4x4/2 64, 3x3/1 64; with ``hidden: [512]`` the Nature Q-network) and ``"small_cnn"`` (half the
conv widths), both for uint8 frame stacks ``(..., k, 84, 84)`` scaled to [0, 1].
"""

from __future__ import annotations

from typing import Callable, Dict, Optional, Sequence, Tuple

import flax.linen as nn
import jax
import jax.numpy as jnp
import numpy as np

_ACTIVATIONS: Dict[str, Callable] = {
    "relu": nn.relu,
    "tanh": jnp.tanh,
    "elu": nn.elu,
    "leaky_relu": lambda x: nn.leaky_relu(x, 0.01),
    "gelu": nn.gelu,
    "silu": nn.silu,
}


def activation(name: str) -> Callable:
    if name not in _ACTIVATIONS:
        raise ValueError(f"activation {name!r} unknown; allowed: {tuple(_ACTIVATIONS)}")
    return _ACTIVATIONS[name]


def kernel_init(name: str):
    """Kernel initialiser by name: lecun (normal, fan-in), he (normal, fan-in, x2), glorot, orthogonal."""
    if name == "lecun":
        return nn.initializers.lecun_normal()
    if name == "he":
        return nn.initializers.he_normal()
    if name == "glorot":
        return nn.initializers.glorot_uniform()
    if name == "orthogonal":
        return nn.initializers.orthogonal(jnp.sqrt(2.0))
    raise ValueError(f"init {name!r} unknown; allowed: ('lecun', 'he', 'glorot', 'orthogonal')")


# ---------------------------------------------------------------------------------------------
# Torsos
# ---------------------------------------------------------------------------------------------
class Flatten(nn.Module):
    """The ``mlp`` torso: flattens the last ``input_ndim`` axes (frames x features)."""

    input_ndim: int

    @nn.compact
    def __call__(self, x):
        lead = x.shape[: x.ndim - self.input_ndim]
        return x.reshape(lead + (-1,)).astype(jnp.float32)


_TORSOS: Dict[str, Callable] = {}


def register_torso(name: str, factory: Callable, *, overwrite: bool = False) -> None:
    """Register ``factory(input_ndim: int, activation: str, init: str) -> nn.Module`` under ``name``.

    The module maps ``(..., k, *obs_shape)`` (``input_ndim = 1 + len(obs_shape)`` trailing axes)
    to features ``(..., F)``; the config's ``hidden`` MLP layers are applied after it.
    """
    if name in _TORSOS and not overwrite:
        raise ValueError(f"torso {name!r} is already registered; pass overwrite=True to replace it")
    _TORSOS[name] = factory


def make_torso(name: str, input_ndim: int, act: str, init: str) -> nn.Module:
    if name not in _TORSOS:
        raise ValueError(f"network torso {name!r} unknown; registered: {sorted(_TORSOS)}")
    return _TORSOS[name](input_ndim, act, init)


register_torso("mlp", lambda input_ndim, act, init: Flatten(input_ndim))


def conv_valid(x, kernel, stride: int):
    """A ``VALID`` 2-D convolution, NHWC input ``(N, H, W, C)`` and HWIO ``kernel (k, k, C, F)``,
    written as space-to-depth + shifted slices + one matrix product (the same function as
    ``lax.conv_general_dilated``, to float rounding).

    Why: inside the training loop's ``lax.scan`` XLA's CPU convolutions (and their weight
    gradients) ran about 5x slower than the same update outside a loop; slices, reshapes and a
    dot do not. Needs ``k % stride == 0`` (true of the Nature layers); other shapes use the conv.
    """
    n, h, w, c = x.shape
    k, f = kernel.shape[0], kernel.shape[-1]
    s = int(stride)
    if k % s:
        return jax.lax.conv_general_dilated(x, kernel, (s, s), "VALID", dimension_numbers=("NHWC", "HWIO", "NHWC"))
    oh, ow, kb = (h - k) // s + 1, (w - k) // s + 1, k // s
    hb, wb = oh - 1 + kb, ow - 1 + kb  # s x s blocks the output reads
    x = x[:, : hb * s, : wb * s].reshape(n, hb, s, wb, s, c).transpose(0, 1, 3, 2, 4, 5)
    x = x.reshape(n, hb, wb, s * s * c)
    cols = jnp.concatenate([x[:, i : i + oh, j : j + ow] for i in range(kb) for j in range(kb)], -1)
    kr = kernel.reshape(kb, s, kb, s, c, f).transpose(0, 2, 1, 3, 4, 5).reshape(kb * kb * s * s * c, f)
    return cols @ kr


class ConvValid(nn.Module):
    """``VALID`` convolution layer (params ``kernel (k, k, C, F)``, ``bias (F,)``, as ``nn.Conv``)
    computed by :func:`conv_valid`."""

    features: int
    kernel_size: int
    stride: int
    kinit: str = "lecun"

    @nn.compact
    def __call__(self, x):
        k = self.kernel_size
        kernel = self.param("kernel", kernel_init(self.kinit), (k, k, x.shape[-1], self.features))
        bias = self.param("bias", nn.initializers.zeros, (self.features,))
        return conv_valid(x, kernel, self.stride) + bias


class ConvTorso(nn.Module):
    """A convolutional torso for stacks of grayscale images ``(..., k, H, W)`` (uint8 levels, or
    floats on the same 0..255 scale): the input is scaled to [0, 1], the k frames become the
    channels (NHWC), then ``VALID`` convolutions ``(features, kernel, stride)`` each followed by the
    activation, then flattened. The config's ``hidden`` layers follow (Nature DQN: ``[512]``)."""

    convs: Sequence = ((32, 8, 4), (64, 4, 2), (64, 3, 1))
    act: str = "relu"
    kinit: str = "lecun"

    @nn.compact
    def __call__(self, x):
        if x.ndim < 3:
            raise ValueError(f"ConvTorso needs inputs (..., k, H, W), got shape {x.shape}")
        lead, (k, h, w) = x.shape[:-3], x.shape[-3:]
        x = x.reshape((-1, k, h, w)).astype(jnp.float32) * (1.0 / 255.0)
        x = jnp.transpose(x, (0, 2, 3, 1))  # frames -> channels
        f = activation(self.act)
        for i, (feat, ker, stride) in enumerate(self.convs):
            x = f(ConvValid(feat, ker, stride, self.kinit, name=f"conv_{i}")(x))
        return x.reshape(lead + (-1,))


NATURE_CONVS = ((32, 8, 4), (64, 4, 2), (64, 3, 1))  # Mnih et al. (2015); 84x84 -> 7x7x64
SMALL_CONVS = ((16, 8, 4), (32, 4, 2), (32, 3, 1))  # half the widths: about 4x cheaper on a CPU


def cnn_torso_factory(convs=NATURE_CONVS):
    """A :func:`register_torso` factory for a :class:`ConvTorso` with the given ``convs``."""
    convs = tuple(tuple(int(v) for v in c) for c in convs)
    if not convs or any(len(c) != 3 or min(c) < 1 for c in convs):
        raise ValueError(f"convs must be a non-empty list of (features, kernel, stride) >= 1, got {convs}")

    def factory(input_ndim, act, init):
        if input_ndim != 3:
            raise ValueError(
                f"a CNN torso needs image observations (obs shape (H, W), frame stack k: input_ndim 3); "
                f"this env has input_ndim {input_ndim} (use torso 'mlp' for feature vectors)"
            )
        return ConvTorso(convs=convs, act=act, kinit=init)

    return factory


register_torso("nature_cnn", cnn_torso_factory(NATURE_CONVS))
register_torso("small_cnn", cnn_torso_factory(SMALL_CONVS))


# ---------------------------------------------------------------------------------------------
# Building blocks and heads
# ---------------------------------------------------------------------------------------------
class MLP(nn.Module):
    """Dense layers of the given widths, each followed by the activation."""

    hidden: Sequence[int]
    act: str = "relu"
    kinit: str = "lecun"
    layer_norm: bool = False  # LayerNorm between each Dense layer and its activation (PQN)

    @nn.compact
    def __call__(self, x):
        f = activation(self.act)
        for i, h in enumerate(self.hidden):
            x = nn.Dense(h, kernel_init=kernel_init(self.kinit), name=f"dense_{i}")(x)
            if self.layer_norm:
                x = nn.LayerNorm(name=f"norm_{i}")(x)
            x = f(x)
        return x


def dueling_aggregate(value, advantage):
    """Dueling head: ``Q = V + A - mean(A)`` (value ``(..., 1)``, advantage ``(..., n)``)."""
    return value + advantage - jnp.mean(advantage, axis=-1, keepdims=True)


class QNetwork(nn.Module):
    """Q-values ``(..., num_actions)`` from frame stacks; optional dueling streams."""

    num_actions: int
    input_ndim: int
    hidden: Sequence[int] = (256, 256)
    dueling: bool = False
    dueling_hidden: Sequence[int] = ()
    act: str = "relu"
    kinit: str = "lecun"
    torso: str = "mlp"
    layer_norm: bool = False

    @nn.compact
    def __call__(self, x):
        h = make_torso(self.torso, self.input_ndim, self.act, self.kinit)(x)
        h = MLP(tuple(self.hidden), self.act, self.kinit, self.layer_norm, name="mlp")(h)
        if not self.dueling:
            return nn.Dense(self.num_actions, kernel_init=kernel_init(self.kinit), name="q")(h)
        v = MLP(tuple(self.dueling_hidden), self.act, self.kinit, name="value_mlp")(h)
        v = nn.Dense(1, kernel_init=kernel_init(self.kinit), name="value")(v)
        a = MLP(tuple(self.dueling_hidden), self.act, self.kinit, name="adv_mlp")(h)
        a = nn.Dense(self.num_actions, kernel_init=kernel_init(self.kinit), name="advantage")(a)
        return dueling_aggregate(v, a)


_SMALL = nn.initializers.uniform(scale=6e-3)  # DDPG paper: final layers in [-3e-3, 3e-3]


def _small_uniform(key, shape, dtype=jnp.float32):
    return _SMALL(key, shape, dtype) - 3e-3


def feature_normaliser(low, high):
    """``(shift, scale)`` tuples (one entry per feature of the last axis) that map a feature
    observation with bounds ``[low, high]`` (arrays ``(..., n)``, the widest over the leading
    axes) affinely onto [-1, 1]: ``(x - shift) * scale``; features without finite bounds pass
    unchanged. ``algo.normalise_obs``."""
    lo = np.min(np.asarray(low, np.float64).reshape(-1, np.shape(low)[-1]), axis=0)
    hi = np.max(np.asarray(high, np.float64).reshape(-1, np.shape(high)[-1]), axis=0)
    ok = np.isfinite(lo) & np.isfinite(hi) & (hi > lo)
    lo, hi = np.where(ok, lo, -1.0), np.where(ok, hi, 1.0)  # unbounded: the identity map
    shift, scale = (lo + hi) / 2.0, 2.0 / (hi - lo)
    return tuple(float(v) for v in shift), tuple(float(v) for v in scale)


def _normalise(x, norm):
    if norm is None:
        return x
    shift, scale = norm
    return (x.astype(jnp.float32) - jnp.asarray(shift, jnp.float32)) * jnp.asarray(scale, jnp.float32)


class Actor(nn.Module):
    """Deterministic policy: ``out_dim`` outputs, tanh-squashed to [-1, 1] unless ``squash`` is off
    (parameterised DDPG bounds them with inverting gradients instead). ``obs_norm``: the
    ``(shift, scale)`` of :func:`feature_normaliser` applied to the input, or None."""

    out_dim: int
    input_ndim: int
    hidden: Sequence[int] = (256, 256)
    squash: bool = True
    act: str = "relu"
    kinit: str = "lecun"
    torso: str = "mlp"
    obs_norm: Optional[Tuple[Tuple[float, ...], Tuple[float, ...]]] = None

    @nn.compact
    def __call__(self, x):
        x = _normalise(x, self.obs_norm)
        h = make_torso(self.torso, self.input_ndim, self.act, self.kinit)(x)
        h = MLP(tuple(self.hidden), self.act, self.kinit, name="mlp")(h)
        out = nn.Dense(self.out_dim, kernel_init=_small_uniform, name="out")(h)
        return jnp.tanh(out) if self.squash else out


class Critic(nn.Module):
    """``Q(s, a)`` for a frame stack and a (normalised) action vector; returns ``(...,)``."""

    input_ndim: int
    hidden: Sequence[int] = (256, 256)
    act: str = "relu"
    kinit: str = "lecun"
    torso: str = "mlp"
    obs_norm: Optional[Tuple[Tuple[float, ...], Tuple[float, ...]]] = None

    @nn.compact
    def __call__(self, x, a):
        x = _normalise(x, self.obs_norm)
        h = make_torso(self.torso, self.input_ndim, self.act, self.kinit)(x)
        h = jnp.concatenate([h, a.astype(jnp.float32)], axis=-1)
        h = MLP(tuple(self.hidden), self.act, self.kinit, name="mlp")(h)
        return nn.Dense(1, kernel_init=_small_uniform, name="q")(h)[..., 0]


def q_network_from_config(net, num_actions: int, input_ndim: int, dueling: bool, layer_norm: bool = False) -> QNetwork:
    """A :class:`QNetwork` from a ``NetworkConfig`` (``layer_norm``: its value when the config
    leaves it null)."""
    return QNetwork(
        layer_norm=layer_norm if net.layer_norm is None else bool(net.layer_norm),
        num_actions=num_actions,
        input_ndim=input_ndim,
        hidden=tuple(net.hidden),
        dueling=dueling,
        dueling_hidden=tuple(net.dueling_hidden),
        act=net.activation,
        kinit=net.init,
        torso=net.torso,
    )


def count_params(params) -> int:
    return int(sum(x.size for x in jax.tree_util.tree_leaves(params)))
