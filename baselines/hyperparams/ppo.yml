# PPO hyperparameters in rl-zoo3's format: one entry per env id.
# Read by baselines/train.py (python -m baselines.train --algo ppo --env <id>).
# The shipped models in baselines/models/ppo/ were trained with exactly these entries (see
# each model card for its command); baselines/README.md, "What we tried", says why each
# setting is what it is.
#
# Specialists: one per Table 2 workspace, a 1.5M-step budget each (trained with
# --stop-success-rate 1.0, they stopped after 150k-300k). The reward measures progress along
# the collision-free path (progress_metric: geodesic): with the straight-line default a
# first SPSet05 run never reached the goal in 1.5M steps. Episodes last up to 1,600 steps
# (SPSet08), hence gamma 0.995 (a horizon of ~200 steps) and rollouts of 8 x 512 steps.
# Floats are written with a dot and a signed exponent (PyYAML reads 3e-4 as a string).

HVFF-SPSet01-v0: &specialist
  n_envs: 8
  n_timesteps: 1500000
  policy: MlpPolicy
  policy_kwargs: "dict(net_arch=dict(pi=[128, 128], vf=[128, 128]), log_std_init=-0.5)"
  normalize: true
  env_kwargs: {"reward": {"progress_metric": "geodesic"}}
  n_steps: 512
  batch_size: 256
  n_epochs: 10
  gamma: 0.995
  gae_lambda: 0.95
  learning_rate: 3.0e-4
  clip_range: 0.2
  ent_coef: 0.001
  vf_coef: 0.5
  max_grad_norm: 0.5

HVFF-SPSet02-v0:
  <<: *specialist

HVFF-SPSet04-v0:
  <<: *specialist

HVFF-SPSet05-v0:
  <<: *specialist

HVFF-SPSet06-v0:
  <<: *specialist

HVFF-SPSet07-v0:
  <<: *specialist

# SPSet08 without help: 1.1M steps, not one of 770 training episodes reached the goal (it
# learned to stop beside the goal pocket's wall). Starting half of the episodes anywhere
# (training only; evaluation starts at the workspace's start) shows it the way in.
HVFF-SPSet08-v0:
  <<: *specialist
  env_wrapper: [{"hvff_gym.envs.wrappers.ExploringStarts": {"probability": 0.5}}]

# Generalist: a new procedural workspace every episode (up to 2,800 steps), 3M steps.
# With the specialists' gamma 0.995 (a horizon of ~200 steps), a first run learned to stop
# beside obstacles: stopping costs ~2 in discounted time penalty, a risky turn -10. gamma
# 0.999 lets the time penalty and the goal bonus count over the whole episode.
HVFF-Random-v0:
  <<: *specialist
  n_timesteps: 3000000
  gamma: 0.999
  gae_lambda: 0.98
  env_kwargs: {"procedural": {"difficulty": 0.5}, "reward": {"progress_metric": "geodesic"}}
