"""The wire format between :mod:`jaxsoccer.hfo.server` and the agents' :class:`~jaxsoccer.hfo.facade.HFOEnvironment`.

One JSON object per line over a local TCP socket. The agent opens with ``{"op": "connect",
"feature_set", "team", "goalie"}``; the server answers ``{"op": "welcome", "unum", "teammates",
"opponents", "state_size"}`` or ``{"op": "error", "message"}``. From then on the server sends one
``{"op": "state", "features", "status", "on_ball", "hear"}`` per cycle and waits for every
agent's ``{"op": "act", "action", "params", "say"}`` before it steps the game (HFO's synchronous
mode). After the last trial (``--trials`` / ``--frames``), or when an agent quits or drops, the
answer to ``act`` is a state with status SERVER_DOWN and the server closes the connection.
"""

from __future__ import annotations

import json
import os
import socket
import time

DEFAULT_PORT = 6000  # HFO's agent port
LOW_LEVEL_FEATURE_SET, HIGH_LEVEL_FEATURE_SET = 0, 1
NUM_HFO_ACTIONS = 20  # HFO's action ids 0..19 (jaxsoccer's extra ids are not on the wire)
SERVER_DOWN = 5  # HFO's status after the last trial
SERVER_COMMAND = "python -m jaxsoccer.hfo_server"
CONNECT_WAIT_ENV = "JAXSOCCER_HFO_CONNECT_WAIT"  # seconds an agent retries a refused connection
DEFAULT_CONNECT_WAIT = 20.0


class Channel:
    """One agent's connection: JSON lines in both directions."""

    def __init__(self, sock: socket.socket):
        self.sock = sock
        self._file = sock.makefile("rb")

    def send(self, msg: dict) -> None:
        self.sock.sendall((json.dumps(msg, separators=(",", ":")) + "\n").encode())

    def recv(self):
        """The next message, or None when the other side closed the connection."""
        try:
            line = self._file.readline()
        except (ConnectionError, OSError):
            return None
        if not line:
            return None
        try:
            msg = json.loads(line)
        except json.JSONDecodeError:
            return None
        return msg if isinstance(msg, dict) else None

    def close(self) -> None:
        for f in (self._file.close, lambda: self.sock.shutdown(socket.SHUT_RDWR), self.sock.close):
            try:
                f()
            except OSError:
                pass


def connect_wait() -> float:
    raw = os.environ.get(CONNECT_WAIT_ENV, "")
    try:
        return max(0.0, float(raw)) if raw else DEFAULT_CONNECT_WAIT
    except ValueError:
        raise ValueError(f"{CONNECT_WAIT_ENV}={raw!r} must be a number of seconds") from None


def open_channel(addr: str, port: int) -> Channel:
    """Connect to a server, retrying a refused connection for :func:`connect_wait` seconds (an
    agent is usually started while the server is still starting, as with HFO's launcher)."""
    deadline = time.monotonic() + connect_wait()
    while True:
        try:
            return Channel(socket.create_connection((addr, int(port)), timeout=None))
        except (ConnectionRefusedError, FileNotFoundError, socket.gaierror) as e:
            if time.monotonic() >= deadline:
                raise ConnectionError(
                    f"no jaxsoccer HFO server listens on {addr}:{port} ({e.__class__.__name__}); start one first, with HFO's "
                    f"launcher flags, e.g. `{SERVER_COMMAND} --offense-agents 1 --defense-npcs 1 --trials 20 --port {port}` "
                    f"(or pass a scenario, HFOEnvironment('1v1'), to play in this process)"
                ) from None
            time.sleep(0.2)
