# The physical double pendulum (profile "physical", rl.tasks): torque at both
# joints, 4 N·m each, rest starts, RK4 with 10 substeps; its scripted
# reference (rl.controllers.DoublePendulumSwingUp) swings up from rest in 5/5
# test trajectories (docs/results/reference_controllers.md). Six rewards x 3
# seeds x 300k steps.
#
#   suple sweep docs/results/sweep_physical_double_pendulum.yaml
#   suple table docs/results/runs/physical_double_pendulum --out docs/results/physical_double_pendulum
#
# All 18 runs committed: 4.8 training CPU-hours (online 29-48 CPU-minutes each,
# the others 10-13), sessions 6 and 7; a rerun skips finished runs.
results_dir: docs/results/runs/physical_double_pendulum
systems: [double_pendulum]
rewards: [suple-model, suple-dataset, suple-online, maxle-dataset, quadratic, sparse]
seeds: 3
total_steps: 300000
workers: 2
train:
  profile: physical
  algorithm: sbx-sac
  n_envs: 8
  # 1 s, the horizon the elbow-only sweeps chose (docs/rl.md); not re-chosen for
  # the fully actuated variant.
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
