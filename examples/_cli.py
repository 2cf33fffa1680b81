"""What the example scripts share: a workspace argument and positive counts.

``--workspace`` takes a shipped name (``SPSet08``) or the path of a workspace file of your
own, as ``hvff_gym.load_workspace`` does; a bad one is refused by argparse with the
loader's message.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import gymnasium as gym

import hvff_gym
from hvff_gym.envs import CUSTOM_ENV_ID, env_id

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
