"""Information tracks in the reports: which policies compete with which, and the best of each.

A policy's track is what it reads (:data:`hvff_gym.policies.base.Information`, declared by
its class and looked up by :func:`hvff_gym.bench.registry.policy_track`). The reports group
policies by it and mark the best of each ranked track (:func:`best_of_tracks`): a success
rate compares fairly only with the rates of policies that were given the same.
"""

from __future__ import annotations

import math
from typing import Any

from hvff_gym.bench.registry import order_by_track, policy_track
from hvff_gym.policies.base import TRACK_ORDER, Track

RANKED_TRACKS: tuple[str, ...] = ("sensors", "known-map")
"""The tracks whose policies compete, and whose best is marked. ``full-map`` (the oracle)
is a reference, never a competitor; ``unknown`` policies declare nothing to compare by."""

BEST_RULE = (
    "the highest success rate of its track on that workspace, ties broken by the higher path "
    "efficiency (a tie in both marks each); only the sensors and known-map tracks are "
    "ranked, with two policies or more and a success"
)
"""How :func:`best_of_tracks` picks, as the reports state it."""

TRACKS_EXPLAINED = (
    "sensors = the range readings, the pose and the goal; known-map = also the a-priori "
    "known obstacles (never the unknown ones); full-map = every obstacle, known or not "
    "(the oracle: a reference, never a competitor); unknown = a plugin that declares "
    "nothing. Planner: none = no search, local = a search around the robot, global = a "
    "search of the map to the goal"
)
"""The tracks and planners in one sentence, for the reports."""


def tracks_of(policies: list[str]) -> dict[str, Track]:
    """Every policy's :func:`~hvff_gym.bench.registry.policy_track`."""
    return {p: policy_track(p) for p in policies}


def best_of_tracks(
    cells: dict[str, dict[str, Any]], tracks: dict[str, Track]
) -> dict[str, list[str]]:
    """The best policies of each ranked track on one workspace (see :data:`BEST_RULE`).

    Args:
        cells: ``{policy: aggregate}`` of one workspace
            (:func:`hvff_gym.bench.report.summarise`'s).
        tracks: Every policy's track (:func:`tracks_of`).

    Returns:
        ``{track: [policy, ...]}`` for each of :data:`RANKED_TRACKS` that has two policies
        or more and a success, its best in the given order; other tracks are absent.
    """

    def key(policy: str) -> tuple[float, float]:
        efficiency = cells[policy].get("path_efficiency")
        return (cells[policy]["success_rate"], -math.inf if efficiency is None else efficiency)

    best: dict[str, list[str]] = {}
    for track in RANKED_TRACKS:
        members = [p for p in cells if p in tracks and tracks[p].information == track]
        if len(members) < 2:
            continue
        top = max(key(p) for p in members)
        if top[0] > 0:
            best[track] = [p for p in members if key(p) == top]
    return best


def is_best(best: dict[str, list[str]], policy: str) -> bool:
    """Whether ``policy`` is among the best of any track in ``best``
    (:func:`best_of_tracks`)."""
    return any(policy in members for members in best.values())


def policies_of(summary: dict[str, Any]) -> list[str]:
    """The policies of a summary (``{workspace: {policy: aggregate}}``), in its order."""
    return list(next(iter(summary.values()), {}))


def tracks_json(summary: dict[str, Any]) -> dict[str, Any]:
    """``summary.json``'s ``tracks``: ``order`` (:data:`~hvff_gym.policies.base.TRACK_ORDER`),
    ``ranked`` (:data:`RANKED_TRACKS`), ``rule`` (:data:`BEST_RULE`), ``policies``
    (``{policy: {"information", "planner"}}``, grouped by track) and ``best``
    (``{workspace: {track: [policy, ...]}}``, :func:`best_of_tracks`)."""
    policies = order_by_track(policies_of(summary))
    tracks = tracks_of(policies)
    return {
        "order": list(TRACK_ORDER),
        "ranked": list(RANKED_TRACKS),
        "rule": BEST_RULE,
        "policies": {
            p: {"information": tracks[p].information, "planner": tracks[p].planner}
            for p in policies
        },
        "best": {w: best_of_tracks(cells, tracks) for w, cells in summary.items()},
    }
