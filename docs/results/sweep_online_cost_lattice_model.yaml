# The model-reward run of issue 13's online measurement with the lattice
# predictor: the settings of sweep_online_cost_lattice.yaml (and of
# sweep_online_cost_lazy.yaml), the SuPLE reward from the model's landscape,
# started at the same time beside that file's online run on this 2-core machine,
# into the same results folder.
#
#   suple sweep docs/results/sweep_online_cost_lattice.yaml &
#   suple sweep docs/results/sweep_online_cost_lattice_model.yaml
results_dir: docs/results/runs/online_cost_lattice
systems: [double_pendulum]
rewards: [suple-model]
seeds: [0]
total_steps: 300000
workers: 1
train:
  profile: elbow
  algorithm: sbx-sac
  n_envs: 8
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
