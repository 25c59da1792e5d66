"""Training CLI: ``python -m jaxsoccer.train --config configs/NAME.yaml [--set k=v ...] [--seeds N] [--out DIR]``.

Drives the compiled chunk function of :func:`jaxsoccer.algos.loop.make_train` from Python (all
seeds and sweep points in one vmapped call per chunk), with a tqdm progress bar showing the
exploring policy's live goal rate (epsilon-greedy or noisy: the greedy rate comes from the
evaluation), how long the first chunk has been compiling, and an ETA from the later chunks' times,
then a bar for the evaluation; it writes into ``DIR``:

* ``config.yaml``: the resolved config (after ``--set`` / ``--seeds``);
* ``metrics.csv``: one row per (grid point, seed, chunk);
* ``checkpoints/latest.msgpack``: runner state every ``train.checkpoint_every`` chunks (resume);
* ``policy.msgpack`` + ``policy.json``: final policy parameters (batched over grid point and seed)
  and the config needed to rebuild the network;
* ``eval.json``: greedy evaluation report (see :mod:`jaxsoccer.evaluate`);
* ``learning_curve.png`` and ``run.json`` (status, wall time, throughput): ``wall_time_s`` is this
  session's, ``wall_time_total_s`` adds the earlier sessions of a resumed run up to its checkpoint
  (``metrics.csv``'s ``wall_time`` column counts the same way); ``env_steps_per_s`` is the
  training loop's rate with its compile included, ``steady_env_steps_per_s`` the rate of the
  chunks after the first, ``compile_s`` the seconds JAX reported compiling (tracing, lowering,
  XLA) in the loop, ``first_chunk_s`` the first chunk's call (compile + run), ``eval_s`` the
  evaluation's; ``jaxsoccer_version`` and ``git_commit`` the code that ran;
* ``tensorboard/p<point>_s<seed>/``: the metrics.csv scalars as TensorBoard events against env
  steps, when ``tensorboardX`` is installed (``pip install 'jaxsoccer[tensorboard]'``; without it
  one info line says so): ``tensorboard --logdir DIR/tensorboard``.

Every file is written atomically. A non-empty ``DIR`` is refused unless ``--resume`` (continue from
its checkpoint; the config must match, except budget/evaluation/checkpoint settings) or
``--force`` (replace this tool's files in it). A resumed run gives bit-identical results to an
uninterrupted one.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import re
import shutil
import sys
import time
from typing import Dict, List, Optional

import jax
import numpy as np
from tqdm import tqdm

from jaxsoccer.algos import config as C
from jaxsoccer.algos.hparams import static_key
from jaxsoccer.algos.loop import Trainer, make_train  # noqa: F401  (re-exported: jaxsoccer.train.make_train)
from jaxsoccer.evaluate import EvaluationAhead, evaluate_policy, seed_keys, summary_line, unfinished_warning, write_report, zeros_like_shapes
from jaxsoccer.util import checkpoint, compile_cache
from jaxsoccer.util.memory import MEMORY_SHARE, machine_memory_bytes, tree_bytes
from jaxsoccer.util.progress import CompileClock, Ticker
from jaxsoccer.util.provenance import code_version
from jaxsoccer.util.run_logs import TensorBoardLog, metric_rows, plot_learning_curve, read_metrics_csv, write_metrics_csv

RUN_FILES = ("config.yaml", "metrics.csv", "checkpoints", "policy.msgpack", "policy.json", "eval.json", "learning_curve.png", "run.json", "tensorboard")
# keys that may differ between a checkpointed run and its resumption
RESUMABLE_CHANGES = ("train.total_env_steps", "train.eval_episodes", "train.eval_max_steps", "train.eval_epsilon", "train.checkpoint_every")


class RunDirError(ValueError):
    """The output folder cannot be used as asked (not empty, nothing to resume, config differs)."""


def _flat(d, prefix=""):
    out = {}
    for k, v in d.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict) and k not in ("overrides", "sweep"):
            out.update(_flat(v, key + "."))
        else:
            out[key] = v
    return out


def _config_diff(a: C.Config, b: C.Config) -> List[str]:
    fa, fb = _flat(C.to_dict(a)), _flat(C.to_dict(b))
    return sorted(k for k in set(fa) | set(fb) if fa.get(k) != fb.get(k))


def _written_by_a_run(folder: str, name: str) -> bool:
    """Whether ``name`` inside a run's ``checkpoints/`` or ``tensorboard/`` folder is the run's own."""
    if folder == "checkpoints":
        return name in ("latest.msgpack", "latest.json") or name.startswith(".tmp-")  # the checkpoint and an interrupted write of it
    return re.fullmatch(r"p\d+_s\d+", name) is not None  # tensorboard/p<point>_s<seed>/


def remove_run_files(out: str) -> None:
    """``--force``: remove what a run writes into ``out`` and nothing else (a file of the user's in
    ``checkpoints/`` or ``tensorboard/`` stays, and so does its folder)."""
    for name in RUN_FILES:
        p = os.path.join(out, name)
        if name in ("checkpoints", "tensorboard") and os.path.isdir(p):
            for entry in os.listdir(p):
                if _written_by_a_run(name, entry):
                    q = os.path.join(p, entry)
                    if os.path.isdir(q):
                        shutil.rmtree(q)
                    else:
                        os.unlink(q)
            if not os.listdir(p):
                os.rmdir(p)
        elif os.path.isfile(p):
            os.unlink(p)
    for entry in os.listdir(out) if os.path.isdir(out) else []:
        if entry.startswith(".tmp-"):  # an atomic write of a run file that was interrupted
            os.unlink(os.path.join(out, entry))


def remove_interrupted_writes(out: str) -> List[str]:
    """The temporary files of atomic writes that a killed run left in ``out`` and its
    ``checkpoints/`` folder (``.tmp-*``, never a finished file): removed when the run resumes.
    Returns the paths removed."""
    gone = []
    for folder in (out, os.path.join(out, "checkpoints")):
        for entry in sorted(os.listdir(folder)) if os.path.isdir(folder) else []:
            p = os.path.join(folder, entry)
            if entry.startswith(".tmp-") and os.path.isfile(p):
                os.unlink(p)
                gone.append(p)
    return gone


def prepare_out_dir(out: str, cfg: C.Config, resume: bool, force: bool) -> bool:
    """Check ``out`` against the flags; returns True when a checkpoint should be resumed."""
    if resume and force:
        raise RunDirError("--resume and --force exclude each other")
    exists = os.path.isdir(out)
    if os.path.exists(out) and not exists:
        raise RunDirError(f"output path {out} exists and is not a folder")
    entries = os.listdir(out) if exists else []
    ckpt = os.path.join(out, "checkpoints", "latest.msgpack")
    if resume:
        if not os.path.isfile(ckpt):
            raise RunDirError(f"nothing to resume: {ckpt} does not exist")
        try:
            old = C.load_config(os.path.join(out, "config.yaml"))
        except C.ConfigError as e:
            raise RunDirError(f"cannot resume {out}: its config.yaml is unusable ({e})") from None
        diff = [k for k in _config_diff(old, cfg) if k not in RESUMABLE_CHANGES]
        if diff:
            raise RunDirError(
                f"cannot resume {out}: its config differs in {', '.join(diff)} (only {', '.join(RESUMABLE_CHANGES)} may change); use --force or another --out"
            )
        for p in remove_interrupted_writes(out):
            print(f"removed {p}, the temporary file of an interrupted write", file=sys.stderr)
        return True
    if entries and not force:
        what = "a different run" if os.path.isfile(os.path.join(out, "config.yaml")) else "files"
        try:
            if what != "files" and not _config_diff(C.load_config(os.path.join(out, "config.yaml")), cfg):
                what = "a run of the same config"
        except C.ConfigError:
            pass
        raise RunDirError(
            f"output folder {out} is not empty (it holds {what}); pass --resume to continue its checkpoint, --force to overwrite it, or choose another --out"
        )
    if force:
        remove_run_files(out)
    _make_writable_folder(out)
    return False


def _make_writable_folder(out: str) -> None:
    """Create ``out`` (and its parents) and check that files can be written there, before any work."""
    try:
        os.makedirs(out, exist_ok=True)
    except OSError as e:
        raise RunDirError(f"cannot create the output folder {out!r}: {e.strerror or e}") from None
    if not os.access(out, os.W_OK | os.X_OK):
        raise RunDirError(f"cannot write into the output folder {out!r} (permission denied)")


def _runner_template(trainer: Trainer, keys, hp):
    """The shapes and dtypes of the batched runner state (no allocation)."""
    init = jax.vmap(jax.vmap(trainer.init, (0, None, None)), (0, 0, None))
    return jax.eval_shape(init, keys, hp, trainer.env_params)


def _check_memory(template, what: str = "the training state") -> None:
    """Refuse, before anything is allocated or compiled, a run whose state (replay buffers,
    networks, envs of every seed and grid point: the exact shapes from ``jax.eval_shape``) cannot
    fit in this machine's memory."""
    need = tree_bytes(template)
    have = machine_memory_bytes()
    if have and need > MEMORY_SHARE * have:
        raise ValueError(
            f"{what} needs an estimated {need / 2**30:.1f} GiB, more than {MEMORY_SHARE:.0%} of this machine's {have / 2**30:.1f} GiB; "
            "lower algo.buffer_size, train.num_envs, train.seeds or the sweep's grid points"
        )


def _previous_wall_time(out: str) -> float:
    """Seconds the earlier sessions of a resumed run took up to its last checkpoint (a completed
    session's include its evaluation): ``run.json``'s ``wall_time_total_s`` (written with every
    checkpoint), else the ``wall_time_s`` of a completed session (files from before the total was
    kept), else 0."""
    try:
        with open(os.path.join(out, "run.json")) as f:
            info = json.load(f)
    except (OSError, ValueError):
        return 0.0
    if "wall_time_total_s" in info:
        return float(info["wall_time_total_s"])
    return float(info.get("wall_time_s", 0.0)) if info.get("status") == "complete" else 0.0


def run_training(cfg: C.Config, out: str, resume: bool = False, progress: bool = True, log=lambda s: print(s, file=sys.stderr)) -> Dict:
    """Train ``cfg`` into folder ``out`` (prepared by :func:`prepare_out_dir`); returns the eval report."""
    t_start = time.time()
    trainer = make_train(cfg)
    points, hp = trainer.grid()
    n_points, n_seeds = len(points), cfg.train.seeds
    keys = seed_keys(cfg.train.seed, n_seeds, n_points)
    env_params = trainer.env_params
    ckpt_path = os.path.join(out, "checkpoints", "latest.msgpack")
    metrics_path = os.path.join(out, "metrics.csv")
    checkpoint.atomic_write_text(os.path.join(out, "config.yaml"), C.dump_yaml(cfg))

    def status(state, **kw):
        info = {
            "status": state,
            "scenario": cfg.env.scenario,
            "algo": cfg.algo.name,
            "seeds": n_seeds,
            "grid_points": points,
            "num_chunks": trainer.num_chunks,
            "chunk_env_steps": trainer.chunk_env_steps,
            "total_env_steps_per_seed": trainer.total_env_steps,
        }
        info.update(kw)
        checkpoint.atomic_write_text(os.path.join(out, "run.json"), json.dumps(info, indent=2) + "\n")

    prior_s = _previous_wall_time(out) if resume else 0.0

    def total_s():
        return round(prior_s + time.time() - t_start, 2)

    runner_shapes = _runner_template(trainer, keys, hp)
    _check_memory(runner_shapes)
    if resume:
        _check_checkpoint_card(ckpt_path, cfg)
        template = {"chunk": np.int64(0), "runner": runner_shapes}
        state = checkpoint.load(ckpt_path, {"chunk": template["chunk"], "runner": zeros_like_shapes(template["runner"])})
        start, runner = int(state["chunk"]), state["runner"]
        if start > trainer.num_chunks:
            raise ValueError(
                f"cannot resume: the checkpoint is at chunk {start} ({start * trainer.chunk_env_steps:,} env steps per seed), past this budget of "
                f"{trainer.num_chunks} chunk(s) (train.total_env_steps = {cfg.train.total_env_steps:,}); raise train.total_env_steps"
            )
        rows = read_metrics_csv(metrics_path, start, n_points * n_seeds)
        log(f"resuming {out} at chunk {start}/{trainer.num_chunks}")
    else:
        start, rows = 0, []
        runner = trainer.batched("init")(keys, hp, env_params)
    status("running", chunk=start, wall_time_total_s=round(prior_s, 2))
    tb = TensorBoardLog(os.path.join(out, "tensorboard"), start * trainer.chunk_env_steps + 1 if resume else None, log)
    chunk_fn = trainer.batched("chunk")
    # tqdm's own rate and ETA would count the first chunk's compile: the bar shows the elapsed time
    # and an ETA from the chunks after the first (eta_seconds); during the first chunk a ticker says
    # how long it has been compiling and running
    bar = tqdm(
        total=trainer.num_chunks,
        initial=start,
        disable=not progress,
        unit="chunk",
        file=sys.stderr,
        desc=f"{cfg.algo.name} {cfg.env.scenario}",
        dynamic_ncols=True,
        bar_format="{desc}: {percentage:3.0f}%|{bar}| {n_fmt}/{total_fmt} chunks [{elapsed}{postfix}]",
    )
    t_loop, steps_done, chunk_times, first_chunk_s, ahead = time.time(), 0, [], None, None
    clock = CompileClock(this_thread_only=True).__enter__()  # the evaluation compiled ahead is counted apart
    for c in range(start, trainer.num_chunks):
        t_chunk = time.perf_counter()
        if c == start:
            with Ticker(bar.set_postfix_str, "compiling + first chunk", clock):
                runner, m = chunk_fn(runner, hp, env_params)
                m = jax.device_get(m)
            first_chunk_s = time.perf_counter() - t_chunk
            ahead = _evaluation_ahead(trainer, runner)
        else:
            runner, m = chunk_fn(runner, hp, env_params)
            m = jax.device_get(m)
            chunk_times.append(time.perf_counter() - t_chunk)
        steps_done += trainer.chunk_env_steps * n_seeds * n_points
        new_rows = metric_rows(m, c, points, total_s())
        rows.extend(new_rows)
        tb.write(new_rows)
        with np.errstate(all="ignore"):
            gr = float(np.nanmean(np.asarray(m["goal_rate"]))) if np.any(np.isfinite(m["goal_rate"])) else float("nan")
            ret = float(np.nanmean(np.asarray(m["episode_return"]))) if np.any(np.isfinite(m["episode_return"])) else float("nan")
        # the rates of the exploring policy (epsilon-greedy / with noise), not the greedy one
        post = {"exploring goal_rate": f"{gr:.3f}"}
        if cfg.env.is_defense:
            post["exploring defense_success"] = f"{1 - gr:.3f}"
        post.update(ret=f"{ret:.3g}", eps=f"{float(np.mean(m['epsilon'])):.3f}", steps=int(np.max(m["env_steps"])))
        eta = eta_seconds(chunk_times, trainer.num_chunks - c - 1)
        post["eta"] = "after chunk 2" if eta is None else _clock_text(eta)
        bar.set_postfix(post)
        bar.update(1)
        write_metrics_csv(metrics_path, rows)
        if (c + 1) % cfg.train.checkpoint_every == 0 or c + 1 == trainer.num_chunks:
            checkpoint.save(ckpt_path, {"chunk": np.int64(c + 1), "runner": runner})
            checkpoint.atomic_write_text(_card_path(ckpt_path), json.dumps({"chunk": c + 1, "config_key": _config_key(cfg)}) + "\n")
            status("running", chunk=c + 1, wall_time_total_s=total_s())
    bar.close()
    tb.close()
    clock.__exit__(None, None, None)
    loop_wall = time.time() - t_loop
    policy = trainer.batched("policy")(runner)
    checkpoint.save(os.path.join(out, "policy.msgpack"), policy)
    meta = {
        "format": "jaxsoccer-policy-1",
        "learner": cfg.algo.name,
        "config": C.to_dict(cfg),
        "grid_points": points,
        "seeds": n_seeds,
        "num_agents": trainer.num_agents,
        "obs_shape": list(trainer.obs_shape),
        "frame_stack": trainer.k,
        "leading_axes": ["grid_point", "seed"],
        "env_steps_per_seed": trainer.total_env_steps,
    }
    if cfg.algo.name == "ddpg":
        meta["ddpg_form"] = trainer.learner.form
    checkpoint.atomic_write_text(os.path.join(out, "policy.json"), json.dumps(meta, indent=2) + "\n")
    if rows:
        plot_learning_curve(os.path.join(out, "learning_curve.png"), rows, points, f"{cfg.algo.name} on {cfg.env.scenario}")
    t_eval = time.time()
    report = evaluate_policy(
        trainer, policy, cfg.train.eval_episodes, cfg.train.seed, points, env_steps_trained=trainer.total_env_steps, progress=progress, ahead=ahead
    )
    write_report(os.path.join(out, "eval.json"), report)
    sps = steps_done / loop_wall if loop_wall > 0 and steps_done else float("nan")
    per_chunk = trainer.chunk_env_steps * n_seeds * n_points
    steady = per_chunk * len(chunk_times) / sum(chunk_times) if chunk_times else None
    status(
        "complete",
        chunk=trainer.num_chunks,
        wall_time_s=round(time.time() - t_start, 2),
        wall_time_total_s=total_s(),
        train_loop_s=round(loop_wall, 2),
        env_steps_per_s=round(sps, 1),
        compile_s=round(clock.seconds, 2),
        first_chunk_s=None if first_chunk_s is None else round(first_chunk_s, 2),
        steady_env_steps_per_s=None if steady is None else round(steady, 1),
        eval_s=round(time.time() - t_eval, 2),
        **code_version(),
    )
    log(summary_line(report))
    warning = unfinished_warning(report, cfg)
    if warning:
        log("warning: " + warning)
    log(f"wrote {out} ({time.time() - t_start:.1f} s; {sps:,.0f} env steps/s in the training loop, compile included)")
    return report


def _evaluation_ahead(trainer: Trainer, runner) -> Optional[EvaluationAhead]:
    """On an accelerator, start compiling the evaluation on the host while the device trains.
    Not on a CPU backend: the training program already keeps every core busy (1v0's DQN runs at
    12.0K env-steps/s on 2 cores, 5.9K on one), and compiling beside it cost 21 s more than after it."""
    if jax.default_backend() == "cpu":
        return None
    shapes = jax.eval_shape(jax.vmap(jax.vmap(trainer.policy_params)), runner)
    return EvaluationAhead(trainer, shapes, trainer.cfg.train.eval_episodes, trainer.cfg.train.seed)


def eta_seconds(chunk_times: List[float], remaining: int) -> Optional[float]:
    """Seconds left for ``remaining`` chunks at the median of the timed chunks (those after the
    first, which compiles); None before one is timed."""
    if remaining <= 0:
        return 0.0
    if not chunk_times:
        return None
    return float(np.median(chunk_times)) * remaining


def _clock_text(seconds: float) -> str:
    m, s = divmod(int(round(seconds)), 60)
    return f"{m}:{s:02d}" if m < 60 else f"{m // 60}:{m % 60:02d}:{s:02d}"


def _card_path(ckpt_path: str) -> str:
    return os.path.splitext(ckpt_path)[0] + ".json"


def _config_key(cfg: C.Config) -> str:
    """A fingerprint of what the checkpoint's arrays depend on (the static config)."""
    return hashlib.sha256(static_key(cfg).encode()).hexdigest()[:16]


def _check_checkpoint_card(ckpt_path: str, cfg: C.Config) -> None:
    """Refuse, before any compile, a checkpoint written by a run of another config (its card
    ``latest.json`` beside it; checkpoints of older versions have none and are not checked)."""
    card = _card_path(ckpt_path)
    if not os.path.isfile(card):
        return
    try:
        with open(card, encoding="utf-8") as fh:
            key = json.load(fh).get("config_key")
    except (OSError, ValueError, AttributeError):
        return
    if key is not None and key != _config_key(cfg):
        raise ValueError(
            f"cannot resume: {ckpt_path} was written by a run of another config (fingerprint {key}, this config {_config_key(cfg)}); use --force or another --out"
        )


def _forget_failed_start(out: str) -> None:
    """A run refused before its first chunk (bad env / learner values) leaves only its config.yaml:
    remove it, so that the corrected command can use the same --out."""
    if os.path.isdir(out) and set(os.listdir(out)) <= {"config.yaml"}:
        remove_run_files(out)


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(allow_abbrev=False, prog="python -m jaxsoccer.train", description=__doc__.split("\n")[0])
    ap.add_argument("--config", required=True, help="YAML config (see configs/)")
    ap.add_argument(
        "--set", action="append", default=[], metavar="KEY=VALUE", help="override a config value, e.g. --set algo.lr=1e-4 (repeatable; values parse as YAML)"
    )
    ap.add_argument("--seeds", type=int, default=None, help="number of seeds (overrides train.seeds)")
    ap.add_argument("--out", default=None, help="output folder (default: runs/<config name>)")
    ap.add_argument("--resume", action="store_true", help="continue the checkpointed run in --out")
    ap.add_argument("--force", action="store_true", help="overwrite a non-empty --out")
    ap.add_argument("--no-progress", action="store_true", help="no progress bar")
    ap.add_argument(
        "--import",
        dest="imports",
        action="append",
        default=[],
        metavar="MODULE",
        help="import a module (name or .py path) first, to register your scenarios / rewards / spawns (repeatable; recorded in env.imports)",
    )
    return ap


def main(argv: Optional[List[str]] = None) -> int:
    args = build_parser().parse_args(argv)
    compile_cache.enable()  # JAX's persistent compilation cache (JAXSOCCER_COMPILATION_CACHE=0: off)
    sets = list(args.set)
    if args.seeds is not None:
        sets.append(f"train.seeds={args.seeds}")
    try:
        C.import_modules(args.imports)
        cfg = C.with_imports(C.load_config(args.config, sets), args.imports)
        if args.out is not None and not args.out.strip():
            raise RunDirError("--out '' names no folder; give a path, or leave --out out for runs/<config name>")
        out = args.out or os.path.join("runs", os.path.splitext(os.path.basename(args.config))[0])
        resume = prepare_out_dir(out, cfg, args.resume, args.force)
        try:
            run_training(cfg, out, resume=resume, progress=not args.no_progress)
        except ValueError:
            if not resume:
                _forget_failed_start(out)
            raise
    except (C.ConfigError, RunDirError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except ValueError as e:  # e.g. an env that does not fit the learner
        print(f"error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted; resume with --resume", file=sys.stderr)
        return 130
    return 0


if __name__ == "__main__":
    sys.exit(main())
