# Seed 000 (Gliders2d, structure-preserving imitation with delayed reward) on HFO 3v3 defense
# trials: python -m jaxsoccer.imitation --config configs/imitation_3v3.yaml
# record -> train (Double DQN on the offline learning environment) -> deploy -> evaluate; each
# stage reuses a complete one in the study folder (runs/imitation_3v3 unless --out).
name: imitation_3v3
# scripted (agent2d) offense against the scripted defence; every field defender's decisions
record: {scenario: 3v3, decisions: 2000000, num_envs: 2048, cycles: 100, seed: 0}
# the OLE (jaxsoccer.imitation.ole): tau of eq. 11, class balance of the start sampler (0 = the
# recorded frequencies, 1 = uniform over classes), minority share folded in the reduced scope,
# held-out trials (every 10th), episode cap
ole: {tau: 0.95, balance: 0.5, min_share: 0.05, holdout_every: 10, max_steps: 200}
# a python -m jaxsoccer.train config without its env section (the study sets the OLE)
learner:
  algo:
    name: dqn
    double: true
    gamma: 0.9
    lr: 5.0e-4
    batch_size: 256
    buffer_size: 200000
    learning_starts: 5000
    train_every: 1
    gradient_steps: 4
    target_update: hard  # seed 000: hard target copies
    target_update_every: 1000
    network: {hidden: [256, 256]}
    epsilon: {schedule: linear, start: 1.0, end: 0.05, steps: 300000}
  train:
    seeds: 1
    num_envs: 256
    total_env_steps: 2000000
    chunk_env_steps: 131072
    eval_episodes: 512
    eval_max_steps: 200
    checkpoint_every: 4
# seed 000's Tables 3-4
configurations:
  - {name: baseline1, kind: expert}
  - {name: baseline2, kind: always_handover}
  - {name: block1_full, kind: block1, scope: block1_full, lambda: [0.0, 0.0]}
  - {name: block1_reduced, kind: block1, scope: block1_reduced, lambda: [0.0, 0.0]}
  - {name: block1_reduced_0.5_0, kind: block1, scope: block1_reduced, lambda: [0.5, 0.0]}
  - {name: block1_reduced_1_0, kind: block1, scope: block1_reduced, lambda: [1.0, 0.0]}
  - {name: block1_reduced_2_0, kind: block1, scope: block1_reduced, lambda: [2.0, 0.0]}
  - {name: block1_reduced_1_1, kind: block1, scope: block1_reduced, lambda: [1.0, 1.0]}
  - {name: block2, kind: block2, scope: block2, lambda: [0.0, 0.0]}
  - {name: block2_0.5_0, kind: block2, scope: block2, lambda: [0.5, 0.0]}
  - {name: flat, kind: flat, scope: flat, lambda: [0.0, 0.0]}
  - {name: flat_0.5_0, kind: flat, scope: flat, lambda: [0.5, 0.0]}
  - {name: structured, kind: structured, block1: block1_reduced, block2: block2}
  # short OLE episodes (10 steps) with class-uniform starts: the start sampler then sets what the
  # learner sees (with 200-step episodes most transitions follow the recorded chains, 84 % handover);
  # on the held-out trials this raised block 1's intercept recall from 0.70 to 0.86 (one run each)
  - {name: block1_reduced_short, kind: block1, scope: block1_reduced, lambda: [0.0, 0.0], ole: {max_steps: 10, balance: 1.0}}
  - {name: block1_reduced_short_0.5_0, kind: block1, scope: block1_reduced, lambda: [0.5, 0.0], ole: {max_steps: 10, balance: 1.0}}
# 16,000 trials per configuration in games of 20 consecutive trials of one env
eval: {trials: 16000, game_trials: 20, num_envs: 800, seed: 2026}
