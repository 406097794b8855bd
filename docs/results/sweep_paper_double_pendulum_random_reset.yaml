# The authors' double pendulum with their random-reset mode (auxiliary exploration):
# everything as sweep_paper_double_pendulum.yaml, training episodes from random states.
#
#
#   suple sweep docs/results/sweep_paper_double_pendulum.yaml
#   suple sweep docs/results/sweep_paper_double_pendulum_random_reset.yaml
#   suple sweep docs/results/sweep_paper_double_pendulum_sb3.yaml   # the authors' SAC settings
#   suple table docs/results/runs/paper_double_pendulum_random_reset --out docs/results/paper_double_pendulum_random_reset
#
# All 18 runs committed: session 9 every cell but suple-online (1.53
# training CPU-hours, 5.7-6.2 CPU-minutes per run); session 10 suple-online
#   suple sweep docs/results/sweep_paper_double_pendulum_random_reset.yaml --rewards suple-online --workers 1
# (13.5-18.8 CPU-minutes per run).
results_dir: docs/results/runs/paper_double_pendulum_random_reset
systems: [double_pendulum]
rewards: [suple-model, suple-dataset, suple-online, maxle-dataset, quadratic, sparse]
seeds: 3
total_steps: 300000
workers: 2
train:
  profile: paper
  random_reset: true   # their close_to_goal mode: angles anywhere, rates in ±4; tests from their reset
  algorithm: sbx-sac
  n_envs: 8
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
