# Issue 14: the cart-pole's dataset SuPLE from rest, trust="optimistic" against the
# plain one: the novelty direction: outside the data's coverage every state pays the best covered value, so leaving the data pays.
# The runs go into the plain sweep's folder (label suple-dataset+optimistic), so one
# table holds both (the plain cell: sweep_pendulum_cartpole.yaml, same settings):
#
#   suple sweep docs/results/sweep_pendulum_cartpole.yaml --rewards suple-dataset
#   suple sweep docs/results/sweep_trust_cartpole_optimistic.yaml
#   suple table docs/results/runs/pendulum_cartpole --out docs/results/pendulum_cartpole
#
# The physical profile (rl.tasks; today's task, the plain cells' runs read as
# it), on which the scripted
# swing-up reaches upright (test error 0.665, reference_controllers.md).
# 3 runs of 100k steps, about 10 CPU-minutes each with sbx-sac.
results_dir: docs/results/runs/pendulum_cartpole
systems: [cartpole]
rewards: [suple-dataset]
seeds: 3
total_steps: 100000
workers: 2
train:
  profile: physical
  trust: optimistic
  algorithm: sbx-sac
  n_envs: 8
  horizon_seconds: 2.0   # as sweep_pendulum_cartpole.yaml (its comment says why)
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
