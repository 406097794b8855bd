# The physical double pendulum (profile "physical", rl.tasks): torque at both
# joints, 4 N·m each, rest starts, RK4 with 10 substeps; its scripted
# reference (rl.controllers.DoublePendulumSwingUp) swings up from rest in 5/5
# test trajectories (docs/results/reference_controllers.md). Six rewards x 3
# seeds x 300k steps, training from random resets (auxiliary exploration; tests from rest).
#
#   suple sweep docs/results/sweep_physical_double_pendulum_random_reset.yaml
#   suple table docs/results/runs/physical_double_pendulum_random_reset --out docs/results/physical_double_pendulum_random_reset
#
# All 18 runs committed (sessions 7-9; 3.74 training CPU-hours, 1.43 of them
# in the three online runs).
results_dir: docs/results/runs/physical_double_pendulum_random_reset
systems: [double_pendulum]
rewards: [suple-model, suple-dataset, suple-online, maxle-dataset, quadratic, sparse]
seeds: 3
total_steps: 300000
workers: 2
train:
  profile: physical
  random_reset: true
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
