"""The benchmark's figures (matplotlib, Agg backend, imported only here).

- ``figures/<workspace>.png``: the workspace with every policy's trajectory of trial 0, and
  HVFF's virtual goals and virtual obstacle, in the spirit of the paper's Figs 5c-11c;
- ``figures/success.png``: grouped bars of the success rates.

Every PNG carries ``Software: hvff-bench ...`` in its header (:data:`SOFTWARE_TAG`), by which
a later run recognises it as its own (:mod:`hvff_gym.bench.outputs`).
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

from hvff_gym.bench.metrics import EpisodeRun
from hvff_gym.bench.report import atomic_write
from hvff_gym.workspace import Workspace

SOFTWARE_TAG = "hvff-bench"
"""Start of the ``Software`` text in every figure's PNG header: marks it as ours."""

# Okabe-Ito: distinguishable for colour-blind readers.
_COLOURS = ("#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#000000")
# Policies that drive the same path (hvff and hvff+ without a stall) stay distinguishable.
_STYLES = ("-", "--", "-.", ":")


def _pyplot() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def figure_name(workspace: str) -> str:
    """A file-system-safe ``<workspace>.png``."""
    return re.sub(r"[^A-Za-z0-9._+-]", "_", workspace) + ".png"


def _save(fig: Any, path: Path) -> None:
    from hvff_gym import __version__

    software = f"{SOFTWARE_TAG} (hvff-gym {__version__})"
    atomic_write(path, lambda tmp: fig.savefig(tmp, format="png", dpi=110, bbox_inches="tight",
                                               metadata={"Software": software}))


def workspace_figure(path: Path, workspace: Workspace, runs: list[EpisodeRun]) -> None:
    """Draw ``workspace`` with the trial-0 trajectory of each run in ``runs`` to ``path``."""
    plt = _pyplot()
    from matplotlib.patches import Circle
    from matplotlib.patches import Polygon as MplPolygon

    w, h = workspace.size_m
    fig, ax = plt.subplots(figsize=(6.0, 6.0 * h / w + 0.6))
    try:
        ax.add_patch(MplPolygon([(0, 0), (w, 0), (w, h), (0, h)], closed=True, fill=False,
                                edgecolor="black", linewidth=2))
        for obstacle in workspace.obstacles:
            if obstacle.known:
                patch = MplPolygon(obstacle.vertices, closed=True, facecolor="0.45",
                                   edgecolor="0.2")
            else:
                patch = MplPolygon(obstacle.vertices, closed=True, facecolor="0.85",
                                   edgecolor="0.3", hatch="///", linestyle="--")
            ax.add_patch(patch)
        for i, run in enumerate(runs):
            colour = _COLOURS[i % len(_COLOURS)]
            e = run.episode
            if run.trajectory.size:
                ax.plot(run.trajectory[:, 0], run.trajectory[:, 1], color=colour, linewidth=1.6,
                        linestyle=_STYLES[i % len(_STYLES)],
                        label=f"{e.policy} ({e.outcome})")
            if run.virtual_goals:
                xs, ys = zip(*run.virtual_goals, strict=True)
                ax.plot(xs, ys, linestyle="none", marker="X", markersize=8, color=colour,
                        markeredgecolor="black", label=f"{e.policy} virtual goals")
            if run.virtual_obstacle is not None:
                (ax_, ay), (bx, by) = run.virtual_obstacle
                ax.plot([ax_, bx], [ay, by], color=colour, linewidth=4, alpha=0.7,
                        solid_capstyle="butt", label=f"{e.policy} virtual obstacle")
        if runs:
            e = runs[0].episode
            ax.plot([e.start_x_m], [e.start_y_m], marker="o", color="black", markersize=7,
                    linestyle="none", label="start (trial 0)")
        ax.add_patch(Circle((workspace.goal.x, workspace.goal.y), 0.3, facecolor="#009E73",
                            edgecolor="black", alpha=0.8, label="goal"))
        ax.plot([], [], marker="s", color="0.45", linestyle="none", label="known obstacle")
        ax.plot([], [], marker="s", color="0.85", markeredgecolor="0.3", linestyle="none",
                label="unknown obstacle")
        ax.set_xlim(-0.2, w + 0.2)
        ax.set_ylim(-0.2, h + 0.2)
        ax.set_aspect("equal")
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.set_title(f"{workspace.name}: trajectories of trial 0")
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.1), ncol=3, fontsize=7,
                  frameon=False)
        _save(fig, path)
    finally:
        plt.close(fig)


def success_figure(path: Path, summary: dict[str, dict[str, dict[str, Any]]],
                   policies: list[str]) -> None:
    """Grouped bars: success rate [%] per workspace, one bar per policy, with Wilson CIs."""
    plt = _pyplot()
    workspaces = list(summary)
    n = len(policies)
    width = 0.8 / max(1, n)
    fig, ax = plt.subplots(figsize=(max(6.0, 1.1 * len(workspaces) * max(1, n) * 0.5), 4.0))
    try:
        for i, p in enumerate(policies):
            xs = [k + (i - (n - 1) / 2) * width for k in range(len(workspaces))]
            rates = [100 * summary[w][p]["success_rate"] for w in workspaces]
            lows = [r - 100 * summary[w][p]["success_ci95"][0] for w, r in zip(workspaces, rates,
                                                                               strict=True)]
            highs = [100 * summary[w][p]["success_ci95"][1] - r for w, r in zip(workspaces, rates,
                                                                                strict=True)]
            ax.bar(xs, rates, width, label=p, color=_COLOURS[i % len(_COLOURS)],
                   yerr=[lows, highs], capsize=2, error_kw={"linewidth": 0.8})
        ax.set_xticks(range(len(workspaces)), workspaces, rotation=30, ha="right")
        ax.set_ylabel("success rate [%] (95% Wilson)")
        ax.set_ylim(0, 105)
        ax.legend(fontsize=8, ncol=min(n, 4))
        ax.set_title("Success rate per workspace and policy")
        _save(fig, path)
    finally:
        plt.close(fig)
