"""Draw the documentation's gallery from the code: every scripted policy on a few workspaces.

    python docs/gallery.py [--out docs/images/gallery] [--workspaces SPSet05,Fig3a-Star]

``make docs-figures`` runs it. For each policy of :data:`hvff_gym.policies.SCRIPTED_POLICIES`
and each shipped learned generalist (built as ``hvff-bench`` builds it,
:func:`hvff_gym.bench.registry.make_policy`; ``ppo``'s specialists are one per workspace and
left out) it runs trial 0 (``seed=0``) on each workspace through the one episode loop
(:func:`hvff_gym.policies.rollout.rollout`), renders the last frame headless
(``render_mode="rgb_array"``, no display) with the policy's own overlay and the robot's
trail, and writes the frames side by side as ``<out>/<policy>.png``, captioned with the
outcome. It also writes ``<out>/index.md``, the table of outcomes that the Gallery page
includes, so the captions come from the same run as the pictures, and the site's favicon
(``docs/images/favicon.png``: HVFF's frame on the first workspace, shrunk). Nothing is trained or
downloaded; on 2 cores it takes about a minute.
"""

from __future__ import annotations

import argparse
import os
import time
from collections.abc import Sequence
from pathlib import Path

import gymnasium as gym
import numpy as np

os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")

DOCS = Path(__file__).resolve().parent
DEFAULT_OUT = DOCS / "images" / "gallery"
DEFAULT_WORKSPACES = ("SPSet05", "Fig3a-Star")
"""A U trap on the line of sight (Table 2's search space 5) and a star with pockets."""
FAVICON = DOCS / "images" / "favicon.png"
FAVICON_PX = 48
FRAME_PX = 320
"""Long side of each rendered frame [px]: small files, still readable."""
TRAIL_RGB = (0, 114, 178)


def episode_frame(policy_name: str, workspace: str, seed: int = 0) -> tuple[np.ndarray, str]:
    """The last ``rgb_array`` frame of trial ``seed`` of ``policy_name`` on ``workspace``,
    with the policy's overlay and the trail, and the episode's outcome."""
    import hvff_gym  # noqa: F401  (registers the envs)
    from hvff_gym.bench.registry import make_policy
    from hvff_gym.envs import unwrap
    from hvff_gym.policies.rollout import Step, rollout

    env = gym.make(f"HVFF-{workspace}-v0", render_mode="rgb_array", render_long_side_px=FRAME_PX)
    policy = make_policy(policy_name, env)
    trail: list[tuple[float, float]] = []
    draw = getattr(policy, "draw", None)
    if draw is not None:  # the learned policies draw nothing of their own
        unwrap(env).add_overlay(draw)
    unwrap(env).add_overlay(lambda canvas: canvas.polyline(trail, TRAIL_RGB, width_px=2))
    frames: list[np.ndarray] = []

    def keep(step: Step) -> None:
        x, y, _ = step.info["pose"]
        trail.append((float(x), float(y)))
        if step.terminated or step.truncated:
            frame = env.render()
            assert isinstance(frame, np.ndarray)
            frames.append(frame)

    run = rollout(env, policy, seed=seed, on_step=keep, record=False)
    env.close()
    return frames[-1], f"{run.outcome} after {run.steps} steps"


def save_png(frame: np.ndarray, path: Path) -> None:
    """Write one ``(H, W, 3)`` uint8 frame as an optimised PNG."""
    from PIL import Image

    Image.fromarray(frame).save(path, optimize=True)


def gallery_policies() -> list[str]:
    """Every scripted policy, then the shipped learned generalists."""
    from hvff_gym.bench.registry import PPO_SPECIALIST, SENSORS_ONLY_LEARNED, SHIPPED_LEARNED
    from hvff_gym.policies import SCRIPTED_POLICIES

    learned = [p for p in (*SHIPPED_LEARNED, *SENSORS_ONLY_LEARNED) if p != PPO_SPECIALIST]
    return [*SCRIPTED_POLICIES, *learned]


def main(argv: Sequence[str] | None = None) -> int:
    """Write the gallery; print one line per image."""

    parser = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT)
    parser.add_argument("--workspaces", default=",".join(DEFAULT_WORKSPACES))
    parser.add_argument("--policies", default=",".join(gallery_policies()))
    args = parser.parse_args(argv)
    workspaces = [w for w in args.workspaces.split(",") if w]
    policies = [p for p in args.policies.split(",") if p]
    args.out.mkdir(parents=True, exist_ok=True)
    rows = []
    start = time.perf_counter()
    for name in policies:
        frames, outcomes = [], []
        for workspace in workspaces:
            frame, outcome = episode_frame(name, workspace)
            frames.append(frame)
            outcomes.append(outcome)
        gap = np.full((frames[0].shape[0], 8, 3), 255, dtype=np.uint8)
        strip = np.concatenate([part for f in frames for part in (f, gap)][:-1], axis=1)
        save_png(strip, args.out / f"{name}.png")
        if name == "hvff":
            from PIL import Image

            Image.fromarray(frames[0]).resize((FAVICON_PX, FAVICON_PX)).save(FAVICON)
        rows.append((name, outcomes))
        print(
            f"{name}: " + "; ".join(f"{w} {o}" for w, o in zip(workspaces, outcomes, strict=True))
        )
    header = "| policy | " + " | ".join(f"{w}, trial 0" for w in workspaces) + " |"
    lines = [header, "|---|" + "---|" * len(workspaces)]
    lines += [f"| `{n}` | " + " | ".join(o) + " |" for n, o in rows]
    (args.out / "index.md").write_text("\n".join(lines) + "\n")
    print(f"wrote {len(rows)} images to {args.out} in {time.perf_counter() - start:.0f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
