"""The trace cache: a program stored by one process is used by the next without tracing the
Python again, with the same results; what changes the key; bad entries, host callbacks and the
off switch."""

from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxsoccer.algos.compiled import Compiled
from jaxsoccer.util import trace_cache


class Pair(NamedTuple):
    a: jax.Array
    b: jax.Array


@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.delenv("JAXSOCCER_TRACE_CACHE", raising=False)
    d = trace_cache.enable(str(tmp_path / "traces"))
    assert d == str(tmp_path / "traces")
    yield tmp_path / "traces"
    trace_cache.disable()


def _counting():
    calls = []

    def fn(x, p, scale):
        calls.append(1)  # runs once per trace
        y = jnp.sin(x) * scale + p.a.sum()
        return {"y": y, "pair": Pair(p.b * 2, jnp.cumsum(x))}

    return fn, calls


def _args():
    x = jnp.linspace(0.0, 3.0, 11)
    return x, Pair(jnp.arange(4.0), jnp.ones((2, 3), jnp.int32)), 1.5  # a weakly typed scalar


def _assert_same(u, v):
    lu, tu = jax.tree_util.tree_flatten(u)
    lv, tv = jax.tree_util.tree_flatten(v)
    assert tu == tv
    for a, b in zip(lu, lv):
        assert a.dtype == b.dtype and a.shape == b.shape
        np.testing.assert_array_equal(np.asarray(a), np.asarray(b))


def test_a_stored_program_is_used_without_tracing_and_gives_the_same_results(cache):
    args = _args()
    want = jax.jit(_counting()[0])(*args)
    fn, calls = _counting()
    first = trace_cache.jit(fn, args, key="test.fn")(*args)
    assert len(calls) == 1 and len(list(cache.glob("*.trace"))) == 1
    _assert_same(first, want)
    again, calls2 = _counting()  # as a new process would: a new function object, the same key
    second = trace_cache.jit(again, args, key="test.fn")(*args)
    assert calls2 == [], "the stored program was traced again"
    _assert_same(second, want)
    # jit options travel: donation of the first argument
    donated = trace_cache.jit(again, args, key="test.fn", donate_argnums=(0,))
    _assert_same(donated(jnp.linspace(0.0, 3.0, 11), *args[1:]), want)


def test_the_key_covers_name_signature_options_and_source(cache, monkeypatch):
    args = _args()
    base = trace_cache.entry_key("k", args)
    assert trace_cache.entry_key("k", args) == base
    assert trace_cache.entry_key("other", args) != base
    assert trace_cache.entry_key("k", (jnp.linspace(0.0, 3.0, 12),) + args[1:]) != base  # shape
    assert trace_cache.entry_key("k", (args[0].astype(jnp.float16),) + args[1:]) != base  # dtype
    assert trace_cache.entry_key("k", args[:2] + (jnp.asarray(1.5),)) != base  # weak type
    assert trace_cache.entry_key("k", (args[0], tuple(args[1]), args[2])) != base  # tree structure
    assert trace_cache.entry_key("k", args, {"donate_argnums": (0,)}) != base
    monkeypatch.setenv("JAXSOCCER_SOME_SETTING", "1")
    assert trace_cache.entry_key("k", args) != base
    monkeypatch.delenv("JAXSOCCER_SOME_SETTING")
    monkeypatch.setitem(trace_cache._state, "fingerprint", "an edited package")
    assert trace_cache.entry_key("k", args) != base
    with pytest.raises(ValueError, match="memory address"):
        trace_cache.jit(lambda x: x, (args[0],), key=f"{object()!r}")


def test_an_unreadable_entry_is_ignored_and_rewritten(cache):
    args = _args()
    fn, calls = _counting()
    trace_cache.jit(fn, args, key="test.bad")(*args)
    (entry,) = cache.glob("*.trace")
    entry.write_bytes(entry.read_bytes()[:100])  # truncated
    fn2, calls2 = _counting()
    _assert_same(trace_cache.jit(fn2, args, key="test.bad")(*args), jax.jit(_counting()[0])(*args))
    assert len(calls2) == 1
    fn3, calls3 = _counting()
    trace_cache.jit(fn3, args, key="test.bad")(*args)
    assert calls3 == [], "the rewritten entry was not used"
    assert not list(cache.glob(".tmp-*")), "a temporary file was left behind"


def test_a_host_callback_is_traced_as_usual_and_not_exported_again(cache, capsys):
    calls = []

    def make():  # a new function object each time, as in a new process
        def fn(x):
            calls.append(1)
            return jax.pure_callback(lambda v: np.asarray(v) * 2, jax.ShapeDtypeStruct(x.shape, x.dtype), x) + 1.0

        return fn

    x = jnp.arange(3.0)
    np.testing.assert_array_equal(trace_cache.jit(make(), (x,), key="test.cb")(x), [1.0, 3.0, 5.0])
    assert "traced in every process" in capsys.readouterr().err
    n = len(calls)
    np.testing.assert_array_equal(trace_cache.jit(make(), (x,), key="test.cb")(x), [1.0, 3.0, 5.0])
    assert len(calls) == n + 1  # plain jit: one trace, no second export attempt
    assert capsys.readouterr().err == ""


def test_off_switch(tmp_path, monkeypatch):
    for off in ("0", "off", "False", "no"):
        monkeypatch.setenv("JAXSOCCER_TRACE_CACHE", off)
        assert trace_cache.enable(str(tmp_path / "t")) is None
        assert trace_cache.directory() is None
    fn, calls = _counting()
    args = _args()
    trace_cache.jit(fn, args, key="test.off")(*args)
    assert not (tmp_path / "t").exists() and len(calls) == 1


def test_compiled_programs_with_a_cache_key_use_the_cache(cache):
    args = _args()
    want = jax.jit(_counting()[0])(*args)
    for n in (1, 0):  # the first builds the entry, the second (a new Compiled) only loads it
        fn, calls = _counting()
        f = Compiled(fn, label="t", cache_key="test.compiled")
        _assert_same(f(*args), want)
        assert len(calls) == n and f.compiled_count() == 1


def test_an_error_in_the_function_is_raised_and_leaves_no_entry(cache):
    def broken(x):
        return x @ jnp.ones((5, 2))  # (3,) @ (5, 2): a shape error

    x = jnp.arange(3.0)
    with pytest.raises(TypeError):
        trace_cache.jit(broken, (x,), key="test.broken")
    assert not list(cache.iterdir())


def test_a_training_loop_loaded_from_the_cache_runs_as_the_traced_one(cache, monkeypatch):
    """The probe config's two seeds split over the devices where there are two (shard_map):
    init and one chunk, traced, then from the cache (no export allowed), then plain jit."""
    import os

    from jaxsoccer.algos.config import load_config
    from jaxsoccer.algos.loop import make_train
    from jaxsoccer.evaluate import seed_keys

    cfg = load_config(os.path.join(os.path.dirname(__file__), "..", "configs", "smoke_probe.yaml"))
    tr = make_train(cfg)
    points, hp = tr.grid()
    keys = seed_keys(cfg.train.seed, cfg.train.seeds, len(points))
    kept = dict(tr._jit_cache)

    def run():
        tr._jit_cache.clear()  # new Compiled programs, as in a new process
        runner = tr.batched("init")(keys, hp, tr.env_params)
        return tr.batched("chunk")(runner, hp, tr.env_params)

    try:
        traced = run()
        assert len(list(cache.glob("*.trace"))) == 2
        monkeypatch.setattr(trace_cache, "_export", lambda *a: pytest.fail("traced again"))
        loaded = run()
        trace_cache.disable()
        plain = run()
    finally:
        tr._jit_cache.clear()
        tr._jit_cache.update(kept)
    _assert_same(loaded, traced)
    _assert_same(plain, traced)


def test_the_key_follows_the_source_of_registered_code(cache, tmp_path, monkeypatch):
    """An edit of a registered hook's module (or of the function's own file) changes the key;
    something registered without a source file turns the cache off."""
    from jaxsoccer.util.imports import import_modules

    mod = tmp_path / "my_hooks_for_the_trace_cache.py"
    mod.write_text("def bonus(prev_state, state, status, params):\n    return 1.0\n")
    monkeypatch.setattr(trace_cache, "_SOURCES", set())
    args = _args()
    before = trace_cache.entry_key("k", args)
    import_modules([str(mod)])
    imported = trace_cache.entry_key("k", args)
    assert imported != before
    mod.write_text("def bonus(prev_state, state, status, params):\n    return 2.0\n")
    assert trace_cache.entry_key("k", args) != imported
    fn, _ = _counting()
    assert trace_cache.entry_key("k", args, fn=fn) != trace_cache.entry_key("k", args)  # this file

    monkeypatch.setitem(trace_cache._state, "untracked", None)
    namespace = {}
    exec("def made_up(x):\n    return x + 1\n", namespace)
    trace_cache.depends_on(namespace["made_up"])
    fn, calls = _counting()
    trace_cache.jit(fn, args, key="test.untracked")(*args)
    assert not list(cache.glob("*.trace")) and len(calls) == 1


def test_cached_builds_one_program_per_signature_at_first_call(cache):
    fn, calls = _counting()
    f = trace_cache.cached(fn, key="test.cached")
    args = _args()
    want = jax.jit(_counting()[0])(*args)
    _assert_same(f(*args), want)
    _assert_same(f(*args), want)
    assert len(calls) == 1
    longer = (jnp.linspace(0.0, 3.0, 12),) + args[1:]
    f(*longer)
    assert len(calls) == 2 and len(list(cache.glob("*.trace"))) == 2
    fn2, calls2 = _counting()
    _assert_same(trace_cache.cached(fn2, key="test.cached")(*args), want)  # a new process: loaded
    assert calls2 == []
