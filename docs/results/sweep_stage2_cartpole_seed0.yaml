# Stage 2 of sweep_pendulum_cartpole.yaml: the cart-pole, every reward, seed 0 (1-s horizon).
# Same results_dir and settings as the full sweep, so the full sweep later
# skips these runs. Run first because it compares all six rewards at once.
#
#   suple sweep docs/results/sweep_stage2_cartpole_seed0.yaml
results_dir: docs/results/runs/pendulum_cartpole_sb3_seed0
systems: [cartpole]
rewards:
  - suple-model       # SuPLE from the model (exact tangent map)
  - suple-dataset     # SuPLE from the built-in rest-start dataset <system>-rest
  - suple-online      # SuPLE refitted on the agent's replay buffer every 5000 steps
  - maxle-dataset     # MaxLE from the same dataset
  - quadratic
  - sparse
seeds: [0]
total_steps: 100000
workers: 1
train:                # exactly the full sweep's (see sweep_pendulum_cartpole.yaml)
  horizon_seconds: 1.0
  learning_rate: 4.04e-4
  gamma: 0.9707
  net_arch: [64, 64]
  batch_size: 256
  learning_starts: 1000
  train_freq: 1
  gradient_steps: 1
  refit_every: 5000
  eval_every: 5000
  checkpoint_every: 10000
