"""Run one episode and write a picture of it (PNG of the last frame, and a GIF).

    python examples/run_episode.py --workspace SPSet01 --out examples/out
    python examples/run_episode.py --workspace my_room.json --max-steps 300

``--workspace`` is a shipped name or a workspace file of your own; outputs are named after
it (``<name>.png``, ``<name>.gif``, the file's stem for a file).

The robot is driven by ``potential_field_heuristic``, a pure potential field on the range
readings: it reaches the goal in open fields and gets trapped by concave obstacles, which
is the problem the paper's HVFF sets out to solve.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from _cli import OUTCOME_TEXT, label, make_env, positive_int, workspace

from hvff_gym.envs.heuristic import potential_field_heuristic
from hvff_gym.policies.base import Info
from hvff_gym.policies.rollout import Step, rollout
from hvff_gym.sim.config import RangeSensorConfig


class HeuristicPolicy:
    """``potential_field_heuristic`` as a policy (memoryless: nothing to reset)."""

    def __init__(self, sensor: RangeSensorConfig) -> None:
        self.sensor = sensor

    def reset(self, observation: np.ndarray, info: Info, *, seed: int | None = None) -> None:
        """Nothing to forget."""

    def act(self, observation: np.ndarray, info: Info) -> np.ndarray:
        """The heuristic's wheel command from the ranges."""
        return potential_field_heuristic(observation, self.sensor)


def run(
    workspace: str, out_dir: Path, seed: int, gif_every: int, max_steps: int | None = None
) -> Path:
    """Run one episode of the heuristic on ``workspace``; return the PNG's path.

    ``workspace`` is a shipped name or a file; ``max_steps`` truncates the episode earlier
    than the env's own limit.
    """
    if gif_every < 1:
        raise ValueError(f"gif_every must be >= 1, got {gif_every!r}")
    env = make_env(
        workspace,
        render_mode="rgb_array",
        **({} if max_steps is None else {"max_episode_steps": max_steps}),
    )
    policy = HeuristicPolicy(env.unwrapped.sensor)  # type: ignore[attr-defined]
    frames: list[np.ndarray] = []

    def keep_frame(step: Step) -> None:
        if step.index % gif_every == 0 or step.done:  # the last frame always
            frame = env.render()
            assert isinstance(frame, np.ndarray)
            frames.append(frame)

    run = rollout(env, policy, seed=seed, on_step=keep_frame, record=False)
    info = run.info
    last = frames[-1]
    env.close()

    out_dir.mkdir(parents=True, exist_ok=True)
    name = label(workspace)
    png = out_dir / f"{name}.png"
    _save_png(last, png)
    gif = _save_gif(frames, out_dir / f"{name}.gif")
    print(
        f"{name}: {OUTCOME_TEXT[run.outcome]} after {run.steps} steps ({info['time_s']:.1f} s), "
        f"path {info['path_length_m']:.2f} m, {info['distance_to_goal']:.2f} m from the goal"
    )
    print(f"wrote {png}" + (f" and {gif}" if gif else ""))
    return png


def _save_png(frame: np.ndarray, path: Path) -> None:
    import os

    os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
    import pygame

    pygame.image.save(pygame.surfarray.make_surface(frame.swapaxes(0, 1)), str(path))


def _save_gif(frames: list[np.ndarray], path: Path) -> Path | None:
    try:
        from PIL import Image
    except ImportError:  # the GIF needs the "plot" extra; the PNG does not
        return None
    images = [Image.fromarray(f) for f in frames]
    images[0].save(path, save_all=True, append_images=images[1:], duration=100, loop=0)
    return path


def main(argv: Sequence[str] | None = None) -> None:
    """Parse arguments and run."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--workspace",
        default="SPSet01",
        type=workspace,
        help="a shipped name or a workspace file (default: SPSet01)",
    )
    parser.add_argument("--out", type=Path, default=Path("examples/out"))
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--gif-every", type=positive_int, default=5, help="steps between GIF frames (default: 5)"
    )
    parser.add_argument(
        "--max-steps",
        type=positive_int,
        default=None,
        help="end the episode after this many steps (default: the env's limit)",
    )
    args = parser.parse_args(argv)
    run(args.workspace, args.out, args.seed, args.gif_every, args.max_steps)


if __name__ == "__main__":
    main()
