# Issue 14: the double pendulum's data rewards from rest, trust="cap" against
# the plain ones: the chosen trust-aware option (docs/rl.md, "When to trust a data-driven reward"): outside the data's coverage no state pays more than the best covered one.
# The runs go into the plain sweep's folder (label suple-dataset+cap, ...), so
# one table holds both (the plain cells: sweep_physical_double_pendulum.yaml,
# same settings):
#
#   suple sweep docs/results/sweep_physical_double_pendulum.yaml --rewards suple-dataset suple-online
#   suple sweep docs/results/sweep_trust_double_pendulum.yaml
#   suple table docs/results/runs/physical_double_pendulum --out docs/results/physical_double_pendulum
#
# The physical profile (torque at both joints, 4 N·m each, from rest), the
# double pendulum a scripted reference solves (5/5 from rest,
# docs/results/reference_controllers.md).
# 6 runs of 300k steps: the 3 dataset runs about 6.5 CPU-minutes each after
# their 31^4 landscape (41 CPU-minutes once, cached; the coverage ratios of its
# grid about 70 s more, once, measured), the 3 online runs about an hour each.
results_dir: docs/results/runs/physical_double_pendulum
systems: [double_pendulum]
rewards: [suple-dataset, suple-online]
seeds: 3
total_steps: 300000
workers: 2
train:
  profile: physical
  trust: cap
  algorithm: sbx-sac
  n_envs: 8
  horizon_seconds: 1.0   # as sweep_double_pendulum.yaml (its comment says why)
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
