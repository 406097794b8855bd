# The authors' pendulum and cart-pole (profile "paper", rl.tasks; docs/rl.md,
# "Task profiles"): their step, clipping, limits, resets (random rates), log2
# rewards read at the nearest point of a 41-point grid at their 0.4-s horizon,
# their quadratic and sparse forms. Otherwise the settings of
# sweep_pendulum_cartpole.yaml. Tests start from the profile's reset.
#
#   suple sweep docs/results/sweep_paper_pendulum_cartpole.yaml
#   suple table docs/results/runs/paper_pendulum_cartpole --out docs/results/paper_pendulum_cartpole
#
# 36 runs of 100k steps (not run yet): about 1.2 h on two cores with sbx-sac
# and 8 batched environments, as sweep_pendulum_cartpole.yaml. Stop and rerun
# at any time: finished runs are skipped.
results_dir: docs/results/runs/paper_pendulum_cartpole
systems: [pendulum, cartpole]
rewards:
  - suple-model       # SuPLE from the model: the authors' precomputed landscape, recomputed
  - suple-dataset     # SuPLE from the profile's dataset <system>-paper (their resets)
  - suple-online      # SuPLE refitted on the agent's replay buffer every 5000 steps
  - maxle-dataset     # MaxLE from the same dataset
  - quadratic         # -((pi - theta)^2 + 0.02005 theta_dot^2), theirs
  - sparse            # 1 where cos(theta - pi) >= 0.999, theirs
seeds: 3              # 0, 1, 2
total_steps: 100000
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
  refit_every: 5000
  eval_every: 5000
  checkpoint_every: 10000
