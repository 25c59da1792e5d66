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
"""
from __future__ import annotations

import os
import warnings

import jax
import numpy as np

AXIS = "batch"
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
    from jax.sharding import Mesh

    devs = jax.devices() if devices is None else list(devices)
    return Mesh(np.array(devs), (AXIS,))


def _shard_map():
    if hasattr(jax, "shard_map"):
        return jax.shard_map
    from jax.experimental.shard_map import shard_map  # older jax

    return shard_map


def shard_batched(fn, mesh=None, *, out_batched=True):
    """Run ``fn`` (a function of batched arrays: every input leaf has the batch as its leading axis)
    with the batch split over the devices of ``mesh``; a batch that does not divide evenly runs
    unsplit. ``out_batched=False`` for outputs that are reductions: then ``fn``'s outputs are
    summed over devices (``psum``). Returns a jitted function."""
    from jax.sharding import PartitionSpec as P

    mesh = batch_mesh() if mesh is None else mesh
    ndev = mesh.devices.size
    sm = _shard_map()
    spec = P(AXIS)

    def body(*args):
        out = fn(*args)
        if out_batched:
            return out
        return jax.tree.map(lambda x: jax.lax.psum(x, AXIS), out)

    out_spec = spec if out_batched else P()
    try:
        sharded = sm(body, mesh=mesh, in_specs=spec, out_specs=out_spec, check_vma=False)
    except TypeError:  # older jax: check_rep
        sharded = sm(body, mesh=mesh, in_specs=spec, out_specs=out_spec, check_rep=False)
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
