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

import numpy as np
from _cli import OUTCOME_TEXT, label, make_env, positive_int, workspace

from hvff_gym.policies import SCRIPTED_POLICIES
from hvff_gym.policies.rollout import Step, rollout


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
    if every < 1:
        raise ValueError(f"every must be >= 1, got {every!r}")
    env = make_env(
        workspace,
        render_mode="rgb_array",
        **({} if max_steps is None else {"max_episode_steps": max_steps}),
    )
    policy = SCRIPTED_POLICIES[policy_name].from_env(env)
    env.unwrapped.add_overlay(policy.draw)  # type: ignore[attr-defined]
    frames: list[np.ndarray] = []

    def keep_frame(step: Step) -> None:
        if step.index % every == 0 or step.done:  # the last frame always
            frame = env.render()
            assert isinstance(frame, np.ndarray)
            frames.append(frame)

    run = rollout(env, policy, seed=seed, on_step=keep_frame, record=False)
    info = run.info
    env.close()
    out_dir.mkdir(parents=True, exist_ok=True)
    stem = out_dir / f"{label(workspace)}-{policy_name}"
    _save(frames, stem)
    print(
        f"{policy_name} on {label(workspace)}: {OUTCOME_TEXT[run.outcome]} after "
        f"{run.steps} steps, path "
        f"{info['path_length_m']:.2f} m; wrote {stem}.gif and {stem}.png"
    )


def _save(frames: list[np.ndarray], stem: Path) -> None:
    import os

    os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
    import pygame

    pygame.image.save(pygame.surfarray.make_surface(frames[-1].swapaxes(0, 1)), f"{stem}.png")
    try:
        from PIL import Image
    except ImportError:  # the GIF needs the "plot" extra (pillow); the PNG does not
        return
    images = [Image.fromarray(f).quantize(colors=128) for f in frames]
    images[0].save(
        f"{stem}.gif", save_all=True, append_images=images[1:], duration=80, loop=0, optimize=True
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
