"""Versioned task suites for ``hvff-bench --suite NAME``: a set of tasks a paper can cite.

A suite fixes the workspaces (their content, not only their names), the unknown fractions,
the trials and the seed; only the policies are the run's. Its tasks never change under its
name: a change makes a new version (``heldout-v2``), and ``summary.json``'s ``config.suite``
records the name, the version and :func:`task_hash` (SHA-256 over every task's workspace
content, fraction and seed), which ``tests/bench/test_suites.py`` pins for every suite, so
that a change to a generator or a shipped map cannot pass silently.

- ``table2`` (v1): the paper's Table 2, the seven SPSet workspaces, 15 trials (the default
  run's tasks);
- ``barn`` (v1): the BARN dataset's 300 worlds (``HVFF-BARN-v0``: success within 1 m,
  100 s), one trial each; ``--worlds`` runs a subset (recorded as such, with its own hash);
- ``heldout-v1`` (v1): 45 procedural maps of the held-out split, 5 of each default family
  (seeds from :data:`~hvff_gym.bench.families.HELD_OUT_SEED_MIN`, difficulty 1), 3 trials;
- ``partial-v1`` (v1): the same 45 maps at unknown fractions 0, 0.25, 0.5, 0.75 and 1
  (unknown seed 0), one trial each.

For ``barn`` the summary adds BARN's own metric (:func:`barn_metric`).
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass
from functools import lru_cache
from typing import TYPE_CHECKING, Any

from hvff_gym.bench import TABLE2_WORKSPACES
from hvff_gym.bench.registry import BenchInputError, WorkspaceSpec

if TYPE_CHECKING:
    from hvff_gym.bench.metrics import EpisodeRun

BARN_K = 2.0
"""BARN's metric's lower clip, ``k`` in ``clip(AT, k OT, 8 OT)``: 2, as the-barn-challenge's
``run.py`` at commit bf5a226 (the 2023-2025 challenges) has it; earlier code used 4. With
BARN's OT at its 2 m/s and our robot's 0.5 m/s top speed, AT >= 4 OT along BARN's path, so
k = 2 and k = 4 differ only for a robot that cuts BARN's grid path by a quarter."""

BARN_CLIP_HIGH = 8.0
"""BARN's metric's upper clip (8 OT)."""

OUTCOMES: tuple[str, ...] = ("success", "collision", "collision_moving", "timeout", "error")
"""Every outcome of an episode (:mod:`hvff_gym.bench.metrics`); BARN's worlds have no moving
obstacles, so their ``collision_moving`` share is 0, kept for the outcomes to sum to 1."""

HELDOUT_PER_FAMILY = 5
PARTIAL_FRACTIONS: tuple[float, ...] = (0.0, 0.25, 0.5, 0.75, 1.0)


@dataclass(frozen=True)
class Suite:
    """A versioned suite.

    Attributes:
        name: ``--suite`` name.
        version: Incremented (as a new name) whenever its tasks change.
        trials: Trials per (workspace, policy).
        seed: Base seed S (trial k is ``reset(seed=S + k)``).
        description: One line for ``--help`` and the docs.
        workspaces: Builds the suite's workspace specs (``worlds`` for ``barn``).
        unknown_fractions: The fractions every map is run at, or None.
    """

    name: str
    version: int
    trials: int
    seed: int
    description: str
    workspaces: Callable[[list[int] | None], list[WorkspaceSpec]]
    unknown_fractions: tuple[float, ...] | None = None


def _table2(worlds: list[int] | None) -> list[WorkspaceSpec]:
    from hvff_gym.bench.registry import resolve_workspaces

    return resolve_workspaces(list(TABLE2_WORKSPACES))


def barn_specs(worlds: list[int] | None = None) -> list[WorkspaceSpec]:
    """The BARN worlds (all 300 by default) as specs made through ``HVFF-BARN-v0``."""
    from hvff_gym.envs import BARN_ENV_ID
    from hvff_gym.workspace.barn import BARN_WORLDS, barn_workspace

    chosen = list(range(BARN_WORLDS)) if worlds is None else worlds
    return [
        WorkspaceSpec(
            key=f"BARN-{i}",
            workspace=barn_workspace(i),
            shipped=False,
            env_id=BARN_ENV_ID,
            env_kwargs=(("world", i),),
        )
        for i in chosen
    ]


def _heldout(worlds: list[int] | None) -> list[WorkspaceSpec]:
    return list(_heldout_specs())


@lru_cache(maxsize=1)
def _heldout_specs() -> tuple[WorkspaceSpec, ...]:
    # Drawn once per process: heldout-v1 and partial-v1 share the maps (and their draws and
    # solvability checks take seconds).
    from hvff_gym.bench.families import DEFAULT_FAMILIES, HELD_OUT_SEED_MIN, procedural_workspaces

    maps = procedural_workspaces(
        HELDOUT_PER_FAMILY * len(DEFAULT_FAMILIES), DEFAULT_FAMILIES, HELD_OUT_SEED_MIN, 1.0
    )
    return tuple(WorkspaceSpec(key=ws.name, workspace=ws, shipped=False) for ws in maps)


SUITES: dict[str, Suite] = {
    s.name: s
    for s in (
        Suite("table2", 1, 15, 0, "the paper's Table 2: SPSet01-08, 15 trials", _table2),
        Suite("barn", 1, 1, 0, "BARN's 300 worlds (HVFF-BARN-v0), 1 trial", barn_specs),
        Suite(
            "heldout-v1",
            1,
            3,
            0,
            "45 held-out procedural maps (5 per family), 3 trials",
            _heldout,
        ),
        Suite(
            "partial-v1",
            1,
            1,
            0,
            "heldout-v1's maps at unknown fractions 0, 0.25, 0.5, 0.75, 1, 1 trial",
            _heldout,
            PARTIAL_FRACTIONS,
        ),
    )
}
"""Every suite by name."""


def get_suite(name: str) -> Suite:
    """The suite ``name``.

    Raises:
        BenchInputError: for an unknown name, listing the valid ones.
    """
    from hvff_gym.bench.registry import did_you_mean

    if name not in SUITES:
        raise BenchInputError(
            f"--suite: unknown suite '{name}';{did_you_mean(name, list(SUITES))} valid: "
            + ", ".join(SUITES)
        )
    return SUITES[name]


def parse_worlds(text: str) -> list[int]:
    """``--worlds``: comma-separated ``i``, ``a-b`` or ``a-b:step`` (``0-299:6`` is every
    sixth world), each in 0..299, none twice.

    Raises:
        ValueError: naming the bad item and the form.
    """
    from hvff_gym.workspace.barn import BARN_WORLDS

    out: list[int] = []
    for item in (p.strip() for p in text.split(",")):
        span, _, step_text = item.partition(":")
        lo_text, dash, hi_text = span.partition("-")
        try:
            lo = int(lo_text)
            hi = int(hi_text) if dash else lo
            step = int(step_text) if step_text else 1
        except ValueError:
            raise ValueError(
                f"--worlds: expected i, a-b or a-b:step (e.g. 0-299:6), got {item!r}"
            ) from None
        if not (0 <= lo <= hi < BARN_WORLDS) or step < 1:
            raise ValueError(
                f"--worlds: {item!r} is not within 0-{BARN_WORLDS - 1} (or its step is < 1)"
            )
        for i in range(lo, hi + 1, step):
            if i in out:
                raise ValueError(f"--worlds: world {i} is given twice")
            out.append(i)
    return out


def task_hash(specs: list[WorkspaceSpec], trials: int, seed: int) -> str:
    """SHA-256 of the suite's task list: each workspace's content (the ``hvff-workspace/1``
    dict, description aside), unknown fraction and env arguments, with the trial seeds."""
    tasks = []
    for spec in specs:
        ws = spec.workspace.to_dict()
        ws.pop("description")
        tasks.append(
            {
                "workspace": ws,
                "unknown_fraction": spec.unknown_fraction,
                "env": spec.env_id,
                "env_kwargs": [list(kv) for kv in spec.env_kwargs],
                "seeds": [seed + k for k in range(trials)],
            }
        )
    text = json.dumps(tasks, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


def barn_metric(runs: list[EpisodeRun], policies: list[str]) -> dict[str, Any]:
    """:func:`barn_summary` of a run's episodes."""
    return barn_summary([asdict(r.episode) for r in runs], policies)


def barn_summary(episodes: Sequence[Mapping[str, Any]], policies: list[str]) -> dict[str, Any]:
    """Per policy over its BARN episodes: the share of each outcome and BARN's metric, the
    mean of ``1[success] * OT / clip(AT, k OT, 8 OT)`` with ``OT`` = BARN's path length
    (``path_<i>.npy`` with start and goal, :func:`hvff_gym.workspace.barn.path_length_m`) over
    BARN's 2 m/s, ``AT`` the episode's time to the goal and ``k`` = :data:`BARN_K`.

    Args:
        episodes: :class:`~hvff_gym.bench.metrics.Episode` fields as a mapping (a dataclass's
            ``asdict``, or an ``episodes.csv`` row, whose empty cells are None).
        policies: The policies, in report order.
    """
    from hvff_gym.workspace.barn import BARN_SPEED_MPS, path_length_m

    scores: dict[str, list[float]] = {p: [] for p in policies}
    outcomes: dict[str, list[str]] = {p: [] for p in policies}
    for e in episodes:
        workspace, policy = str(e["workspace"]), str(e["policy"])
        if not workspace.startswith("BARN-") or policy not in scores:
            continue
        score = 0.0
        time_s = e.get("time_to_goal_s")
        if e["outcome"] == "success" and time_s not in (None, ""):
            optimal_s = path_length_m(int(workspace.split("-")[1])) / BARN_SPEED_MPS
            clipped = min(max(float(time_s), BARN_K * optimal_s), BARN_CLIP_HIGH * optimal_s)
            score = optimal_s / clipped
        scores[policy].append(score)
        outcomes[policy].append(str(e["outcome"]))
    return {
        "definition": "mean of 1[success] * OT / clip(AT, k OT, 8 OT); OT = BARN's path length "
        "(path_files/path_<i>.npy with start and goal) / 2 m/s; AT = time to goal [s]",
        "k": BARN_K,
        "by_policy": {p: (sum(v) / len(v) if v else None) for p, v in scores.items()},
        "outcomes": {
            p: {
                "episodes": len(v),
                **{o: (v.count(o) / len(v) if v else None) for o in OUTCOMES},
            }
            for p, v in outcomes.items()
        },
    }


def barn_markdown(metric: dict[str, Any]) -> str:
    """A section for ``table.md``: outcomes and BARN's metric per policy, the policies
    grouped by track (:func:`~hvff_gym.bench.registry.order_by_track`) with their track and
    planner, the best of each ranked track in bold (the highest success, ties broken by the
    higher BARN metric; :func:`~hvff_gym.bench.tracks.best_of_tracks`)."""
    from hvff_gym.bench.registry import order_by_track
    from hvff_gym.bench.tracks import (
        RANKED_TRACKS,
        TRACKS_EXPLAINED,
        best_of_tracks,
        is_best,
        tracks_of,
    )

    policies = order_by_track(list(metric["by_policy"]))
    tracks = tracks_of(policies)
    cells = {
        p: {
            "success_rate": metric["outcomes"][p]["success"] or 0.0,
            "path_efficiency": metric["by_policy"][p],
        }
        for p in policies
    }
    best = best_of_tracks(cells, tracks)
    lines = [
        "",
        f"## BARN: outcomes and BARN's metric (k = {metric['k']:g})",
        "",
        "BARN's metric: " + metric["definition"] + ". Policies are grouped by what each "
        f"reads ({TRACKS_EXPLAINED}); bold: the highest success of its track, ties broken by "
        f"the higher BARN metric (only the {' and '.join(RANKED_TRACKS)} tracks are ranked).",
        "",
        "| policy | track | planner | episodes | success | collision | timeout | BARN metric |",
        "|---|---|---|---:|---:|---:|---:|---:|",
    ]
    for policy in policies:
        value = metric["by_policy"][policy]
        o = metric["outcomes"][policy]
        shares = " | ".join(
            "-" if o[k] is None else f"{100 * o[k]:.1f} %"
            for k in ("success", "collision", "timeout")
        )
        score = "-" if value is None else f"{value:.3f}"
        name = f"**{policy}**" if is_best(best, policy) else policy
        t = tracks[policy]
        lines.append(
            f"| {name} | {t.information} | {t.planner} | {o['episodes']} | {shares} | {score} |"
        )
    return "\n".join(lines) + "\n"
