"""The smallest ``python -m baselines.train`` command lines the tests run."""

from __future__ import annotations

from pathlib import Path

TINY_HYPERPARAMS = [
    "n_envs:2",
    "n_steps:64",
    "batch_size:64",
    "n_epochs:1",
    'policy_kwargs:"dict(net_arch=[16])"',
]
"""Two envs, 64-step rollouts, one epoch and a net of 16 units: a run of seconds."""


def tiny_ppo_args(
    env_id: str,
    log: Path,
    steps: int,
    *extra: str,
    seed: int | None = None,
    eval_freq: int = 0,
    eval_episodes: int | None = None,
    save_freq: int = 0,
    progress_bar: bool = False,
) -> list[str]:
    """``--env ENV_ID --n-timesteps STEPS --log-dir LOG`` at verbosity 0 with
    :data:`TINY_HYPERPARAMS`: ``--seed`` and ``--eval-episodes`` only when given, the
    progress bar off unless ``progress_bar``, then ``extra`` (more flags)."""
    args = ["--env", env_id, "--n-timesteps", str(steps)]
    if seed is not None:
        args += ["--seed", str(seed)]
    args += ["--log-dir", str(log), "--eval-freq", str(eval_freq)]
    if eval_episodes is not None:
        args += ["--eval-episodes", str(eval_episodes)]
    args += ["--save-freq", str(save_freq), "--verbose", "0"]
    if not progress_bar:
        args.append("--no-progress-bar")
    return [*args, *extra, "--hyperparams", *TINY_HYPERPARAMS]
