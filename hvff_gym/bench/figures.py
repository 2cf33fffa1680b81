"""The benchmark's figures (matplotlib, Agg backend, imported only here).

- ``figures/<workspace>.png``: the workspace with every policy's trajectory of trial 0, each
  labelled with its track, and every plan the policy made in it (virtual goals and virtual
  obstacles: the first plan bold, each re-plan lighter), in the spirit of the paper's Figs
  5c-11c; in a workspace with moving obstacles, each at its start (hatched) and its path
  over the first policy's trial 0;
- ``figures/success.png``: a heat map of the success rates, workspaces by policies as in
  ``table.md`` (grouped by track, each group named above its columns, the best of each ranked
  track outlined), each cell's percentage written in it (the intervals are in
  ``metrics.md``);
- ``figures/unknown_fraction.png`` (``--unknown-fraction`` with more than one fraction):
  success with its Wilson 95 % interval and path efficiency with its 95 % interval against
  the unknown fraction, one line per policy (:mod:`hvff_gym.bench.partial`).

Every PNG carries ``Software: hvff-bench ...`` in its header (:data:`SOFTWARE_TAG`), by which
a later run recognises it as its own (:mod:`hvff_gym.bench.outputs`).
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from pathlib import Path, PurePath
from typing import Any

import numpy as np

from hvff_gym.bench.metrics import EpisodeRun
from hvff_gym.bench.registry import PPO_PREFIX, order_by_track
from hvff_gym.bench.report import atomic_write
from hvff_gym.bench.tracks import best_of_tracks, is_best, tracks_of
from hvff_gym.workspace import Workspace

SOFTWARE_TAG = "hvff-bench"
"""Start of the ``Software`` text in every figure's PNG header: marks it as ours."""

# Okabe-Ito: distinguishable for colour-blind readers.
_COLOURS = ("#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#000000")
# Policies that drive the same path (hvff and hvff+ without a stall) stay distinguishable.
_STYLES = ("-", "--", "-.", ":")
# The line of a policy in the curve figures says its track (known-map solid, sensors
# dashed, the full-map reference dotted), its colour and marker which policy it is.
_TRACK_STYLES = {"known-map": "-", "sensors": "--", "full-map": ":", "unknown": "-."}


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
    atomic_write(
        path,
        lambda tmp: fig.savefig(
            tmp, format="png", dpi=110, bbox_inches="tight", metadata={"Software": software}
        ),
    )


MOVING_COLOUR = "#8B4513"
"""Colour of the moving obstacles and their paths in the workspace figures."""


def _draw_moving(ax: Any, workspace: Workspace, runs: list[EpisodeRun]) -> None:
    """Each moving obstacle at its start (hatched, brown) and, in the episode of the first
    run that recorded one (their motion depends on the robot through ``on_block``, so the
    legend names whose), its centroid's path, with a dot where it ended."""
    if not workspace.moving_obstacles:
        return
    from matplotlib.patches import Polygon as MplPolygon

    for k, obstacle in enumerate(workspace.moving_obstacles):
        ax.add_patch(
            MplPolygon(
                obstacle.vertices,
                closed=True,
                facecolor="none",
                edgecolor=MOVING_COLOUR,
                hatch="xx",
                linewidth=1.0,
                label="moving obstacle (start)" if k == 0 else None,
            )
        )
    source = next((r for r in runs if r.moving_paths.size), None)
    if source is None:
        return
    for k, path in enumerate(source.moving_paths):
        ax.plot(
            path[:, 0],
            path[:, 1],
            color=MOVING_COLOUR,
            linewidth=0.8,
            linestyle=":",
            label=f"moving obstacles' paths ({source.episode.policy}, trial 0)" if k == 0 else None,
        )
        ax.plot(path[-1:, 0], path[-1:, 1], marker="o", markersize=3, color=MOVING_COLOUR)


def workspace_figure(path: Path, workspace: Workspace, runs: list[EpisodeRun]) -> None:
    """Draw ``workspace`` with the trial-0 trajectory of each run in ``runs`` to ``path``."""
    plt = _pyplot()
    from matplotlib.patches import Circle
    from matplotlib.patches import Polygon as MplPolygon

    w, h = workspace.size_m
    fig, ax = plt.subplots(figsize=(6.0, 6.0 * h / w + 0.6))
    try:
        ax.add_patch(
            MplPolygon(
                [(0, 0), (w, 0), (w, h), (0, h)],
                closed=True,
                fill=False,
                edgecolor="black",
                linewidth=2,
            )
        )
        for obstacle in workspace.obstacles:
            if obstacle.known:
                patch = MplPolygon(
                    obstacle.vertices, closed=True, facecolor="0.45", edgecolor="0.2"
                )
            else:
                patch = MplPolygon(
                    obstacle.vertices,
                    closed=True,
                    facecolor="0.85",
                    edgecolor="0.3",
                    hatch="///",
                    linestyle="--",
                )
            ax.add_patch(patch)
        order = order_by_track([run.episode.policy for run in runs])
        runs = sorted(runs, key=lambda r: order.index(r.episode.policy))
        _draw_moving(ax, workspace, runs)
        policies = [run.episode.policy for run in runs]
        tracks = tracks_of(policies)
        labels = short_labels(policies)
        for i, (run, label) in enumerate(zip(runs, labels, strict=True)):
            colour = _COLOURS[i % len(_COLOURS)]
            e = run.episode
            if run.trajectory.size:
                ax.plot(
                    run.trajectory[:, 0],
                    run.trajectory[:, 1],
                    color=colour,
                    linewidth=1.6,
                    linestyle=_STYLES[i % len(_STYLES)],
                    label=f"{label} [{tracks[e.policy].information}] ({e.outcome})",
                )
            _draw_plans(ax, run, label, colour)
        # An errored episode has no start pose: mark the start of the first that has one.
        started = [r.episode for r in runs if r.episode.start_x_m is not None]
        if started:
            e = started[0]
            ax.plot(
                [e.start_x_m],
                [e.start_y_m],
                marker="o",
                color="black",
                markersize=7,
                linestyle="none",
                label="start (trial 0)",
            )
        ax.add_patch(
            Circle(
                (workspace.goal.x, workspace.goal.y),
                0.3,
                facecolor="#009E73",
                edgecolor="black",
                alpha=0.8,
                label="goal",
            )
        )
        ax.plot([], [], marker="s", color="0.45", linestyle="none", label="known obstacle")
        ax.plot(
            [],
            [],
            marker="s",
            color="0.85",
            markeredgecolor="0.3",
            linestyle="none",
            label="unknown obstacle",
        )
        ax.set_xlim(-0.2, w + 0.2)
        ax.set_ylim(-0.2, h + 0.2)
        ax.set_aspect("equal")
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.set_title(f"{workspace.name}: trajectories of trial 0")
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.1), ncol=3, fontsize=7, frameon=False)
        _save(fig, path)
    finally:
        plt.close(fig)


def _draw_plans(ax: Any, run: EpisodeRun, label: str, colour: str) -> None:
    """Every plan of ``run``: the first as HVFF's figures show it (virtual goals X, the
    virtual obstacle a thick bar), each re-plan after it lighter and thinner, with one
    legend entry for all the re-plans."""
    replans: str | None = f"{label} re-plans ({len(run.plans) - 1})"
    for k, plan in enumerate(run.plans):
        first = k == 0
        if plan.virtual_goals:
            xs, ys = zip(*plan.virtual_goals, strict=True)
            ax.plot(
                xs,
                ys,
                linestyle="none",
                marker="X" if first else "x",
                markersize=8 if first else 6,
                color=colour,
                alpha=1.0 if first else 0.55,
                markeredgecolor="black" if first else colour,
                label=f"{label} virtual goals" if first else replans,
            )
            replans = replans if first else None
        if plan.virtual_obstacle_segment is not None:
            (ax_, ay), (bx, by) = plan.virtual_obstacle_segment
            ax.plot(
                [ax_, bx],
                [ay, by],
                color=colour,
                linewidth=4 if first else 2.5,
                alpha=0.7 if first else 0.4,
                solid_capstyle="butt",
                label=f"{label} virtual obstacle" if first else replans,
            )
            replans = replans if first else None


def short_labels(policies: list[str]) -> list[str]:
    """Policy specs short enough for an axis: ``ppo:<dir>/model.zip`` as ``ppo:<dir>``,
    ``ppo:<path>/<file>.zip`` as ``ppo:<file>.zip``, ``a.b.module:Class`` as
    ``module:Class``; a spec whose short form would collide with another's stays whole."""
    short = []
    for spec in policies:
        label = spec
        if spec.startswith(PPO_PREFIX):
            path = PurePath(spec[len(PPO_PREFIX) :])
            name = path.parent.name if path.name == "model.zip" and path.parent.name else path.name
            label = PPO_PREFIX + name
        elif ":" in spec:
            module, _, cls = spec.partition(":")
            label = f"{module.rsplit('.', 1)[-1]}:{cls}"
        short.append(label)
    return [s if short.count(s) == 1 else spec for s, spec in zip(short, policies, strict=True)]


def text_colour(rgba: tuple[float, float, float, float]) -> str:
    """``"white"`` on a dark cell, ``"black"`` on a light one (relative luminance, sRGB)."""

    def linear(c: float) -> float:
        return c / 12.92 if c <= 0.04045 else ((c + 0.055) / 1.055) ** 2.4

    r, g, b = (linear(c) for c in rgba[:3])
    luminance = 0.2126 * r + 0.7152 * g + 0.0722 * b
    # The luminance at which black and white text have equal contrast.
    return "white" if luminance < 0.179 else "black"


def _percent(value: float) -> str:
    return f"{value:.0f}" if abs(value - round(value)) < 0.05 else f"{value:.1f}"


def success_heatmap(summary: dict[str, dict[str, dict[str, Any]]], policies: list[str]) -> Any:
    """The success heat map as a matplotlib figure (close it after use).

    Rows are the workspaces and columns the policies, in the report's order: grouped by
    track (:func:`~hvff_gym.bench.registry.order_by_track`), each group named above its
    columns and parted from the next by a line. Each cell is coloured by its success rate on
    viridis (0-100 %) and shows the percentage, bold and outlined for the best of its ranked
    track on that workspace (:func:`~hvff_gym.bench.tracks.best_of_tracks`).
    """
    plt = _pyplot()
    policies = order_by_track(policies)
    tracks = tracks_of(policies)
    workspaces = list(summary)
    rates = np.array(
        [[100.0 * summary[w][p]["success_rate"] for p in policies] for w in workspaces], dtype=float
    )
    labels = short_labels(policies)
    longest = max((len(w) for w in workspaces), default=8)
    width = 1.6 + 0.07 * longest + 0.75 * len(policies)
    height = 1.7 + 0.42 * len(workspaces) + 0.05 * max((len(x) for x in labels), default=4)
    fig, ax = plt.subplots(figsize=(max(4.5, width), max(2.6, height)))
    cmap = plt.get_cmap("viridis")
    image = ax.imshow(rates, cmap=cmap, vmin=0.0, vmax=100.0, aspect="auto")
    from matplotlib.patches import Rectangle

    for row, w in enumerate(workspaces):
        best = best_of_tracks(summary[w], tracks)
        for col, p in enumerate(policies):
            value = rates[row, col]
            top = is_best(best, p)
            ax.text(
                col,
                row,
                _percent(value),
                ha="center",
                va="center",
                fontsize=9,
                fontweight="bold" if top else "normal",
                color=text_colour(cmap(value / 100.0)),
            )
            if top:
                ax.add_patch(
                    Rectangle(
                        (col - 0.44, row - 0.44),
                        0.88,
                        0.88,
                        fill=False,
                        edgecolor=text_colour(cmap(value / 100.0)),
                        linewidth=1.2,
                    )
                )
    groups: list[tuple[str, int, int]] = []  # (track, first column, last column)
    for col, p in enumerate(policies):
        track = tracks[p].information
        if groups and groups[-1][0] == track:
            groups[-1] = (track, groups[-1][1], col)
        else:
            groups.append((track, col, col))
    for _, first, _ in groups[1:]:
        ax.axvline(first - 0.5, color="black", linewidth=2.0)
    top = ax.secondary_xaxis("top")
    top.set_xticks([0.5 * (first + last) for _, first, last in groups], [g[0] for g in groups])
    top.tick_params(length=0, labelsize=8)
    for spine in top.spines.values():
        spine.set_visible(False)
    ax.set_xticks(range(len(policies)), labels, rotation=30, ha="right")
    ax.set_yticks(range(len(workspaces)), workspaces)
    ax.tick_params(length=0)
    ax.set_xticks(np.arange(-0.5, len(policies)), minor=True)
    ax.set_yticks(np.arange(-0.5, len(workspaces)), minor=True)
    ax.grid(which="minor", color="white", linewidth=1.5)
    ax.tick_params(which="minor", length=0)
    for spine in ax.spines.values():
        spine.set_visible(False)
    trials = {summary[w][p].get("trials") for w in workspaces for p in policies} - {None}
    over = f" over {trials.pop()} trials" if len(trials) == 1 else ""
    ax.set_title(
        f"Success rate [%]{over} by track (95 % intervals in metrics.md; "
        "outlined: best of its track)",
        fontsize=10,
    )
    fig.colorbar(image, ax=ax, fraction=0.05, pad=0.03, label="success [%]")
    return fig


def success_figure(
    path: Path, summary: dict[str, dict[str, dict[str, Any]]], policies: list[str]
) -> None:
    """Write :func:`success_heatmap` to ``path``."""
    plt = _pyplot()
    fig = success_heatmap(summary, policies)
    try:
        _save(fig, path)
    finally:
        plt.close(fig)


def unknown_fraction_plot(table: dict[str, Any], policies: list[str]) -> Any:
    """Success and path efficiency against the unknown fraction as a matplotlib figure
    (close it after use), from :func:`hvff_gym.bench.partial.summarise`.

    Left: success [%] with its Wilson 95 % interval; right: path efficiency (over the
    successful episodes) with the 95 % interval of its mean, drawn where a policy had a
    success. Each policy is one line, labelled with its track, the policies grouped by
    track (:func:`~hvff_gym.bench.registry.order_by_track`) and the line style the track's;
    the points are spread a little along x so that the intervals of policies with equal
    values stay apart.
    """
    plt = _pyplot()
    fig, (left, right) = plt.subplots(1, 2, figsize=(11.0, 4.4))
    policies = order_by_track(list(policies))
    tracks = tracks_of(policies)
    labels = [
        f"{label} [{tracks[p].information}]"
        for p, label in zip(policies, short_labels(policies), strict=True)
    ]
    fractions = sorted(table["fractions"])
    spread = 0.012 * (max(fractions) - min(fractions) or 1.0)
    for i, (policy, label) in enumerate(zip(policies, labels, strict=True)):
        entries = sorted(table["policies"].get(policy, []), key=lambda m: m["unknown_fraction"])
        if not entries:
            continue
        style = {
            "color": _COLOURS[i % len(_COLOURS)],
            "linestyle": _TRACK_STYLES.get(tracks[policy].information, "-."),
            "marker": "osD^v<>"[(i // len(_COLOURS) + i) % 7],
            "markersize": 5,
            "capsize": 3,
            "label": label,
        }
        shift = spread * (i - 0.5 * (len(policies) - 1))
        x = np.array([m["unknown_fraction"] for m in entries]) + shift
        rate = np.array([100.0 * m["success_rate"] for m in entries])
        lo = np.array([100.0 * m["success_ci95"][0] for m in entries])
        hi = np.array([100.0 * m["success_ci95"][1] for m in entries])
        left.errorbar(x, rate, yerr=[rate - lo, hi - rate], **style)
        has = [m for m in entries if m["path_efficiency"] is not None]
        if has:
            xe = np.array([m["unknown_fraction"] for m in has]) + shift
            eff = np.array([m["path_efficiency"] for m in has])
            ci = [m["path_efficiency_ci95"] or [m["path_efficiency"]] * 2 for m in has]
            err = [eff - np.array([c[0] for c in ci]), np.array([c[1] for c in ci]) - eff]
            right.errorbar(xe, eff, yerr=err, **style)
    episodes = {m["trials"] for e in table["policies"].values() for m in e}
    per = f" ({episodes.pop()} episodes per point)" if len(episodes) == 1 else ""
    left.set_title(f"Success [%], Wilson 95 % intervals{per}", fontsize=10)
    left.set_ylim(-3.0, 103.0)
    left.set_ylabel("success [%]")
    right.set_title("Path efficiency of the successes, 95 % intervals", fontsize=10)
    right.set_ylabel("path efficiency (reference / path length)")
    for ax in (left, right):
        ax.set_xlabel("unknown fraction (share of the known obstacles off the map)")
        ax.set_xticks(fractions, [f"{f:g}" for f in fractions])
        ax.grid(alpha=0.3)
    handles, names = left.get_legend_handles_labels()
    fig.legend(
        handles, names, loc="lower center", ncol=min(6, len(names)), fontsize=8, frameon=False
    )
    fig.subplots_adjust(bottom=0.24, wspace=0.25)
    return fig


def unknown_fraction_figure(path: Path, table: dict[str, Any], policies: list[str]) -> None:
    """Write :func:`unknown_fraction_plot` to ``path``."""
    plt = _pyplot()
    fig = unknown_fraction_plot(table, policies)
    try:
        _save(fig, path)
    finally:
        plt.close(fig)


BARN_BLOCKS = 10
"""Blocks of consecutive worlds (in BARN's difficulty order) that :func:`barn_figure` pools:
300 worlds in 10 blocks of 30, so a point is 30 episodes a trial, not one world's 0 or 1."""


def barn_figure(path: Path, runs: list[EpisodeRun], policies: list[str]) -> None:
    """:func:`barn_figure_of_episodes` of a run's episodes."""
    barn_figure_of_episodes(
        path,
        [
            {
                "policy": r.episode.policy,
                "workspace": r.episode.workspace,
                "outcome": r.episode.outcome,
            }
            for r in runs
        ],
        policies,
    )


def barn_figure_of_episodes(
    path: Path, episodes: Sequence[Mapping[str, Any]], policies: list[str]
) -> None:
    """Success against BARN's difficulty order (the world index) per policy: the worlds of
    the episodes in :data:`BARN_BLOCKS` blocks of consecutive indices (equal counts, the
    last block takes the rest), each block's success over all its episodes at the mean index
    of its worlds, one line each, labelled with its track, grouped by track and styled by it
    as in :func:`unknown_fraction_plot`.

    Args:
        path: The PNG to write.
        episodes: ``policy``, ``workspace`` and ``outcome`` of each episode (an
            ``episodes.csv`` row will do); workspaces not named ``BARN-<i>`` are skipped.
        policies: The policies to draw.
    """
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(9.0, 4.6))
    policies = order_by_track(list(policies))
    tracks = tracks_of(policies)
    try:
        block_size = 1
        for i, policy in enumerate(policies):
            by_world: dict[int, list[float]] = {}
            for e in episodes:
                workspace = str(e["workspace"])
                if e["policy"] == policy and workspace.startswith("BARN-"):
                    world = int(workspace.split("-")[1])
                    by_world.setdefault(world, []).append(float(e["outcome"] == "success"))
            worlds = sorted(by_world)
            if not worlds:
                continue
            block_size = max(1, len(worlds) // BARN_BLOCKS)
            starts = list(range(0, len(worlds), block_size))
            if len(starts) > 1 and len(worlds) - starts[-1] < block_size:
                starts.pop()  # the last block takes the rest
            bounds = [*starts[1:], len(worlds)]
            x, y = [], []
            for a, b in zip(starts, bounds, strict=True):
                chunk = worlds[a:b]
                x.append(float(np.mean(chunk)))
                y.append(100.0 * float(np.mean([v for w in chunk for v in by_world[w]])))
            ax.plot(
                x,
                y,
                color=_COLOURS[i % len(_COLOURS)],
                linestyle=_TRACK_STYLES.get(tracks[policy].information, "-."),
                marker="osD^v<>"[(i // len(_COLOURS) + i) % 7],
                markersize=4,
                label=f"{policy} [{tracks[policy].information}]",
            )
        ax.set_xlabel("BARN world (BARN's difficulty order), block mean")
        ax.set_ylabel(f"success [%], blocks of {block_size} worlds")
        ax.set_ylim(-2, 102)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, ncol=1, loc="center left", bbox_to_anchor=(1.01, 0.5))
        _save(fig, path)
    finally:
        plt.close(fig)
