# The authors' SAC settings on their double pendulum (profile "paper"), for the
# SuPLE-model and quadratic cells of sweep_paper_double_pendulum.yaml: SB3's
# SAC with its defaults (256x256 networks, one environment, one update per
# step, learning_starts 100), their learning rate and discount, one seed. It
# shows whether our faster settings (sbx-sac, 64x64, 8 batched environments)
# change the answer. 100k steps, the authors' budget: their double-pendulum
# script reads total_timesteps from the one config.yml (100000) that all their
# tasks share. Our cells' learning curves give their test error at 100k steps
# too, so the comparison is at equal steps.
#
#   suple sweep docs/results/sweep_paper_double_pendulum_sb3.yaml --seeds 0 --workers 1
#   suple sweep docs/results/sweep_paper_double_pendulum_sb3.yaml --rewards suple-model --seeds 1 --workers 1
#
# SB3 with 256x256 on one core ran at 32-38 steps/s here (session 10, two runs
# side by side): about 32 training CPU-minutes per run.
results_dir: docs/results/runs/paper_double_pendulum_sb3
systems: [double_pendulum]
rewards: [suple-model, quadratic]
seeds: [0, 1]   # seed 1: suple-model only (session 10), to check seed 0
total_steps: 100000
workers: 2
train:
  profile: paper
  algorithm: sac
  n_envs: 1
  learning_rate: 4.04e-4
  gamma: 0.9707
  net_arch: [256, 256]
  batch_size: 256
  buffer_size: 1000000
  learning_starts: 100
  train_freq: 1
  gradient_steps: 1
  tau: 0.005
  eval_every: 10000
  checkpoint_every: 50000
