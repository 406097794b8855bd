# The pendulum and cart-pole experiment of issue 5 (docs/rl.md, "Experiment").
#
#   suple sweep docs/results/sweep_pendulum_cartpole.yaml        # 2 processes
#   suple table docs/results/runs/pendulum_cartpole --out docs/results/pendulum_cartpole
#
# Stop it at any time and run the same command again: finished runs are
# skipped, unfinished ones restart. 36 runs of 100k steps, about 1.2 h on two
# cores (sbx-sac, 8 batched environments), 10 min on 16.
results_dir: docs/results/runs/pendulum_cartpole   # relative to the current folder: run from the repository root; checkpoints stay out of git
systems: [pendulum, cartpole]
rewards:
  - suple-model       # SuPLE from the model (exact tangent map)
  - suple-dataset     # SuPLE from the built-in rest-start dataset <system>-rest
  - suple-online      # SuPLE refitted on the agent's replay buffer every 5000 steps
  - maxle-dataset     # MaxLE from the same dataset
  - quadratic
  - sparse
seeds: 3              # 0, 1, 2
total_steps: 100000
workers: 2
train:                # the same for every run; TrainConfig's defaults except these two
  # SAC from SBX (JAX): the same algorithm and settings as SB3's, 2.5-3x faster
  # on a CPU (benchmarks/bench_train.py), so that 3 seeds fit this machine.
  # Seed 0 of the pendulum with SB3's SAC: sweep_stage1_pendulum_seed0.yaml.
  algorithm: sbx-sac
  # 8 environments stepped as one batch (rl.vec_env.BatchedVecEnv), 8 updates
  # per step of the batch: still one update per transition, 2.5x faster than
  # one environment here (seed 0 of the pendulum learns the same; over 3 seeds
  # see docs/results/README.md and sweep_pendulum_sbx_n1.yaml).
  n_envs: 8
  # SuPLE/MaxLE horizon, chosen per system so that rest is not a local
  # maximum of the landscape (docs/rl.md, "The horizon, decided on evidence"):
  #   pendulum  0.4 s: rest 2.74, valley 0.20, upright 4.21 -> SAC stays at rest
  #             1.0 s: rest 0.00, rising monotonically to upright 3.63
  #   cart-pole 1.0 s: rest 1.53, valley 0.36 at 1.2 rad, upright 5.51 -> SAC
  #                    stays at rest (sweep_stage2_cartpole_seed0.yaml)
  #             2.0 s: rest 0.08, the minimum; rising in angle and speed, upright 5.08
  horizon_seconds: {pendulum: 1.0, cartpole: 2.0}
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
