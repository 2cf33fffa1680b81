"""Results by unknown fraction (``hvff-bench --unknown-fraction``): partially known maps.

The paper's robot knows the traps from its a-priori map and meets other obstacles through
its sensors. ``--unknown-fraction`` runs every workspace at several shares of its known
obstacles marked unknown (:meth:`hvff_gym.workspace.Workspace.with_unknown`); this module
pools, for each (fraction, policy), every episode on every workspace at that fraction:

- :func:`hvff_gym.bench.metrics.aggregate` of them (success with its Wilson 95 % interval,
  collision and timeout rates, path efficiency over the successful episodes, ...);
- ``path_efficiency_ci95``: the 95 % interval of that mean efficiency (normal
  approximation, ``mean +- z s / sqrt(n)`` over the ``n >= 2`` successful episodes);
- ``workspaces`` and ``cvar10_success_rate``: the mean success of the worst 10 % of the
  workspaces (:func:`hvff_gym.bench.robustness.cvar`), where a mean hides a map that breaks.

:func:`summarise` is ``summary.json``'s ``unknown_fraction``; :func:`markdown` the section of
``metrics.md``, :func:`table_section` that of ``table.md``; the figure is
:func:`hvff_gym.bench.figures.unknown_fraction_figure`.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from hvff_gym.bench.metrics import WILSON_Z, EpisodeRun, aggregate
from hvff_gym.bench.registry import WorkspaceSpec, order_by_track
from hvff_gym.bench.robustness import cvar
from hvff_gym.bench.tracks import BEST_RULE, TRACKS_EXPLAINED, best_of_tracks, is_best, tracks_of
from hvff_gym.workspace.partial import fraction_text


def mean_interval(values: list[float], z: float = WILSON_Z) -> tuple[float, float] | None:
    """The 95 % interval of the mean of ``values`` (normal approximation,
    ``mean +- z s / sqrt(n)``, ``s`` the sample standard deviation); None for fewer than 2."""
    if len(values) < 2:
        return None
    mean = float(np.mean(values))
    half = z * float(np.std(values, ddof=1)) / math.sqrt(len(values))
    return mean - half, mean + half


def fractions_of(workspaces: list[WorkspaceSpec]) -> dict[str, float]:
    """``{workspace key: unknown fraction}`` of the workspaces that have one."""
    return {w.key: w.unknown_fraction for w in workspaces if w.unknown_fraction is not None}


def summarise(
    runs: list[EpisodeRun], workspaces: list[WorkspaceSpec], policies: list[str]
) -> dict[str, Any]:
    """``summary.json``'s ``unknown_fraction``: ``{"fractions": [...], "policies": {policy:
    [entry per fraction, in that order]}}``, each entry ``{"unknown_fraction", **aggregate,
    "path_efficiency_ci95", "workspaces", "cvar10_success_rate"}`` (see the module docstring).
    """
    of = fractions_of(workspaces)
    fractions = list(dict.fromkeys(of.values()))
    pooled: dict[tuple[float, str], list[EpisodeRun]] = {}
    cells: dict[tuple[float, str], dict[str, list[EpisodeRun]]] = {}
    for run in runs:
        e = run.episode
        fraction = of[e.workspace]
        pooled.setdefault((fraction, e.policy), []).append(run)
        cells.setdefault((fraction, e.policy), {}).setdefault(e.workspace, []).append(run)
    out: dict[str, Any] = {"fractions": fractions, "policies": {}}
    for policy in policies:
        entries = []
        for fraction in fractions:
            group = pooled.get((fraction, policy), [])
            if not group:
                continue
            effs = [
                r.episode.path_efficiency
                for r in group
                if r.episode.outcome == "success" and r.episode.path_efficiency is not None
            ]
            interval = mean_interval(effs)
            rates = [aggregate(c)["success_rate"] for c in cells[fraction, policy].values()]
            entries.append(
                {
                    "unknown_fraction": fraction,
                    **aggregate(group),
                    "path_efficiency_ci95": None if interval is None else list(interval),
                    "workspaces": len(rates),
                    "cvar10_success_rate": cvar(rates),
                }
            )
        out["policies"][policy] = entries
    return out


def _pct(rate: float | None) -> str:
    return "-" if rate is None else f"{100.0 * rate:.1f}"


def _efficiency(entry: dict[str, Any]) -> str:
    mean, ci = entry["path_efficiency"], entry["path_efficiency_ci95"]
    if mean is None:
        return "-"
    return f"{mean:.3f}" + ("" if ci is None else f" ({ci[0]:.3f}-{ci[1]:.3f})")


def _choice(config: dict[str, Any]) -> str:
    return (
        f"A fraction p marks floor(p n + 0.5) of a workspace's n known obstacles unknown, "
        f"chosen with --unknown-seed {config.get('unknown_seed', 0)} (nested: a larger p hides "
        f"a superset); 0 is the map as given, 1 that of --hide-map."
    )


def markdown(table: dict[str, Any], config: dict[str, Any]) -> str:
    """The ``metrics.md`` section: one row per (policy, fraction)."""
    lines = [
        "",
        "## By unknown fraction",
        "",
        "Every episode at one unknown fraction, pooled over its workspaces, the policies "
        f"grouped by what each reads ({TRACKS_EXPLAINED}). "
        + _choice(config)
        + " Success with its 95 % Wilson interval; CVaR-10 % = mean success of the worst "
        "10 % of the workspaces; path efficiency over the successful episodes only (a "
        "policy that succeeds only on easy maps can look efficient), with the 95 % normal "
        "interval of its mean.",
        "",
        "| policy | track | planner | unknown fraction | workspaces | episodes "
        "| success [%] (95% Wilson) | CVaR-10 % [%] | collision [%] | timeout [%] | error [%] "
        "| path efficiency (95% CI) |",
        "|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    policies = order_by_track(list(table["policies"]))
    tracks = tracks_of(policies)
    for policy in policies:
        track = tracks[policy]
        for m in table["policies"][policy]:
            lo, hi = m["success_ci95"]
            lines.append(
                f"| {policy} | {track.information} | {track.planner} "
                f"| {fraction_text(m['unknown_fraction'])} | {m['workspaces']} "
                f"| {m['trials']} | {_pct(m['success_rate'])} ({_pct(lo)}-{_pct(hi)}) "
                f"| {_pct(m['cvar10_success_rate'])} | {_pct(m['collision_rate'])} "
                f"| {_pct(m['timeout_rate'])} | {_pct(m['error_rate'])} | {_efficiency(m)} |"
            )
    return "\n".join(lines) + "\n"


def table_section(table: dict[str, Any], policies: list[str], config: dict[str, Any]) -> str:
    """The ``table.md`` section: success [%] by unknown fraction (rows) and policy (columns),
    pooled over the workspaces, each with its 95 % Wilson interval.

    The columns are grouped by track (:func:`~hvff_gym.bench.registry.order_by_track`, each
    group in the order of ``policies``), with a track and a planner row, and the best of each
    ranked track at each fraction is bold (:func:`~hvff_gym.bench.tracks.best_of_tracks`
    on the pooled success and path efficiency)."""
    policies = order_by_track(list(policies))
    tracks = tracks_of(policies)
    by_fraction = {
        p: {m["unknown_fraction"]: m for m in table["policies"].get(p, [])} for p in policies
    }
    lines = [
        "",
        "## By unknown fraction",
        "",
        "Success rate [%] (95 % Wilson interval) over every episode at one unknown fraction, "
        "pooled over the workspaces. " + _choice(config) + " Columns are grouped by what each "
        f"policy reads (its track, first row; {TRACKS_EXPLAINED}): rates compare fairly "
        f"within a track. Bold: {BEST_RULE}, here at each fraction. Path efficiency and the "
        "other rates by fraction are in metrics.md; figures/unknown_fraction.png draws both.",
        "",
        "| unknown fraction | " + " | ".join(policies) + " |",
        "|---:|" + "---:|" * len(policies),
        "| *track* | " + " | ".join(tracks[p].information for p in policies) + " |",
        "| *planner* | " + " | ".join(tracks[p].planner for p in policies) + " |",
    ]
    for fraction in table["fractions"]:
        cells = {p: by_fraction[p][fraction] for p in policies if fraction in by_fraction[p]}
        best = best_of_tracks(cells, tracks)
        row = []
        for p in policies:
            m = cells.get(p)
            if m is None:
                row.append("-")
                continue
            lo, hi = m["success_ci95"]
            text = f"{_pct(m['success_rate'])} ({_pct(lo)}-{_pct(hi)})"
            row.append(f"**{text}**" if is_best(best, p) else text)
        lines.append(f"| {fraction_text(fraction)} | " + " | ".join(row) + " |")
    return "\n".join(lines) + "\n"
