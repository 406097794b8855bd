# Is the double pendulum a question of steps? SuPLE-model from rest, seed 0,
# 1M steps instead of 300k, otherwise the settings of sweep_double_pendulum.yaml
# (whose seed-0 run at 300k swung the tip to 1.88 m without balancing; the
# model SuPLE pays 3.57 nat/s upright against the 2.42 its policy earned, so
# balancing is worth finding). About 22 CPU-minutes at 755 steps/s.
#
#   suple sweep docs/results/sweep_double_pendulum_1m.yaml
#   suple table docs/results/runs/double_pendulum_1m --out docs/results/double_pendulum_1m
results_dir: docs/results/runs/double_pendulum_1m
systems: [double_pendulum]
rewards: [suple-model]
seeds: [0]
total_steps: 1000000
workers: 1
train:
  profile: elbow       # the elbow-only acrobot these runs used (rl.tasks: "elbow")
  algorithm: sbx-sac
  n_envs: 8
  horizon_seconds: 1.0   # see sweep_double_pendulum.yaml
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
