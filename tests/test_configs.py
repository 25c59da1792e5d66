"""Every shipped config loads (unknown keys / bad values would raise) and builds its environment."""

import glob
import os

import pytest

import jaxsoccer
from jaxsoccer.algos.config import load_config

# study configs (imitation_*: python -m jaxsoccer.imitation; shot_predictor: python -m jaxsoccer.shot_predictor) are tested with their studies
CONFIGS = sorted(
    c
    for c in glob.glob(os.path.join(os.path.dirname(__file__), "..", "configs", "*.yaml"))
    if not os.path.basename(c).startswith(("imitation_", "shot_predictor"))
)
PAPER = ("dqn_1v0", "ddqn_1v1", "dqn_2v2", "dqn_3v3", "defense_dqn", "defense_dueling_ddqn", "defense_ddpg", "pddpg_1v0", "smoke")


def test_paper_configs_present():
    names = {os.path.splitext(os.path.basename(c))[0] for c in CONFIGS}
    assert set(PAPER) <= names, set(PAPER) - names


@pytest.mark.parametrize("path", CONFIGS, ids=[os.path.basename(c) for c in CONFIGS])
def test_config_loads_and_env_builds(path):
    cfg = load_config(path)
    env, params = jaxsoccer.make(cfg.env.scenario, **cfg.env.overrides_dict())
    assert env.num_agents >= 1
    if cfg.algo.name == "dqn" and not cfg.env.scenario.startswith("probe/"):
        assert env.action_spec.mode == "high_level"  # DQN needs a discrete table
