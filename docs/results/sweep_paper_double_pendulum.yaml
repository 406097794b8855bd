# The authors' double pendulum (profile "paper", rl.tasks): elbow torque ±7 N·m,
# one explicit Euler step of 0.1 s, rates clipped at ±4 and ±1 rad/s, their
# reset (link 1 hanging, elbow folded, rates in ±4), log2 SuPLE at the nearest
# point of a 41^4 grid at their 2-s horizon (landscape of 200 RK4 steps of
# 10 ms). Six rewards x 3 seeds x 300k steps, tests from the profile's reset.
#
#   suple sweep docs/results/sweep_paper_double_pendulum.yaml
#   suple sweep docs/results/sweep_paper_double_pendulum_random_reset.yaml
#   suple sweep docs/results/sweep_paper_double_pendulum_sb3.yaml   # the authors' SAC settings
#   suple table docs/results/runs/paper_double_pendulum --out docs/results/paper_double_pendulum
#
# Not run yet. Budget as sweep_double_pendulum.yaml (about 5 CPU-hours), plus
# the 41^4 model landscape once (2.8 million states: about 15 CPU-minutes,
# cached) and the dataset landscapes once each.
results_dir: docs/results/runs/paper_double_pendulum
systems: [double_pendulum]
rewards: [suple-model, suple-dataset, suple-online, maxle-dataset, quadratic, sparse]
seeds: 3
total_steps: 300000
workers: 2
train:
  profile: paper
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
