# Seed 003's shot-success predictor (issue 20 section 3): python -m jaxsoccer.shot_predictor --config configs/shot_predictor.yaml
# Records the scripted attacker's shots against the scripted goalie (HFO's 1v1 spawn) and stationary
# shots from fixed spots with varied aim points, each against the full-speed and the half-speed goalie,
# then cross-validates the seed's network and logistic regression (10 x 10 stratified folds).
name: shot_predictor
num_envs: 1024
cycles: 200
datasets:
  - {name: attack, method: attack, goalie_speed: 1.0, shots: 20000, seed: 0}
  - {name: attack_half_speed_goalie, method: attack, goalie_speed: 0.5, shots: 20000, seed: 1}
  - {name: stationary, method: stationary, goalie_speed: 1.0, shots: 20000, seed: 2}
  - {name: stationary_half_speed_goalie, method: stationary, goalie_speed: 0.5, shots: 20000, seed: 3}
cv: {folds: 10, repeats: 10, seed: 0, net_epochs: 30, net_batch: 256, net_lr: 0.003, val_share: 0.1, C: 1.0}
# AttackNN: the scripted attacker shooting only where the model (fitted on all of `train_on`) rates
# its planned shot >= 0.5, against the same goalie, next to the ungated attacker (2000 trials each)
deploy:
  - {name: attacknn, model: network, train_on: attack, goalie_speed: 1.0, trials: 2000}
  - {name: attacknn_half_speed_goalie, model: network, train_on: attack_half_speed_goalie, goalie_speed: 0.5, trials: 2000}
  - {name: logistic_gate, model: logistic, train_on: attack, goalie_speed: 1.0, trials: 2000}
