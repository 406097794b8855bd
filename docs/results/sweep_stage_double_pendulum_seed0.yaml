# What this 2-core machine could afford of sweep_double_pendulum.yaml: seed 0
# of five rewards from rest (all but suple-online). They ran beside
# sweep_stage_double_pendulum_random_reset_seed0.yaml after the pendulum and
# cart-pole sweep (9 runs on 2 cores); the other rewards and seeds, and
# suple-online (its 15^4 landscape refits cost about 2 minutes each, 30 per
# run), are left for a larger machine. Same results_dir and settings as the
# full sweep, which therefore skips these runs.
#
#   suple sweep docs/results/sweep_stage_double_pendulum_seed0.yaml
results_dir: docs/results/runs/double_pendulum
systems: [double_pendulum]
rewards: [suple-model, suple-dataset, maxle-dataset, quadratic, sparse]
seeds: [0]
total_steps: 300000
workers: 2
train:
  profile: elbow       # the elbow-only acrobot these runs used (rl.tasks: "elbow")
  algorithm: sbx-sac
  n_envs: 8            # 8 environments stepped as one batch, 8 updates per batch step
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
