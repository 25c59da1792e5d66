"""The renderer and ``python -m jaxsoccer.viz``: frames show what they should, GIFs are written
atomically with more than one frame, ``--scenario`` and ``--run`` both work, and a run of a
probe MDP (no pitch) is refused with a clear message."""

import json
import os

os.environ.setdefault("JAXSOCCER_XLA_OPT_LEVEL", "1")  # faster XLA compiles for the test suite

import numpy as np
import pytest
from PIL import Image

from jaxsoccer import physics as ph
from jaxsoccer import viz
from jaxsoccer.game.state import GOAL
from jaxsoccer.render import frame as render

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))


def _px(x, y):
    """World metres -> (row, col) of a frame at scale 1."""
    cx, cy = render._xy(x, y)
    return int(round(cy / render.SS)), int(round(cx / render.SS))


def _near(a, b, tol=40):
    return np.all(np.abs(np.asarray(a, int) - np.asarray(b, int)) <= tol)


def test_render_state_draws_teams_ball_lines_and_status():
    w = ph.new_world(3, side=np.array([1, -1, -1]), unum=np.array([11, 1, 2]), goalie=np.array([False, True, False]))
    w = ph.place(w, np.array([[20.0, -10.0], [50.0, 0.0], [35.0, 12.0]]), ball_pos=np.array([30.0, 20.0]))
    img = render.render_state(w, status=GOAL, score=(1, 1), text="test")
    h, wd = render.frame_size()
    assert img.shape == (h, wd, 3) and img.dtype == np.uint8
    # (body angles 0: the needle points along +x from the centre; sample the disc below it)
    assert _near(img[_px(20.0, -10.0 + 0.35)], render.OFFENSE)
    assert _near(img[_px(50.0, 0.0 + 0.35)], render.GOALIE)
    assert _near(img[_px(35.0, 12.0 + 0.35)], render.DEFENSE)
    assert _near(img[_px(20.0 + 0.9, -10.0)], (15, 15, 15))  # the body-direction needle
    assert _near(img[_px(30.0, 20.0)], render.BALL, 30)
    assert _near(img[_px(52.5, 30.0)], render.LINE, 30)  # goal line
    assert _near(img[_px(10.0, -34.0)], render.LINE, 30)  # touch line
    (r0, c0), (r1, c1) = _px(52.6, -7.0), _px(54.4, 7.0)
    goal = img[r0:r1, c0:c1].astype(int)
    (r2, c2), (r3, c3) = _px(52.6, 12.0), _px(54.4, 26.0)
    assert goal.mean() > img[r2:r3, c2:c3].astype(int).mean() + 20  # the net: brighter than the grass beside it
    bar = img[h - render.BAR :]
    assert (np.abs(bar.astype(int) - render.STATUS_COLOURS[GOAL]).sum(-1) < 30).any()  # the Goal status, green
    assert render.render_state(w, scale=0.5).shape == (*render.frame_size(0.5), 3)
    with pytest.raises(ValueError, match="one game"):
        render.render_state(w.replace(pos=np.zeros((2, 3, 2))))


def test_render_episode_is_atomic(tmp_path, monkeypatch):
    frames = [np.full((20, 30, 3), i * 40, np.uint8) for i in range(3)]
    path = str(tmp_path / "a.gif")
    render.render_episode(frames, path, fps=5)
    with Image.open(path) as im:
        assert im.n_frames == 3

    def boom(*a, **k):
        raise RuntimeError("disk full")

    monkeypatch.setattr(render, "_write_gif", boom)
    with pytest.raises(RuntimeError):
        render.render_episode(frames, str(tmp_path / "b.gif"))
    assert sorted(os.listdir(tmp_path)) == ["a.gif"]  # no partial file, no temp file
    with pytest.raises(ValueError, match="gif or .mp4"):
        render.render_episode(frames, str(tmp_path / "c.avi"))


def _gif_frames(path):
    with Image.open(path) as im:
        return im.n_frames, im.size


def test_viz_scenario_writes_a_gif(tmp_path, capsys):
    out = str(tmp_path / "npc.gif")
    rc = viz.main(["--scenario", "1v0", "--policy", "npc", "--out", out, "--max-steps", "25", "--hold", "0.3", "--scale", "0.5"])
    assert rc == 0
    n, size = _gif_frames(out)
    h, w = render.frame_size(0.5)
    assert n > 1 and size == (w, h)
    assert os.listdir(tmp_path) == ["npc.gif"]  # written atomically: no temp file left
    assert "wrote" in capsys.readouterr().err
    assert viz.main(["--scenario", "1v0", "--out", str(tmp_path / "x.png")]) == 2
    assert viz.main(["--scenario", "1v0", "--policy", "greedy", "--out", out]) == 2


def _fake_run(config, out, sets=()):
    """A run folder as python -m jaxsoccer.train leaves it (policy.msgpack + policy.json), with
    zero-filled (untrained) parameters, so that --run is tested without a training run."""
    from jaxsoccer.algos import config as C
    from jaxsoccer.algos.loop import make_train
    from jaxsoccer.evaluate import policy_template
    from jaxsoccer.util import checkpoint

    cfg = C.load_config(os.path.join(ROOT, "configs", config), list(sets))
    trainer = make_train(cfg)
    points, _ = trainer.grid()
    os.makedirs(out, exist_ok=True)
    checkpoint.save(os.path.join(out, "policy.msgpack"), policy_template(trainer, len(points), cfg.train.seeds))
    meta = {"format": "jaxsoccer-policy-1", "learner": cfg.algo.name, "config": C.to_dict(cfg), "grid_points": points, "seeds": cfg.train.seeds}
    with open(os.path.join(out, "policy.json"), "w") as fh:
        json.dump(meta, fh)
    return out


def test_viz_run_plays_the_runs_policy(tmp_path):
    run = _fake_run("smoke.yaml", str(tmp_path / "run"))
    out = str(tmp_path / "run.gif")
    assert viz.main(["--run", run, "--out", out, "--max-steps", "20", "--hold", "0", "--scale", "0.5"]) == 0
    assert _gif_frames(out)[0] > 1
    assert viz.main(["--run", run, "--out", out, "--policy-seed", "5"]) == 2  # the run has 1 seed
    assert viz.main(["--run", run, "--out", out, "--set", "frames_per_trial=10"]) == 2


def test_viz_run_of_a_probe_mdp_is_refused(tmp_path, capsys):
    run = _fake_run("smoke_probe.yaml", str(tmp_path / "probe"))
    assert viz.main(["--run", run, "--out", str(tmp_path / "p.gif")]) == 2
    err = capsys.readouterr().err
    assert "not a soccer game" in err and "configs/smoke.yaml" in err
    assert not os.path.exists(tmp_path / "p.gif")
    assert viz.main(["--run", str(tmp_path / "nothing"), "--out", str(tmp_path / "p.gif")]) == 2


@pytest.mark.slow
def test_viz_run_of_a_real_training_run(tmp_path):
    from jaxsoccer import train

    run = str(tmp_path / "run")
    sets = [
        "train.total_env_steps=256",
        "train.chunk_env_steps=128",
        "train.num_envs=4",
        "algo.learning_starts=64",
        "train.eval_episodes=2",
        "train.eval_max_steps=50",
    ]
    assert train.main(["--config", os.path.join(ROOT, "configs", "smoke.yaml"), "--out", run, "--no-progress"] + [a for s in sets for a in ("--set", s)]) == 0
    out = str(tmp_path / "run.gif")
    assert viz.main(["--run", run, "--out", out, "--max-steps", "30", "--episodes", "2", "--scale", "0.5"]) == 0
    assert _gif_frames(out)[0] > 1
