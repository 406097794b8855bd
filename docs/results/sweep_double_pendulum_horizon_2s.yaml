# The horizon's effect on the learning curve (issue 6): SuPLE-model from rest,
# seed 0, 300k steps, at a 2-s horizon; everything else as in
# sweep_double_pendulum.yaml, whose 1-s run is the comparison. The landscape
# study behind the 1-s choice is docs/results/double_pendulum_horizon.py.
#
#   suple sweep docs/results/sweep_double_pendulum_horizon_2s.yaml
#   suple table docs/results/runs/double_pendulum_horizon_2s --out docs/results/double_pendulum_horizon_2s
results_dir: docs/results/runs/double_pendulum_horizon_2s
systems: [double_pendulum]
rewards: [suple-model]
seeds: [0]
total_steps: 300000
workers: 1
train:
  profile: elbow       # the elbow-only acrobot these runs used (rl.tasks: "elbow")
  algorithm: sbx-sac
  n_envs: 8
  horizon_seconds: 2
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
