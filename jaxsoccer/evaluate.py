"""Greedy evaluation of a saved policy: ``python -m jaxsoccer.evaluate --run DIR [--episodes N]``.

The rollout is compiled and vmapped over (grid point, seed); each seed runs
``ceil(episodes / seeds)`` envs in parallel and counts every env's first episode, so at least
``episodes`` episodes are pooled over the seeds. The report (``eval.json``) has ``goal_rate`` and
its Wilson 95 % interval ``goal_rate_ci95``, ``episodes``, HFO ``status_counts`` (with
``out_of_time_untouched``: how many of the OUT_OF_TIME ends were the untouched-ball rule), per-player
goals / passes / assists, per-seed goal rates, and for defense scenarios
``defense_success_rate`` with its interval. An episode still running at ``eval_max_steps``
counts as a failure (``unfinished_episodes``; IN_GAME in ``status_counts``). Beside the pooled
Wilson interval (which speaks of the trained policies at hand) ``goal_rate_across_seeds`` gives
the mean of the per-seed rates with its Student-t interval (the uncertainty of a claim about the
algorithm; needs >= 2 seeds). Targets apply to the point estimate ``goal_rate``.

``python -m jaxsoccer.evaluate --compare RUN_A RUN_B [--output PATH]`` tests two evaluated runs
against each other (two-sided Mann-Whitney U and Welch's t-test, on per-episode outcomes and on
per-seed rates; scipy.stats) and writes the result as JSON.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import threading
import time
from typing import Dict, List, Optional

import jax
import jax.numpy as jnp
import numpy as np
from tqdm import tqdm

from jaxsoccer.algos import common
from jaxsoccer.algos import config as C
from jaxsoccer.algos.loop import Trainer, make_train
from jaxsoccer.util import checkpoint, compile_cache
from jaxsoccer.util.memory import MEMORY_SHARE, machine_memory_bytes, tree_bytes
from jaxsoccer.util.progress import CompileClock, Ticker
from jaxsoccer.util.provenance import code_version
from jaxsoccer.util.stats import across_seeds, compare_samples, wilson_interval

EVAL_KEY_OFFSET = 1_000_003  # evaluation keys never coincide with training keys


def seed_keys(seed: int, seeds: int, points: int, offset: int = 0):
    """``(points, seeds, 2)`` keys: seed ``i`` is the same for every grid point."""
    ks = jax.random.split(jax.random.PRNGKey(seed + offset), seeds)
    return jnp.broadcast_to(ks[None], (points,) + ks.shape)


def zeros_like_shapes(tree):
    """Concrete zeros for a tree of ``ShapeDtypeStruct`` (a template for checkpoint loading)."""

    def z(s):
        if jax.dtypes.issubdtype(s.dtype, jax.dtypes.prng_key):
            return jax.random.wrap_key_data(jnp.zeros(s.shape + (2,), jnp.uint32))
        return np.zeros(s.shape, s.dtype)

    return jax.tree_util.tree_map(z, tree)


def policy_template(trainer: Trainer, points: int, seeds: int):
    """Zero-filled batched policy parameters of the right structure (no compilation)."""
    _, hp = trainer.grid()
    keys = seed_keys(0, seeds, points)
    init = jax.vmap(jax.vmap(trainer.init, (0, None, None)), (0, 0, None))
    shapes = jax.eval_shape(lambda k, h, e: jax.vmap(jax.vmap(trainer.policy_params))(init(k, h, e)), keys, hp, trainer.env_params)
    return zeros_like_shapes(shapes)


EVAL_COPIES = 3  # live copies of each env's state and observation during a step (old, new, reset)


def _check_eval_memory(trainer: Trainer, num_envs: int, episodes: int) -> None:
    """Refuse, before compiling, an evaluation whose parallel envs cannot fit in memory."""
    per_env = tree_bytes(jax.eval_shape(trainer.env.reset, jax.random.PRNGKey(0), trainer.env_params))
    need, have = EVAL_COPIES * per_env * num_envs, machine_memory_bytes()
    if have and need > MEMORY_SHARE * have:
        raise ValueError(
            f"evaluating {episodes:,} episodes runs {num_envs:,} envs at once and needs an estimated {need / 2**30:.1f} GiB "
            f"({per_env:,} bytes per env), more than {MEMORY_SHARE:.0%} of this machine's {have / 2**30:.1f} GiB; "
            "ask for fewer episodes (--episodes / train.eval_episodes)"
        )


def evaluated_parameters(cfg: C.Config) -> str:
    """Which parameters of the learner the saved policy (and so the evaluation) uses."""
    if cfg.algo.name == "ddpg":
        return "the actor's final parameters"
    if cfg.algo.name == "dqn" and cfg.algo.policy_average > 0:
        return f"the moving average of the Q-network's parameters (algo.policy_average = {cfg.algo.policy_average:g} per update)"
    return "the Q-network's final online parameters"


class _Evaluation:
    """The evaluation program of a trainer's policies and its arguments but the policy."""

    def __init__(self, trainer: Trainer, episodes: int, seed: int, n_points: int, n_seeds: int, epsilon: Optional[float]):
        cfg = trainer.cfg
        self.per_seed = max(1, math.ceil(episodes / n_seeds))
        self.epsilon = float(cfg.train.eval_epsilon if epsilon is None else epsilon)
        if not 0.0 <= self.epsilon <= 1.0:
            raise ValueError(f"evaluation epsilon must be in [0, 1], got {self.epsilon}")
        _check_eval_memory(trainer, self.per_seed * n_seeds * n_points, episodes)
        self.total = self.per_seed * n_seeds * n_points
        self.fn = trainer.batched("evaluate", num_envs=self.per_seed, max_steps=cfg.train.eval_max_steps, epsilon=self.epsilon)
        self.keys = seed_keys(seed, n_seeds, n_points, EVAL_KEY_OFFSET)
        self.env_params = trainer.env_params


class EvaluationAhead:
    """The evaluation program compiled in a background thread while something else runs (on an
    accelerator, the training loop, which leaves the host's cores idle): pass it to
    :func:`evaluate_policy`, which waits for it. ``compile_s``: the thread's compile seconds;
    ``error``: what the compile raised (the evaluation then compiles as usual and raises it)."""

    def __init__(self, trainer: Trainer, policy_shapes, episodes: int, seed: int, epsilon: Optional[float] = None):
        """``policy_shapes``: the batched policy's tree (``ShapeDtypeStruct`` or array leaves)."""
        n_points, n_seeds = jax.tree_util.tree_leaves(policy_shapes)[0].shape[:2]
        self.evaluation = _Evaluation(trainer, episodes, seed, n_points, n_seeds, epsilon)
        self.compile_s, self.error = 0.0, None
        shapes = jax.tree_util.tree_map(lambda x: jax.ShapeDtypeStruct(jnp.shape(x), x.dtype), policy_shapes)
        self._thread = threading.Thread(target=self._compile, args=(shapes,), name="compile-evaluation", daemon=True)
        self._thread.start()

    def _compile(self, shapes) -> None:
        ev = self.evaluation
        try:
            with CompileClock(this_thread_only=True) as clock:
                ev.fn.compile_ahead(shapes, ev.keys, ev.env_params)
            self.compile_s = clock.seconds
        except Exception as e:  # noqa: BLE001 -- re-raised by the evaluation's own compile
            self.error = e

    def wait(self) -> None:
        self._thread.join()


def evaluate_policy(
    trainer: Trainer,
    policy,
    episodes: int,
    seed: int,
    points: List[Dict] = None,
    epsilon: Optional[float] = None,
    env_steps_trained: Optional[int] = None,
    progress: bool = False,
    ahead: Optional[EvaluationAhead] = None,
) -> Dict:
    """Run the evaluation (greedy, or epsilon-greedy: ``epsilon``, default ``train.eval_epsilon``)
    and build the report (one per grid point under ``"sweep"``). ``env_steps_trained`` (per seed)
    goes into the report; ``progress`` shows a bar (stderr) while the rollout compiles and runs;
    ``ahead``: the same evaluation's program being compiled in the background (made with the same
    ``episodes``, ``seed`` and ``epsilon``)."""
    cfg = trainer.cfg
    leaves = jax.tree_util.tree_leaves(policy)
    n_points, n_seeds = leaves[0].shape[:2]
    ev = ahead.evaluation if ahead is not None else _Evaluation(trainer, episodes, seed, n_points, n_seeds, epsilon)
    per_seed, eps, total = ev.per_seed, ev.epsilon, ev.total
    bar = tqdm(
        total=total,
        disable=not progress,
        unit="episode",
        file=sys.stderr,
        desc="evaluate",
        dynamic_ncols=True,
        bar_format="{desc}: {n}/{total} episodes [{postfix}]",
    )
    t0 = time.perf_counter()
    with CompileClock() as clock, Ticker(bar.set_postfix_str, "compiling + rolling out", clock):
        if ahead is not None:
            ahead.wait()
        out = jax.device_get(ev.fn(policy, ev.keys, ev.env_params))
    wall = time.perf_counter() - t0
    compile_s = clock.seconds + (ahead.compile_s if ahead is not None else 0.0)
    bar.update(total)
    bar.set_postfix_str(f"{wall:.0f} s ({compile_s:.0f} s compiling" + (", ahead of time)" if ahead is not None and ahead.compile_s else ")"))
    bar.close()
    settings = {
        "episodes_requested": int(episodes),
        "envs_per_seed": per_seed,
        "max_steps": int(cfg.train.eval_max_steps),
        "epsilon": eps,
        "seed": int(seed),
        "key_offset": EVAL_KEY_OFFSET,
        "counted": "the first episode of every env",
    }
    common_fields = {
        "eval_epsilon": eps,
        "evaluation": settings,
        "evaluated_parameters": evaluated_parameters(cfg),
        "env_steps_trained_per_seed": None if env_steps_trained is None else int(env_steps_trained),
        "eval_wall_s": round(wall, 2),
        "eval_compile_s": round(compile_s, 2),
        # seconds of eval_compile_s spent in a background thread during training, not in eval_wall_s
        "eval_compile_ahead_s": round(ahead.compile_s, 2) if ahead is not None else 0.0,
        **code_version(),
    }
    points = points if points is not None else [{}] * n_points
    reports = [dict(_report(cfg, {k: np.asarray(v)[p] for k, v in out.items()}, points[p], trainer), **common_fields) for p in range(n_points)]
    if n_points == 1:
        return reports[0]
    return {"sweep": reports}


def _report(cfg: C.Config, o: Dict[str, np.ndarray], point: Dict, trainer: Trainer) -> Dict:
    fin = o["finished"].astype(bool)  # (S, N)
    n_all, n = int(fin.size), int(fin.sum())
    # an episode still running at eval_max_steps counts as a failure (IN_GAME in status_counts)
    status_all = np.where(fin, o["status"], common.STATUS_NAMES.index("IN_GAME"))
    goal = fin & (o["status"] == common.GOAL)  # (S, N)
    success = goal if not cfg.env.is_defense else fin & (o["status"] != common.GOAL)
    goals = int(goal.sum())
    lo, hi = wilson_interval(goals, n_all)
    per_seed = [float(goal[s].mean()) for s in range(fin.shape[0])]
    rep = {
        "scenario": cfg.env.scenario,
        "algo": cfg.algo.name,
        "episodes": n_all,
        "finished_episodes": n,
        "unfinished_episodes": n_all - n,
        "unfinished_count_as": "failures (no goal; for defense, not defended)",
        "seeds": int(fin.shape[0]),
        "goal_rate": goals / n_all if n_all else float("nan"),
        "goal_rate_ci95": [lo, hi],
        "goal_rate_across_seeds": across_seeds(per_seed),
        "status_counts": {name: int((status_all == i).sum()) for i, name in enumerate(common.STATUS_NAMES)},
        "out_of_time_untouched": int(o["untouched"][fin].sum()) if "untouched" in o else 0,
        "mean_return": float(o["return"][fin].mean()) if n else float("nan"),
        "mean_length": float(o["length"][fin].mean()) if n else float("nan"),
        "per_seed_goal_rate": per_seed,
        "per_seed_goal_rate_range": [min(per_seed), max(per_seed)],
        # per episode (seed-major): 1 = success (a goal; defense: defended), 0 = not; for --compare
        "per_seed_success": [[int(x) for x in row] for row in success],
        "players": [],
    }
    for p in range(trainer.num_agents):
        row = {"agent": p}
        for name in ("goals", "passes", "assists"):
            tot = int(o[name][..., p][fin].sum())
            row[name] = tot
            row[f"{name}_per_episode"] = tot / n if n else float("nan")
        rep["players"].append(row)
    if cfg.env.is_defense:
        ok = int(success.sum())
        rep["defense_success_rate"] = ok / n_all if n_all else float("nan")
        rep["defense_success_rate_ci95"] = list(wilson_interval(ok, n_all))
        rep["defense_success_rate_across_seeds"] = across_seeds([float(success[s].mean()) for s in range(fin.shape[0])])
    task = getattr(getattr(getattr(trainer, "env", None), "cfg", None), "task", "hfo")
    if task != "hfo":  # a skill task reports its success as GOAL (jaxsoccer.game.skill_tasks)
        rep["task"] = task
        rep["success_rate"], rep["success_rate_ci95"] = rep["goal_rate"], rep["goal_rate_ci95"]
        rep["success_rate_across_seeds"] = rep["goal_rate_across_seeds"]
        rep["mean_cycles_to_success"] = float(o["length"][goal].mean()) if goals else float("nan")
    if point:
        rep["hparams"] = dict(point)
    return rep


def load_run(run_dir: str):
    """``(trainer, policy params, meta)`` of a finished run folder."""
    meta_path = os.path.join(run_dir, "policy.json")
    params_path = os.path.join(run_dir, "policy.msgpack")
    if not os.path.isfile(meta_path) or not os.path.isfile(params_path):
        raise ValueError(f"{run_dir} holds no saved policy (policy.json and policy.msgpack); was the training run completed?")
    try:
        with open(meta_path, "r", encoding="utf-8") as fh:
            meta = json.load(fh)
    except (OSError, ValueError) as e:
        raise ValueError(f"cannot read {meta_path}: {e}") from None
    if not isinstance(meta, dict) or not isinstance(meta.get("config"), dict) or not isinstance(meta.get("grid_points"), list):
        raise ValueError(f"{meta_path} is not a policy description written by jaxsoccer.train (it needs 'config' and 'grid_points')")
    try:
        cfg = C.from_dict(meta["config"])
    except C.ConfigError as e:
        raise ValueError(f"{meta_path}: its config is not valid: {e}") from None
    trainer = make_train(cfg)
    template = policy_template(trainer, len(meta["grid_points"]), cfg.train.seeds)
    policy = checkpoint.load(params_path, template)
    got = [np.shape(x) for x in jax.tree_util.tree_leaves(policy)]
    want = [np.shape(x) for x in jax.tree_util.tree_leaves(template)]
    if got != want:
        raise ValueError(f"{params_path} holds a network of other shapes than {meta_path}'s config builds (another run's file?)")
    return trainer, policy, meta


def trained_env_steps(run_dir: str, meta: Dict) -> Optional[int]:
    """Env steps per seed the run's policy was trained for: ``policy.json``'s count, else (a run
    written before it kept one) the chunks in ``run.json`` times their size; None if neither says."""
    if isinstance(meta.get("env_steps_per_seed"), int):
        return meta["env_steps_per_seed"]
    try:
        with open(os.path.join(run_dir, "run.json"), "r", encoding="utf-8") as fh:
            run = json.load(fh)
        return int(run["chunk"]) * int(run["chunk_env_steps"])
    except (OSError, ValueError, KeyError, TypeError):
        return None


def write_report(path: str, report: Dict) -> None:
    checkpoint.atomic_write_text(path, json.dumps(report, indent=2, allow_nan=True) + "\n")


def unfinished_warning(report: Dict, cfg: C.Config) -> Optional[str]:
    """A message when no evaluation episode finished (the goal rate is then NaN), else None."""
    reps = report["sweep"] if "sweep" in report else [report]
    if all(r["finished_episodes"] > 0 for r in reps):
        return None
    return (
        f"no evaluation episode finished within train.eval_max_steps = {cfg.train.eval_max_steps} steps, so there is no goal rate; "
        "raise it (a finished run is re-evaluated by --resume --set train.eval_max_steps=N)"
    )


def summary_line(report: Dict) -> str:
    reps = report["sweep"] if "sweep" in report else [report]
    parts = []
    for r in reps:
        s = f"goal_rate {r['goal_rate']:.4f} (95% CI {r['goal_rate_ci95'][0]:.4f}-{r['goal_rate_ci95'][1]:.4f}) over {r['episodes']} episodes"
        if "defense_success_rate" in r:
            s += f"; defense_success_rate {r['defense_success_rate']:.4f}"
        if r.get("eval_epsilon"):
            s += f" (epsilon-greedy, epsilon {r['eval_epsilon']:g})"
        if "hparams" in r:
            s = f"{r['hparams']}: " + s
        parts.append(s)
    return "\n".join(parts)


def _eval_report(run: str) -> Dict:
    path = run if run.endswith(".json") else os.path.join(run, "eval.json")
    try:
        with open(path, "r", encoding="utf-8") as fh:
            rep = json.load(fh)
    except (OSError, ValueError) as e:
        raise ValueError(f"cannot read {path}: {e} (evaluate the run first: python -m jaxsoccer.evaluate --run {run})") from None
    if "sweep" in rep:
        raise ValueError(f"{path} holds a sweep of {len(rep['sweep'])} grid points; --compare needs runs of one grid point each")
    if "per_seed_success" not in rep:
        raise ValueError(f"{path} has no per-episode outcomes (written by an older jaxsoccer); re-evaluate: python -m jaxsoccer.evaluate --run {run}")
    return rep


def compare_runs(run_a: str, run_b: str) -> Dict:
    """Two-sided Mann-Whitney U and Welch's t-test of run A against run B, on the per-episode
    outcomes (1 = success: a goal, or for defense a trial not lost; unfinished = 0) pooled over
    seeds, and on the per-seed success rates (the test of a claim about the algorithms; it needs
    >= 2 seeds per run)."""
    a, b = _eval_report(run_a), _eval_report(run_b)
    if a["scenario"] != b["scenario"]:
        raise ValueError(f"the runs evaluate different scenarios: {a['scenario']!r} and {b['scenario']!r}")
    rate = lambda r: [sum(x) / len(x) for x in r["per_seed_success"]]
    flat = lambda r: [v for x in r["per_seed_success"] for v in x]
    return {
        "run_a": run_a,
        "run_b": run_b,
        "scenario": a["scenario"],
        "success": "defended (not a goal conceded)" if "defense_success_rate" in a else "goal",
        "per_episode": compare_samples(flat(a), flat(b)),
        "per_seed": compare_samples(rate(a), rate(b)),
        "across_seeds_a": across_seeds(rate(a)),
        "across_seeds_b": across_seeds(rate(b)),
    }


MAX_EVAL_EPISODES = 1_000_000  # episodes of one evaluation: they run as one batch of envs


def main(argv: Optional[List[str]] = None) -> int:
    ap = argparse.ArgumentParser(allow_abbrev=False, prog="python -m jaxsoccer.evaluate", description=__doc__.split("\n")[0])
    what = ap.add_mutually_exclusive_group(required=True)
    what.add_argument("--run", help="a folder written by python -m jaxsoccer.train")
    what.add_argument(
        "--compare",
        nargs=2,
        metavar=("RUN_A", "RUN_B"),
        help="test two evaluated runs (their eval.json) against each other: Mann-Whitney U and Welch's t on per-episode outcomes and on per-seed rates",
    )
    ap.add_argument("--episodes", type=int, default=None, help="episodes (default: the run's eval_episodes)")
    ap.add_argument("--epsilon", type=float, default=None, help="epsilon-greedy evaluation, in [0, 1] (default: the run's train.eval_epsilon; 0 = greedy)")
    ap.add_argument("--seed", type=int, default=None, help="evaluation seed (default: the run's train.seed)")
    ap.add_argument("--no-progress", action="store_true", help="no progress bar")
    ap.add_argument("--output", default=None, help="report path (default: RUN/eval.json; with --compare: compare_A_vs_B.json in the current folder)")
    ap.add_argument(
        "--import", dest="imports", action="append", default=[], metavar="MODULE", help="import a module first (the run's own env.imports are imported anyway)"
    )
    args = ap.parse_args(argv)
    try:
        C.import_modules(args.imports)
    except ValueError as e:
        print(f"error: --import: {e}", file=sys.stderr)
        return 2
    if args.compare:
        try:
            result = compare_runs(*args.compare)
            out = args.output or "compare_{}_vs_{}.json".format(*(os.path.basename(os.path.normpath(r)) for r in args.compare))
            write_report(out, result)
        except ValueError as e:
            print(f"error: {e}", file=sys.stderr)
            return 2
        print(json.dumps(result, indent=2))
        print(f"wrote {out}", file=sys.stderr)
        return 0
    compile_cache.enable()  # JAX's persistent compilation cache (JAXSOCCER_COMPILATION_CACHE=0: off)
    try:
        if args.episodes is not None and args.episodes < 1:
            raise ValueError(f"--episodes must be >= 1, got {args.episodes}")
        trainer, policy, meta = load_run(args.run)
        cfg = trainer.cfg
        episodes = args.episodes or cfg.train.eval_episodes
        seed = cfg.train.seed if args.seed is None else args.seed
        if not 0 <= seed < 2**32:
            raise ValueError(f"--seed {seed} is out of range; allowed: 0 <= seed < 2**32")
        if episodes > MAX_EVAL_EPISODES:
            raise ValueError(f"--episodes {episodes:,} is more than {MAX_EVAL_EPISODES:,}: every episode is one env of a single batched rollout")
        report = evaluate_policy(
            trainer,
            policy,
            episodes,
            seed,
            meta["grid_points"],
            args.epsilon,
            env_steps_trained=trained_env_steps(args.run, meta),
            progress=not args.no_progress,
        )
        warning = unfinished_warning(report, cfg)
        if warning:
            raise ValueError(warning)
        report_path = args.output or os.path.join(args.run, "eval.json")
        write_report(report_path, report)
    except ValueError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    print(json.dumps(report, indent=2))
    print(summary_line(report), file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
