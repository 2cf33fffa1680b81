# baselines/models/ppo/HVFF-SPSet08-v0 (the SPSet08 specialist): its card's command without
# --seed and --log-dir.
name: ppo-spset08
trainer: ppo
description: SB3 PPO on SPSet08 alone (exploring starts), stopped at 2 evaluations of 100 %.
args:
  env: HVFF-SPSet08-v0
  stop-success-rate: 1.0
  stop-after-evals: 2
  torch-threads: 1
  verbose: 0
