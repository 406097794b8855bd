# The double pendulum experiment of issue 6 (docs/rl.md, "The double pendulum"):
# six rewards from rest, 3 seeds, 300k steps each.
#
#   suple sweep docs/results/sweep_double_pendulum.yaml
#   suple sweep docs/results/sweep_double_pendulum_random_reset.yaml   # auxiliary exploration
#   suple table docs/results/runs/double_pendulum --out docs/results/double_pendulum
#
# 18 runs of 300k steps: about 5 CPU-hours with sbx-sac and 8 batched
# environments (6.5 CPU-minutes of training per run, measured; the 3
# suple-online runs about an hour each, their landscape refits dominate),
# about an hour on 16 cores. This 2-core machine ran seed 0 of a few rewards
# (sweep_stage_double_pendulum*_seed0.yaml). Stop and rerun at any time.
results_dir: docs/results/runs/double_pendulum
systems: [double_pendulum]
rewards: [suple-model, suple-dataset, suple-online, maxle-dataset, quadratic, sparse]
seeds: 3
total_steps: 300000
workers: 2
train:
  profile: elbow       # the elbow-only acrobot these runs used (rl.tasks: "elbow")
  algorithm: sbx-sac
  n_envs: 8            # 8 environments stepped as one batch, 8 updates per batch step
  # 1 s, not the paper's 2 s: along the straight swing-up line (theta2 = 0, at
  # rest) SuPLE rises monotonically from rest (0.71 nat/s) to 2.47 at theta1 = 2.5
  # rad and reaches 3.57 upright, and rest is not a local maximum; at 2 s the line
  # is flat to theta1 = 2 rad with a dip below rest (0.61), at 0.5 s rest is a
  # local maximum (2.58) with a valley of 0.60 on the way up
  # (docs/results/double_pendulum_horizon.py).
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
