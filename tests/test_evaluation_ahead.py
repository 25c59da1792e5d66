"""The evaluation compiled ahead of time in a background thread (what the training CLI does on an
accelerator while the device trains) runs the same program as the evaluation compiled on call."""

import jax
import pytest

from jaxsoccer import evaluate
from jaxsoccer.algos import config as C
from jaxsoccer.algos.loop import Trainer, make_train
from jaxsoccer.util.progress import CompileClock

TIMING = ("eval_wall_s", "eval_compile_s", "eval_compile_ahead_s")


def _trainer_and_policy(fresh=False):
    cfg = C.from_dict(
        {
            "env": {"scenario": "probe/two_step", "overrides": {"num_agents": 2}},
            "algo": {"name": "dqn", "batch_size": 8, "buffer_size": 64, "learning_starts": 8, "network": {"hidden": [8]}},
            "train": {"num_envs": 4, "total_env_steps": 64, "chunk_env_steps": 32, "seeds": 2, "eval_episodes": 50, "eval_epsilon": 0.3},
        }
    )
    tr = make_train(cfg)
    if fresh:  # a trainer whose programs are not compiled yet (trainers of a config share them)
        tr = Trainer(cfg)
        tr._jit_cache = {}
    points, hp = tr.grid()
    keys = evaluate.seed_keys(3, 2, len(points))
    runner = tr.batched("init")(keys, hp, tr.env_params)  # random network weights: varied greedy actions
    return tr, tr.batched("policy")(runner)


def test_ahead_of_time_evaluation_matches_the_evaluation_compiled_on_call():
    tr, policy = _trainer_and_policy()
    usual = evaluate.evaluate_policy(tr, policy, 50, seed=5)
    tr, policy = _trainer_and_policy(fresh=True)  # the first trainer has the program compiled already
    ahead = evaluate.EvaluationAhead(tr, jax.eval_shape(lambda p: p, policy), 50, seed=5)
    with CompileClock(this_thread_only=True) as here:
        rep = evaluate.evaluate_policy(tr, policy, 50, seed=5, ahead=ahead)
    assert ahead.error is None and ahead.compile_s > 0 and rep["eval_compile_ahead_s"] == pytest.approx(ahead.compile_s, abs=0.01)
    assert here.seconds == 0.0  # nothing compiled in this thread: the evaluation ran the executable built ahead
    assert ahead.evaluation.fn.compiled_count() == 1
    assert {k: v for k, v in rep.items() if k not in TIMING} == {k: v for k, v in usual.items() if k not in TIMING}
    assert usual["eval_compile_ahead_s"] == 0.0 and usual["episodes"] == 50


def test_a_compile_clock_of_one_thread_leaves_out_the_others():
    tr, policy = _trainer_and_policy(fresh=True)
    with CompileClock(this_thread_only=True) as mine, CompileClock() as every:
        ahead = evaluate.EvaluationAhead(tr, policy, 20, seed=1, epsilon=0.0)
        ahead.wait()
    assert every.seconds >= ahead.compile_s > 0 and mine.seconds < every.seconds - 0.5 * ahead.compile_s
