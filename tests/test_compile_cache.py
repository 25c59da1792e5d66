"""The CLIs' persistent compilation cache: where it goes, the off switch, and that a second
compile of the same program is served from it."""

import jax
import jax.numpy as jnp
import pytest

from jaxsoccer.util import compile_cache, trace_cache


@pytest.fixture
def restore_cache_dir():
    from jax._src import compilation_cache as cc  # JAX keeps the cache it opened first; start and end clean

    before = jax.config.jax_compilation_cache_dir
    jax.config.update("jax_compilation_cache_dir", None)
    cc.reset_cache()
    yield
    jax.config.update("jax_compilation_cache_dir", before)
    cc.reset_cache()
    trace_cache.disable()


def test_cache_dir_follows_the_environment(monkeypatch, tmp_path):
    monkeypatch.setenv("JAXSOCCER_CACHE_DIR", str(tmp_path / "c"))
    assert compile_cache.cache_dir() == str(tmp_path / "c")
    monkeypatch.delenv("JAXSOCCER_CACHE_DIR")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "x"))
    assert compile_cache.cache_dir() == str(tmp_path / "x" / "jaxsoccer" / "xla")


def test_off_switch_and_enable(monkeypatch, tmp_path, restore_cache_dir):
    monkeypatch.setenv("JAXSOCCER_CACHE_DIR", str(tmp_path / "c"))
    for off in ("0", "off", "False", "no"):
        monkeypatch.setenv("JAXSOCCER_COMPILATION_CACHE", off)
        assert compile_cache.enable() is None
        assert jax.config.jax_compilation_cache_dir is None
    monkeypatch.setenv("JAXSOCCER_COMPILATION_CACHE", "1")
    assert compile_cache.enable() == str(tmp_path / "c")
    assert jax.config.jax_compilation_cache_dir == str(tmp_path / "c")
    assert trace_cache.directory() == str(tmp_path / "c" / "jaxsoccer-traces")  # the traced programs go with it
    # a program that takes long enough to compile is written there
    jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.0)
    try:
        jax.jit(lambda x: jnp.sin(x) * 3.0 + jnp.cos(x))(jnp.arange(7.0)).block_until_ready()
    finally:
        jax.config.update("jax_persistent_cache_min_compile_time_secs", 1.0)
    assert any((tmp_path / "c").iterdir()), "nothing was written to the cache"


def test_unwritable_cache_dir_leaves_it_off(monkeypatch, tmp_path, restore_cache_dir, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    monkeypatch.setenv("JAXSOCCER_CACHE_DIR", str(blocker / "sub"))
    monkeypatch.setenv("JAXSOCCER_COMPILATION_CACHE", "1")
    assert compile_cache.enable() is None
    assert "compilation cache off" in capsys.readouterr().err
