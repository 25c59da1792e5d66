"""What the CLIs' progress output and results files say about time and code: the ETA from the
timed chunks, the compile clock, the ticker, the provenance fields."""

import re
import time

import jax
import jax.numpy as jnp

from jaxsoccer.train import _clock_text, eta_seconds
from jaxsoccer.util.progress import CompileClock, Ticker
from jaxsoccer.util.provenance import code_version


def test_eta_uses_the_timed_chunks_only():
    assert eta_seconds([], 5) is None  # only the first (compiling) chunk has run
    assert eta_seconds([2.0, 4.0, 3.0], 10) == 30.0  # the median chunk time x chunks left
    assert eta_seconds([2.0], 0) == 0.0
    assert _clock_text(75) == "1:15" and _clock_text(3725) == "1:02:05"


def test_compile_clock_counts_a_fresh_compile_and_not_a_cached_call():
    f = jax.jit(lambda x: jnp.sin(x) * 3.0 + jnp.cos(x) ** 2)
    x = jnp.arange(7.0)
    with CompileClock() as clock:
        jax.block_until_ready(f(x))
    assert clock.seconds > 0
    with CompileClock() as again:
        jax.block_until_ready(f(x))  # already compiled: nothing to report
    assert again.seconds == 0


def test_ticker_updates_the_text_while_a_call_blocks():
    seen = []
    with Ticker(seen.append, "compiling + first chunk", period_s=0.05):
        time.sleep(0.3)
    assert len(seen) >= 3 and all(s.startswith("compiling + first chunk ") and s.endswith(" s") for s in seen)
    n = len(seen)
    time.sleep(0.15)
    assert len(seen) == n  # stopped with the context


def test_code_version_names_the_package_and_commit():
    v = code_version()
    assert v["jaxsoccer_version"] is None or re.fullmatch(r"\d+\.\d+\.\d+.*", v["jaxsoccer_version"])
    assert v["git_commit"] is None or re.fullmatch(r"[0-9a-f]{40}(\+dirty)?", v["git_commit"])
