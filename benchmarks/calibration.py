"""Side-by-side calibration workloads, timed in the same process and device configuration as
jaxsoccer's benchmarks so that ratios stay meaningful on a shared, drifting machine:

* the point-mass reference toy (``shared/bench/pointmass_toy.py``: 1 ball + 4 point players, a fixed
  known workload) on one device and split over all local devices (``shard_map``);
* gymnax's CartPole with random actions (only when the optional ``calib`` extra is installed;
  skipped with a note otherwise -- gymnax pins gymnasium < 1.4 and jax < 0.12);
* the NumPy / pure-Python calibration figures of ``shared/bench/calib.py``.

    python -m benchmarks.calibration [--quick]

Results: benchmarks/results/calibration.json.
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import sys

import jax

import jaxsoccer  # noqa: F401  (device split)
from benchmarks.common import machine_info, rate, time_compiled, write_json

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BENCH_DIRS = [os.environ.get("JAXSOCCER_BENCH_DIR", ""), os.path.join(ROOT, "..", "shared", "bench")]


def _load(name):
    for d in BENCH_DIRS:
        path = os.path.join(d, f"{name}.py") if d else ""
        if path and os.path.exists(path):
            if d not in sys.path:
                sys.path.insert(0, d)
            spec = importlib.util.spec_from_file_location(name, path)
            mod = importlib.util.module_from_spec(spec)
            spec.loader.exec_module(mod)
            return mod
    return None


def toy_rates(B, T):
    """{'1 device': rate, 'N devices': rate} for the point-mass toy, or None when it is absent."""
    toy = _load("pointmass_toy")
    if toy is None:
        return None
    _, make_run = toy.jax_impl()
    out = {}
    t = time_compiled(jax.jit(make_run(B, T)), jax.random.PRNGKey(0))
    out["1 device"] = dict(rate(B * T, t), compile_s=t["compile_s"])
    ndev = jax.local_device_count()
    if ndev > 1 and B % ndev == 0:
        from jax.sharding import PartitionSpec as P

        from jaxsoccer.util.parallel import _shard_map, batch_mesh

        local = make_run(B // ndev, T)
        fn = jax.jit(_shard_map()(lambda k: local(k[0])[None], mesh=batch_mesh(), in_specs=P("batch"), out_specs=P("batch"), check_vma=False))
        keys = jax.random.split(jax.random.PRNGKey(0), ndev)
        t = time_compiled(fn, keys)
        out[f"{ndev} devices"] = dict(rate(B * T, t), compile_s=t["compile_s"])
    return out


def cartpole_rate(B, T):
    try:
        import gymnax
    except ImportError:
        return {"skipped": "gymnax not installed (optional extra: pip install -e '.[calib]')"}
    env, params = gymnax.make("CartPole-v1")

    def run(key):
        keys = jax.random.split(key, B)
        obs, st = jax.vmap(env.reset, in_axes=(0, None))(keys, params)

        def body(c, _):
            st, key = c
            key, ka, ks = jax.random.split(key, 3)
            a = jax.random.randint(ka, (B,), 0, 2)
            obs, st, r, d, _ = jax.vmap(env.step, in_axes=(0, 0, 0, None))(jax.random.split(ks, B), st, a, params)
            return (st, key), r.sum()

        _, rs = jax.lax.scan(body, (st, key), None, length=T)
        return rs.sum()

    t = time_compiled(jax.jit(run), jax.random.PRNGKey(0))
    return dict(rate(B * T, t), compile_s=t["compile_s"])


def main(argv=None):
    ap = argparse.ArgumentParser(allow_abbrev=False)
    ap.add_argument("--quick", action="store_true")
    a = ap.parse_args(argv)
    B, T = (8192, 200) if a.quick else (8192, 1000)
    calib = _load("calib")
    res = {"batch": B, "steps": T}
    res["calib"] = calib.calib() if calib is not None else None
    res["pointmass_toy"] = toy_rates(B, T)
    res["gymnax_cartpole"] = cartpole_rate(B, T)
    for k, v in res.items():
        print(k, v, flush=True)
    path = write_json("calibration_quick.json" if a.quick else "calibration.json", {"benchmark": "calibration", "machine": machine_info(), "results": res})
    print("wrote", path)
    return res


if __name__ == "__main__":
    main()
