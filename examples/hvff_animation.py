"""Run HVFF on a workspace and write an animation (GIF) with its internal state drawn.

    python examples/hvff_animation.py --workspace SPSet08 --out examples/out
    python examples/hvff_animation.py --workspace my_room.json --policy hvff+

``--workspace`` is a shipped name or a workspace file of your own; the outputs are
``<name>-<policy>.gif`` and ``.png`` (the file's stem for a file).

The overlay shows what HVFF computed: the pockets of the known obstacles (orange) and their
mouths p-p', the virtual obstacle next to the start (magenta bar), the virtual goals VG1..n
(grey once passed), the certainty grid in the active window, and the attractive (green),
repulsive (red) and resultant (blue) forces.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path

import gymnasium as gym
from _cli import OUTCOME_TEXT, label, positive_int, record_episode, save_gif, save_png, workspace

from hvff_gym.envs import unwrap
from hvff_gym.policies import SCRIPTED_POLICIES
from hvff_gym.policies.base import Policy


def run(
    workspace: str,
    policy_name: str,
    out_dir: Path,
    seed: int,
    every: int,
    max_steps: int | None = None,
) -> None:
    """Run one episode, save ``<workspace>-<policy>.gif`` and its last frame as PNG.

    ``workspace`` is a shipped name or a file; ``max_steps`` truncates the episode earlier
    than the env's own limit.
    """

    def make_policy(env: gym.Env) -> Policy:
        policy = SCRIPTED_POLICIES[policy_name].from_env(env)
        unwrap(env).add_overlay(policy.draw)
        return policy

    run, frames = record_episode(workspace, make_policy, seed, every, max_steps)
    info = run.info
    out_dir.mkdir(parents=True, exist_ok=True)
    stem = out_dir / f"{label(workspace)}-{policy_name}"
    save_png(frames[-1], Path(f"{stem}.png"))
    save_gif(frames, Path(f"{stem}.gif"), duration_ms=80, colors=128, optimize=True)
    print(
        f"{policy_name} on {label(workspace)}: {OUTCOME_TEXT[run.outcome]} after "
        f"{run.steps} steps, path "
        f"{info['path_length_m']:.2f} m; wrote {stem}.gif and {stem}.png"
    )


def main(argv: Sequence[str] | None = None) -> None:
    """Parse arguments and run."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--workspace",
        default="SPSet08",
        type=workspace,
        help="a shipped name or a workspace file (default: SPSet08)",
    )
    parser.add_argument("--policy", default="hvff", choices=sorted(SCRIPTED_POLICIES))
    parser.add_argument("--out", type=Path, default=Path("examples/out"))
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--every", type=positive_int, default=8, help="steps between GIF frames (default: 8)"
    )
    parser.add_argument(
        "--max-steps",
        type=positive_int,
        default=None,
        help="end the episode after this many steps (default: the env's limit)",
    )
    args = parser.parse_args(argv)
    run(args.workspace, args.policy, args.out, args.seed, args.every, args.max_steps)


if __name__ == "__main__":
    main()
