# Seed 002 (DQN, 1v0: one attacker, empty goal) -- the README's default training run.
# Target: greedy goal rate >= 0.95 (seed 002 reports 98.45 %) within 3 minutes of the whole command.
# Deviations from seed 002, which learned from 84x84 pixels with a CNN:
#  - high-level features (12 for 1v0) and an MLP instead of pixels (see dqn_pixels_1v0.yaml);
#  - rewards scaled by 1e-3 for the learner (goal +1, captured -0.004, out -0.001, step -1e-6):
#    the paper's unclipped +1000 makes Q-targets of order 1000 that Adam approaches slowly;
#    reported returns stay in the paper's units;
#  - Double DQN with a Polyak target (tau 0.01 per update) and 8 updates of batch 256 per vectorised
#    step of 256 envs (8 sampled transitions per env step); replay 200,000; lr 5e-4 (seed 002: 2e-3
#    with its CNN). The loop is bound by the updates (benchmarks/profile_train.py: 85 % of an
#    iteration); 256 envs run it 2x as fast per env step as the former 32 envs x 4 updates of 64
#    (the same 8 samples per env step), with the same greedy result at 1M steps (87.1 % vs 85.8 %).
#    2 updates of 256 per step (2 samples per env step) ran at ~29K env-steps/s but reached only
#    33 % greedy at 1M steps and 83.9 % at 3M. Hard target copies every 500-2000 updates, fewer
#    updates per step, or gamma 0.95 all learned far less within the budget (the goal reward has to
#    propagate back through ~100 cycles).
#  - advantage learning (Bellemare et al. 2016, alpha 0.9): SHOOT / DRIBBLE without the ball and MOVE
#    with it leave the state unchanged, worth only (1 - gamma) Q less than the right action, and the
#    greedy policy repeated them until the untouched-ball rule ended the trial. 1M steps, greedy
#    over 1000 episodes, seeds 0 / 1 (2026-12-24): alpha 0.9 93.8 / 90.3 % (12 / 48 untouched-ball
#    time-outs), without it 79.3 / 88.5 % (140 / 77; the run of 2026-12-22 at seed 0: 87.1 %);
#    alpha 0.95 93.6 % (seed 0); alpha 0.9 with a policy average of 0.001: 93.3 / 91.6 %; alpha
#    0.9 with gamma 0.995: 90.2 / 91.1 %; 3-step returns without it: 75.9 % (seed 0). The other
#    failures are shots from afar: a scripted DRIBBLE-until-30-m-then-SHOOT policy scores 98.6 %
#    here, SHOOT whenever kickable 94.0 % (500 trials each; python -m benchmarks.dribble_then_shoot).
#  - the learning rate decays linearly to 5e-5 over the run and the run is 20 chunks of 65,536 env
#    steps (1,310,720): with alpha 0.9, seeds 0 / 1, lr decay at 1,048,576 steps: 93.6 / 93.9 %
#    (2 / 6 untouched-ball time-outs); at 1,179,648 steps: 93.7 / 94.0 % (7 / 3); at 1,310,720
#    steps: 94.6 / 97.8 % (6 / 4), seed 2: 93.7 % (4). The exploring goal rate reaches 95 % by
#    786,432 steps and stays at 94-96 % to the end, so a longer run buys little; hidden [128, 128]
#    (a quarter of the update arithmetic) reached only 84.9 % at seed 0 (36 untouched-ball time-outs).
# No legal-action masks (seed 002 had none): with seed 004's masks a random policy already scores
# ~98 % here (MOVE is never chosen with the ball), without them ~59 % (HFO's random baseline: 41 %).
env:
  scenario: 1v0
  overrides: {obs: high_level, actions: high_level, action_set: seed002, action_mask: false, reward: seed002}
algo:
  name: dqn
  double: true
  advantage_learning: 0.9
  gamma: 0.99
  lr: 5.0e-4
  lr_end: 5.0e-5
  batch_size: 256
  buffer_size: 200000
  learning_starts: 5000
  train_every: 1
  gradient_steps: 8
  reward_scale: 0.001
  target_update: polyak
  tau: 0.01
  network: {hidden: [256, 256]}
  epsilon: {schedule: linear, start: 1.0, end: 0.01, steps: 300000}
train:
  seeds: 1
  num_envs: 256
  total_env_steps: 1310720
  chunk_env_steps: 65536
  eval_episodes: 1000
  eval_max_steps: 2000
  checkpoint_every: 2
