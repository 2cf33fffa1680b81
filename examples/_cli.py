"""What the example scripts share: a workspace argument, positive counts, one recorded
episode and the PNG/GIF writers.

``--workspace`` takes a shipped name (``SPSet08``) or the path of a workspace file of your
own, as ``hvff_gym.load_workspace`` does; a bad one is refused by argparse with the
loader's message.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import hvff_gym
from hvff_gym.envs import CUSTOM_ENV_ID, env_id
from hvff_gym.policies.base import Policy
from hvff_gym.policies.rollout import Rollout, Step, rollout

OUTCOME_TEXT: dict[str, str] = {
    "success": "reached the goal",
    "collision": "collided",
    "timeout": "timed out",
}
"""How the examples print a :class:`~hvff_gym.policies.rollout.Rollout`'s outcome."""


def positive_int(text: str) -> int:
    """An argparse type: an integer >= 1 (a step count or a frame interval)."""
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be a positive integer (1, 2, ...), got {text!r}")
    return value


def workspace(text: str) -> str:
    """An argparse type: a shipped workspace name or a workspace file, checked by loading it."""
    try:
        hvff_gym.load_workspace(text)
    except hvff_gym.WorkspaceError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None
    return text


def is_shipped(name_or_path: str) -> bool:
    """Whether ``name_or_path`` names a shipped workspace (rather than a file)."""
    return name_or_path in hvff_gym.shipped_workspace_names()


def label(name_or_path: str) -> str:
    """What output files are named after: the shipped name, or the file's stem."""
    return name_or_path if is_shipped(name_or_path) else Path(name_or_path).stem


def make_env(name_or_path: str, **kwargs: Any) -> gym.Env:
    """``HVFF-<name>-v0`` for a shipped name, else ``HVFF-Custom-v0`` on the file."""
    if is_shipped(name_or_path):
        return gym.make(env_id(name_or_path), **kwargs)
    return gym.make(CUSTOM_ENV_ID, workspace=name_or_path, **kwargs)


def record_episode(
    workspace: str,
    make_policy: Callable[[gym.Env], Policy],
    seed: int,
    every: int,
    max_steps: int | None = None,
) -> tuple[Rollout, list[np.ndarray]]:
    """One ``rgb_array`` episode of ``make_policy(env)`` on ``workspace``: the rollout and
    every ``every``-th frame (the last one always); ``max_steps`` truncates it earlier than
    the env's own limit."""
    if every < 1:
        raise ValueError(f"every must be >= 1, got {every!r}")
    env = make_env(
        workspace,
        render_mode="rgb_array",
        **({} if max_steps is None else {"max_episode_steps": max_steps}),
    )
    policy = make_policy(env)
    frames: list[np.ndarray] = []

    def keep_frame(step: Step) -> None:
        if step.index % every == 0 or step.done:
            frame = env.render()
            assert isinstance(frame, np.ndarray)
            frames.append(frame)

    run = rollout(env, policy, seed=seed, on_step=keep_frame, record=False)
    env.close()
    return run, frames


def save_png(frame: np.ndarray, path: Path) -> None:
    """Write one ``(H, W, 3)`` frame as a PNG (pygame, no display)."""
    import os

    os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
    import pygame

    pygame.image.save(pygame.surfarray.make_surface(frame.swapaxes(0, 1)), str(path))


def save_gif(
    frames: list[np.ndarray],
    path: Path,
    *,
    duration_ms: int,
    colors: int | None = None,
    optimize: bool | None = None,
) -> Path | None:
    """Write ``frames`` as a looping GIF; None without pillow (the ``plot`` extra).

    ``colors`` quantizes each frame first; ``optimize`` None leaves pillow's default.
    """
    try:
        from PIL import Image
    except ImportError:
        return None
    images = [Image.fromarray(f) for f in frames]
    if colors is not None:
        images = [im.quantize(colors=colors) for im in images]
    extra: dict[str, Any] = {} if optimize is None else {"optimize": optimize}
    images[0].save(
        path, save_all=True, append_images=images[1:], duration=duration_ms, loop=0, **extra
    )
    return path
