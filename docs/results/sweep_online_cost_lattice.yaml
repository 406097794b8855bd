# Issue 13's online measurement with the lattice predictor (SampleLyapunov
# predictor="lattice": the local fits at a lattice's nodes, interpolated, no
# neighbour search per state and step), otherwise the settings of
# sweep_online_cost_lazy.yaml: one 300k-step double-pendulum run with the online
# SuPLE reward (refitted on the replay buffer every 10k steps, lazy landscape),
# seed 0. Its pair, the model-reward run, is sweep_online_cost_lattice_model.yaml,
# started at the same time beside it on this 2-core machine. Their result.json
# (train_cpu_seconds) and refits.csv are the measurement (docs/performance.md).
#
#   suple sweep docs/results/sweep_online_cost_lattice.yaml &
#   suple sweep docs/results/sweep_online_cost_lattice_model.yaml
results_dir: docs/results/runs/online_cost_lattice
systems: [double_pendulum]
rewards: [suple-online]
seeds: [0]
total_steps: 300000
workers: 1
train:
  profile: elbow
  algorithm: sbx-sac
  n_envs: 8
  horizon_seconds: 1.0
  learning_rate: 4.04e-4
  gamma: 0.9707
  net_arch: [64, 64]
  batch_size: 256
  learning_starts: 1000
  train_freq: 1
  gradient_steps: 8
  refit_every: 10000
  eval_every: 10000
  checkpoint_every: 50000
  predictor: lattice
