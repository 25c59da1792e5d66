"""Use every core: device configuration and batch sharding.

XLA's CPU backend runs one device on about one core, so a vmapped batch leaves the other cores
idle unless it is split over devices. ``import jaxsoccer`` therefore splits the host CPU into as
many JAX devices as there are cores (``jax.config.update("jax_num_cpu_devices", n)``), unless

* ``XLA_FLAGS`` already sets ``--xla_force_host_platform_device_count`` (yours wins),
* ``JAXSOCCER_CPU_DEVICES`` is set (``0`` or ``1`` opts out, ``N`` asks for N devices), or
* the JAX backend has already started (then the split is impossible and a warning says so:
  import jaxsoccer before running any JAX operation, or set XLA_FLAGS yourself).

Accelerator backends are unaffected (the CPU split only concerns the CPU backend). The batch axis
of env rollouts and training (environments, seeds) is split with ``shard_map`` over a 1-D mesh
``("batch",)`` of all local devices; the same code runs on one GPU, several GPUs, or several hosts
after ``jax.distributed.initialize()`` (each process then contributes its local devices; launch
one process per host with the coordinator address, process count and process id, see JAX's
multi-process documentation).

The training loop (:mod:`jaxsoccer.algos.loop`) splits its runs over the local devices the same
way: the seeds axis when the device count divides it, else the grid-points axis, else (e.g. one
run) the vectorised env axis of every env step, else nothing (:func:`choose_batch_axis`).
``JAXSOCCER_SHARD`` (:func:`shard_setting`): ``auto`` (default) splits the env axis only for envs
with scripted players, whose steps are costly enough to pay for the per-step gather (measured on
2 CPU cores: 2v2 1.7x faster, 1v0 2.5x slower); ``envs`` splits it for every env; ``0``/``off``
turns all splitting off (one device per program).
"""

from __future__ import annotations

import os
import warnings

import jax
import numpy as np
from jax.sharding import Mesh
from jax.sharding import PartitionSpec as P

AXIS = "batch"
SHARD_ENV = "JAXSOCCER_SHARD"
_CONFIGURED = None


def configure_host_devices(n: int = None) -> int:
    """Split the CPU into ``n`` devices (default: the number of cores) if still possible.

    Returns the number of devices asked for (1 when left alone)."""
    global _CONFIGURED
    if _CONFIGURED is not None:
        return _CONFIGURED
    env = os.environ.get("JAXSOCCER_CPU_DEVICES")
    if "xla_force_host_platform_device_count" in os.environ.get("XLA_FLAGS", ""):
        _CONFIGURED = 1
        return 1
    if env is not None:
        try:
            n = int(env)
        except ValueError:
            raise ValueError(f"JAXSOCCER_CPU_DEVICES = {env!r}; expected a whole number (0 or 1 to opt out)") from None
        if n <= 1:
            _CONFIGURED = 1
            return 1
    if n is None:
        n = os.cpu_count() or 1
    if n <= 1:
        _CONFIGURED = 1
        return 1
    try:
        jax.config.update("jax_num_cpu_devices", int(n))
    except RuntimeError:
        warnings.warn(
            f"jaxsoccer could not split the CPU into {n} devices because the JAX backend has already started; "
            "batched runs will use one core. Import jaxsoccer before any JAX operation, or set "
            f"XLA_FLAGS=--xla_force_host_platform_device_count={n} before starting Python.",
            RuntimeWarning,
            stacklevel=3,
        )
        _CONFIGURED = 1
        return 1
    _CONFIGURED = int(n)
    return _CONFIGURED


def batch_mesh(devices=None):
    """A 1-D mesh ``("batch",)`` over ``devices`` (default: all devices)."""
    devs = jax.devices() if devices is None else list(devices)
    return Mesh(np.array(devs), (AXIS,))


def _shard_map():
    if hasattr(jax, "shard_map"):
        return jax.shard_map
    from jax.experimental.shard_map import shard_map  # older jax (a lazy import: gone from newer ones)

    return shard_map


def shard_map_fn(fn, mesh, in_specs, out_specs):
    """``shard_map(fn)`` without replication checks (on any jax that has shard_map)."""
    sm = _shard_map()
    try:
        return sm(fn, mesh=mesh, in_specs=in_specs, out_specs=out_specs, check_vma=False)
    except TypeError:  # older jax: check_rep
        return sm(fn, mesh=mesh, in_specs=in_specs, out_specs=out_specs, check_rep=False)


def shard_batched(fn, mesh=None, *, out_batched=True):
    """Run ``fn`` (a function of batched arrays: every input leaf has the batch as its leading axis)
    with the batch split over the devices of ``mesh``; a batch that does not divide evenly runs
    unsplit. ``out_batched=False`` for outputs that are reductions: then ``fn``'s outputs are
    summed over devices (``psum``). Returns a jitted function."""
    mesh = batch_mesh() if mesh is None else mesh
    ndev = mesh.devices.size
    spec = P(AXIS)

    def body(*args):
        out = fn(*args)
        if out_batched:
            return out
        return jax.tree.map(lambda x: jax.lax.psum(x, AXIS), out)

    sharded = shard_map_fn(body, mesh, spec, spec if out_batched else P())
    jf, js = jax.jit(fn), jax.jit(sharded)

    def run(*args):
        leaves = jax.tree.leaves(args)
        B = leaves[0].shape[0] if leaves else 0
        if ndev <= 1 or B % ndev != 0:
            return jf(*args)
        return js(*args)

    run.sharded = js
    run.unsharded = jf
    return run


SHARD_SETTINGS = ("auto", "envs", "off")


def shard_setting(value=None) -> str:
    """How batched training functions split their batch over the local devices: ``"auto"``,
    ``"envs"`` or ``"off"`` (see the module docstring). ``value``: a setting, ``True`` (= auto) or
    ``False`` (= off); ``None`` reads ``JAXSOCCER_SHARD`` (unset = auto; ``1``/``on`` = auto,
    ``0``/``off`` = off)."""
    if value is True or value is False:
        return "auto" if value else "off"
    src = os.environ.get(SHARD_ENV, "") if value is None else str(value)
    v = src.strip().lower()
    v = {"": "auto", "1": "auto", "on": "auto", "true": "auto", "0": "off", "false": "off", "no": "off"}.get(v, v)
    if v not in SHARD_SETTINGS:
        raise ValueError(f"{SHARD_ENV}={src!r}: expected auto, envs or off (1/0)")
    return v


def local_mesh():
    """The 1-D batch mesh over this process's devices."""
    return batch_mesh(jax.local_devices())


def choose_batch_axis(points: int, seeds: int, envs: int = None, ndev: int = None):
    """Which axis of a ``(grid point, seed)`` batch of runs (each stepping ``envs`` envs) to split
    over ``ndev`` devices (default: the local device count): ``"seeds"`` when ``ndev`` divides it,
    else ``"points"``, else ``"envs"``, else ``None`` (no split, also when ``ndev`` is 1)."""
    ndev = jax.local_device_count() if ndev is None else ndev
    if ndev <= 1:
        return None
    if seeds % ndev == 0:
        return "seeds"
    if points % ndev == 0:
        return "points"
    if envs and envs % ndev == 0:
        return "envs"
    return None


def shard_over_envs(step, mesh):
    """``step(keys, state, action, params)`` (vmapped over the envs: leading axis of the first
    three arguments) with the envs split over ``mesh`` and the results gathered back on every
    device; an env count that does not divide evenly runs unsplit. Usable under ``vmap``/``jit``."""
    ndev = mesh.devices.size
    spec = P(AXIS)

    def body(keys, state, action, params):
        out = step(keys, state, action, params)
        return jax.tree.map(lambda x: jax.lax.all_gather(x, AXIS, tiled=True), out)

    sharded = shard_map_fn(body, mesh, (spec, spec, spec, P()), P())

    def run(keys, state, action, params):
        if ndev <= 1 or jax.tree.leaves(keys)[0].shape[0] % ndev != 0:
            return step(keys, state, action, params)
        return sharded(keys, state, action, params)

    return run
