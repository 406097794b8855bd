# SAC from SBX with one environment (n_envs: 1): the main sweep's first runs,
# before it moved to 8 batched environments (sweep_pendulum_cartpole.yaml), kept
# as the check that batching does not change what SAC learns (docs/rl.md).
# 4 of these 6 runs finished (suple-dataset seeds 1 and 2 were stopped).
#
#   suple sweep docs/results/sweep_pendulum_sbx_n1.yaml
#   suple table docs/results/runs/pendulum_sbx_n1
results_dir: docs/results/runs/pendulum_sbx_n1
systems: [pendulum]
rewards: [suple-model, suple-dataset]
seeds: 3
total_steps: 100000
workers: 2
train:                # the same for every run; TrainConfig's defaults except these two
  # SAC from SBX (JAX): the same algorithm and settings as SB3's, 2.5-3x faster
  # on a CPU (benchmarks/bench_train.py), so that 3 seeds fit this machine.
  # Seed 0 of the pendulum with SB3's SAC: sweep_stage1_pendulum_seed0.yaml.
  algorithm: sbx-sac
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
  gradient_steps: 1
  refit_every: 5000
  eval_every: 5000
  checkpoint_every: 10000
