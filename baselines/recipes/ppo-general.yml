# baselines/models/ppo/HVFF-Random-v0 (ppo-general): its card's command without --seed and
# --log-dir (the sweep adds --resume: a killed seed continues from its latest checkpoint).
name: ppo-general
trainer: ppo
description: SB3 PPO on HVFF-Random-v0 (a new procedural workspace every episode), 3M steps.
args:
  env: HVFF-Random-v0
  torch-threads: 1
  verbose: 0
