# Issue 13's online measurement, again after the lazy landscape (rl.lazy_landscape:
# a refit computes only the grid nodes its lookups read), same settings: one 300k-step double-pendulum run with the
# online SuPLE reward (a landscape refitted on the replay buffer every 10k
# steps, the blended predictor) beside one with the model's, same settings as
# sweep_double_pendulum.yaml, seed 0, both on this 2-core machine side by side.
# Their result.json (train_cpu_seconds) and the online run's refits.csv
# (seconds per refit) are the measurement (docs/performance.md).
#
#   suple sweep docs/results/sweep_online_cost_lazy.yaml
results_dir: docs/results/runs/online_cost_lazy
systems: [double_pendulum]
rewards: [suple-model, suple-online]
seeds: [0]
total_steps: 300000
workers: 2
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
