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
from typing import ClassVar

import numpy as np
from _cli import OUTCOME_TEXT, label, positive_int, record_episode, save_gif, save_png, workspace

from hvff_gym.envs import unwrap
from hvff_gym.envs.heuristic import potential_field_heuristic
from hvff_gym.policies.base import Info, Information, Planner
from hvff_gym.sim.config import RangeSensorConfig


class HeuristicPolicy:
    """``potential_field_heuristic`` as a policy (memoryless: nothing to reset)."""

    information: ClassVar[Information] = "sensors"
    planner: ClassVar[Planner] = "none"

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
    run, frames = record_episode(
        workspace, lambda env: HeuristicPolicy(unwrap(env).sensor), seed, gif_every, max_steps
    )
    info = run.info
    last = frames[-1]

    out_dir.mkdir(parents=True, exist_ok=True)
    name = label(workspace)
    png = out_dir / f"{name}.png"
    save_png(last, png)
    gif = save_gif(frames, out_dir / f"{name}.gif", duration_ms=100)
    print(
        f"{name}: {OUTCOME_TEXT[run.outcome]} after {run.steps} steps ({info['time_s']:.1f} s), "
        f"path {info['path_length_m']:.2f} m, {info['distance_to_goal']:.2f} m from the goal"
    )
    print(f"wrote {png}" + (f" and {gif}" if gif else ""))
    return png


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
