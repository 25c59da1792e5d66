"""What the progress bars show while a long call runs: the seconds XLA spent compiling (from JAX's
own compile events) and a ticker that keeps a bar's text alive during a call that blocks."""

from __future__ import annotations

import threading
import time
from typing import Callable, Optional

import jax.monitoring

# the compile stages JAX reports (jax._src.dispatch): tracing, lowering to MLIR, XLA's compile
COMPILE_EVENTS = (
    "/jax/core/compile/jaxpr_trace_duration",
    "/jax/core/compile/jaxpr_to_mlir_module_duration",
    "/jax/core/compile/backend_compile_duration",
)


class CompileClock:
    """Seconds spent compiling (tracing + lowering + XLA) while the context is open, summed over
    every program compiled in it (``seconds``), in any thread or (``this_thread_only``) in the
    thread that made the clock; a program read from the persistent compilation cache counts only
    its tracing and lowering."""

    def __init__(self, this_thread_only: bool = False):
        self.seconds = 0.0
        self._lock = threading.Lock()
        # JAX reports a compile in the thread that compiles: ``this_thread_only`` leaves out the
        # programs another thread compiles meanwhile (the evaluation compiled ahead of time)
        self._thread = threading.get_ident() if this_thread_only else None

    def _listen(self, event: str, duration: float, **_kw) -> None:
        if event in COMPILE_EVENTS and (self._thread is None or threading.get_ident() == self._thread):
            with self._lock:
                self.seconds += float(duration)

    def __enter__(self) -> "CompileClock":
        jax.monitoring.register_event_duration_secs_listener(self._listen)
        return self

    def __exit__(self, *exc) -> None:
        try:
            jax.monitoring.unregister_event_duration_listener(self._listen)
        except (AssertionError, ValueError):  # already gone (jax clears listeners in some tests)
            pass


class Ticker:
    """While open, calls ``show(text)`` about once a second with ``f"{label} {elapsed:.0f} s"`` (and
    the compile seconds so far when a :class:`CompileClock` is given): the text a tqdm bar shows
    during one blocking call (a compile, an evaluation) that tqdm itself cannot see progress in."""

    def __init__(self, show: Callable[[str], None], label: str, clock: Optional[CompileClock] = None, period_s: float = 1.0):
        self._show, self._label, self._clock, self._period = show, label, clock, period_s
        self._stop = threading.Event()
        self._thread: Optional[threading.Thread] = None
        self._t0 = 0.0

    def text(self) -> str:
        s = f"{self._label} {time.perf_counter() - self._t0:.0f} s"
        if self._clock is not None and self._clock.seconds > 0:
            s += f" (compiling {self._clock.seconds:.0f} s of it)"
        return s

    def _run(self) -> None:
        while not self._stop.wait(self._period):
            self._show(self.text())

    def __enter__(self) -> "Ticker":
        self._t0 = time.perf_counter()
        self._show(self.text())
        self._thread = threading.Thread(target=self._run, name="jaxsoccer-ticker", daemon=True)
        self._thread.start()
        return self

    def __exit__(self, *exc) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join()
