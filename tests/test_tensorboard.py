"""TensorBoard logging of the training CLI: the metrics.csv scalars as events when tensorboardX
is installed (one event folder per grid point and seed), one info line and nothing else when not."""

import glob
import os
import struct
import sys

os.environ.setdefault("JAXSOCCER_XLA_OPT_LEVEL", "1")  # faster XLA compiles for the test suite

import pytest

from jaxsoccer import train

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))


def _scalars(folder):
    """{tag: [(step, value), ...]} from the TFRecord event files of one folder."""
    from tensorboardX.proto import event_pb2

    out = {}
    for path in sorted(glob.glob(os.path.join(folder, "events.out.tfevents.*"))):
        data = open(path, "rb").read()
        i = 0
        while i < len(data):
            (n,) = struct.unpack("<Q", data[i : i + 8])
            ev = event_pb2.Event.FromString(data[i + 12 : i + 12 + n])
            i += 12 + n + 4
            for v in ev.summary.value:
                out.setdefault(v.tag, []).append((ev.step, v.simple_value))
    return out


def test_training_writes_tensorboard_events(tmp_path):
    pytest.importorskip("tensorboardX")
    out = str(tmp_path / "run")
    assert train.main(["--config", os.path.join(ROOT, "configs", "smoke_probe.yaml"), "--out", out, "--no-progress", "--set", "train.eval_episodes=8"]) == 0
    assert sorted(os.listdir(os.path.join(out, "tensorboard"))) == ["p0_s0", "p0_s1"]  # 2 seeds
    rows = train.read_metrics_csv(os.path.join(out, "metrics.csv"), 10**9)
    for s in (0, 1):
        sc = _scalars(os.path.join(out, "tensorboard", f"p0_s{s}"))
        assert {"goal_rate", "episode_return", "loss", "epsilon", "status_GOAL"} <= set(sc)
        mine = [r for r in rows if r["seed"] == s]
        assert [st for st, _ in sc["goal_rate"]] == [r["env_steps"] for r in mine] == [800, 1600, 2400]
        assert [v for _, v in sc["goal_rate"]] == pytest.approx([r["goal_rate"] for r in mine], rel=1e-6)


def test_without_tensorboardx_one_info_line(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "tensorboardX", None)  # import fails as if not installed
    lines = []
    tb = train.TensorBoardLog(str(tmp_path / "tb"), None, lines.append)
    tb.write([{"point": 0, "seed": 0, "chunk": 0, "env_steps": 10, "goal_rate": 0.5}])
    tb.close()
    assert len(lines) == 1 and "tensorboardX" in lines[0] and lines[0].startswith("info:")
    assert not os.path.exists(tmp_path / "tb")
