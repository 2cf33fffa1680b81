"""Stable-Baselines3 baselines for hvff_gym: training script and hyperparameters.

Run from the repository root: ``python -m baselines.train --algo ppo --env HVFF-SPSet08-v0``.
Needs the ``rl`` extra (``pip install -e '.[rl]'``).
"""
