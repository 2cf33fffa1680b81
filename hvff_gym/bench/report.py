"""The benchmark's text outputs: ``table.md``, ``metrics.md``, ``summary.json``, ``episodes.csv``.

Every table groups the policies by information track, what each one reads
(:func:`~hvff_gym.bench.registry.order_by_track`: sensors, known-map, full-map, unknown),
says each one's track and planner, and marks the best of each ranked track
(:func:`best_of_tracks`): rates compare fairly within a track only.

Every file is written to a temporary name in the output folder and moved into place with
``os.replace``, so an interrupted run never leaves a half-written file under a final name;
it gets the mode of any new file (0o666 less the umask).
"""

from __future__ import annotations

import csv
import hashlib
import io
import json
import math
import os
import platform
import secrets
from collections.abc import Callable, Mapping
from importlib import metadata
from pathlib import Path
from typing import Any

from hvff_gym.bench.metrics import DANGER_DISTANCE_M, Episode, EpisodeRun, aggregate
from hvff_gym.bench.registry import REPO_ROOT, model_files, observation_file, order_by_track
from hvff_gym.bench.tracks import (
    BEST_RULE,
    TRACKS_EXPLAINED,
    best_of_tracks,
    is_best,
    policies_of,
    tracks_json,
    tracks_of,
)
from hvff_gym.policies.base import COUNTER_KEYS, Track

SUMMARY_FORMAT = "hvff-bench-summary/1"
"""Value of ``summary.json``'s ``format`` key; bumped on an incompatible change."""

PAPER_COLUMNS: tuple[str, ...] = ("Geisler's GA", "Hermanu's GA", "Sedighi's GA", "HVFF")
"""Methods of the paper's Table 2 (the paper spells the second "Hermami")."""

PAPER_TABLE2: dict[str, tuple[float, float, float, float]] = {
    "SPSet01": (100, 93.3, 93.3, 100),
    "SPSet02": (0, 86.7, 100, 100),
    "SPSet04": (53, 80, 100, 100),
    "SPSet05": (0, 100, 100, 100),
    "SPSet06": (0, 20, 100, 100),
    "SPSet07": (0, 0, 86.7, 100),
    "SPSet08": (0, 0, 73.3, 100),
}
"""Success rates [%] reported in the paper's Table 2, per workspace, in PAPER_COLUMNS order."""

PAPER_TRACK = Track(information="known-map", planner="global")
"""The track of every method of the paper's Table 2: HVFF reads the known map and plans on
its visibility graph; the three GAs evolve a path on it."""

_VERSIONED = (
    "hvff-gym",
    "gymnasium",
    "numpy",
    "pymunk",
    "shapely",
    "numba",
    "stable-baselines3",
    "torch",
)


def _create_temporary(path: Path) -> Path:
    """A new empty file next to ``path``, created with mode 0o666 less the umask.

    ``tempfile.mkstemp`` would create it 0600, and the rename would carry that to every
    output; opening with ``O_CREAT | O_EXCL`` and 0o666 lets the kernel apply the umask as
    for any file a program creates, without reading the umask (``os.umask`` can only be read
    by setting it, which races with other threads).
    """
    for _ in range(100):
        tmp = path.with_name(f".{path.name}.{secrets.token_hex(4)}.tmp")
        try:
            fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
        except FileExistsError:
            continue
        os.close(fd)
        return tmp
    raise FileExistsError(f"atomic_write: no free temporary name next to {path}")


def atomic_write(path: Path, write: Callable[[str], None]) -> None:
    """Call ``write(tmp_name)`` for a temporary file next to ``path``, then rename it.

    The file gets the mode any new file gets (0o666 less the umask), not mkstemp's 0600.
    """
    tmp = _create_temporary(path)
    try:
        write(str(tmp))
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def write_text(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` atomically (UTF-8)."""

    def write(tmp: str) -> None:
        Path(tmp).write_text(text, encoding="utf-8")

    atomic_write(path, write)


def versions() -> dict[str, str]:
    """Versions of Python, the platform and the packages that decide the results:
    ``hvff-gym``, ``gymnasium``, ``numpy``, ``pymunk``, ``shapely``, ``numba`` and, for the
    learned policies, ``stable-baselines3`` and ``torch`` (``"not installed"`` if absent)."""
    out = {"python": platform.python_version(), "platform": platform.platform()}
    for name in _VERSIONED:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "not installed"
    return out


def _file_record(path: Path) -> dict[str, str]:
    """``{"path", "sha256"}`` of a file; the path relative to the repository if inside it."""
    resolved = path.resolve()
    try:
        shown = resolved.relative_to(REPO_ROOT).as_posix()
    except ValueError:
        shown = str(resolved)
    digest = hashlib.sha256()
    with resolved.open("rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return {"path": shown, "sha256": digest.hexdigest()}


def models_config(policies: list[str], workspaces: list[str]) -> dict[str, Any]:
    """``summary.json``'s ``config.models``: per learned policy (``ppo``, ``ppo-general``,
    ``il-general``, ``ppo:<path>``) and workspace, the model file used and its
    ``VecNormalize`` statistics: ``{"path", "sha256", "vecnormalize": {"path", "sha256"} |
    None}``, and for ``il-general`` also ``"observation": {"path", "sha256"}`` (its
    ``observation.json``), paths relative to the repository when inside it. Scripted and
    plugin policies have no entry."""
    models: dict[str, Any] = {}
    for policy in policies:
        per_workspace = {}
        for workspace in workspaces:
            files = model_files(policy, workspace)
            if files is None:
                break
            model, stats = files
            per_workspace[workspace] = {
                **_file_record(model),
                "vecnormalize": (None if stats is None else _file_record(stats)),
            }
            layout = observation_file(policy)
            if layout is not None:
                per_workspace[workspace]["observation"] = _file_record(layout)
        if per_workspace:
            models[policy] = per_workspace
    return models


def summarise(
    runs: list[EpisodeRun], workspaces: list[str], policies: list[str]
) -> dict[str, dict[str, dict[str, Any]]]:
    """``{workspace: {policy: aggregate}}`` in the given order."""
    groups: dict[tuple[str, str], list[EpisodeRun]] = {}
    for run in runs:
        groups.setdefault((run.episode.workspace, run.episode.policy), []).append(run)
    return {w: {p: aggregate(groups[w, p]) for p in policies} for w in workspaces}


def _clean(value: Any) -> Any:
    """NaN and inf to None, recursively, so the JSON is standard."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: _clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_clean(v) for v in value]
    return value


def summary_json(
    summary: dict[str, Any], config: dict[str, Any], extra: dict[str, Any] | None = None
) -> str:
    """The ``summary.json`` text (format :data:`SUMMARY_FORMAT`, schema in
    docs/benchmark.md).

    Keys: ``format``; ``workspaces`` (``{workspace: {policy: aggregate}}``, see
    :func:`hvff_gym.bench.metrics.aggregate`); ``tracks`` (:func:`tracks_json`); ``config``
    as given (the CLI's holds ``workspaces``, ``policies``, ``trials``, ``seed``,
    ``trial_seed``, ``hide_map``, ``env``, ``models`` (:func:`models_config`), ``jobs``,
    ``cpu_count``, ``wall_time_s``); and ``versions`` (:func:`versions`); then the keys of
    ``extra`` (``procedural`` of a ``--procedural`` run,
    :func:`hvff_gym.bench.robustness.summarise`). Keys are only ever added within one
    format.
    """
    doc = {
        "format": SUMMARY_FORMAT,
        "workspaces": summary,
        "tracks": tracks_json(summary),
        "config": config,
        "versions": versions(),
        **(extra or {}),
    }
    return json.dumps(_clean(doc), indent=2) + "\n"


def _pct(rate: float) -> str:
    return f"{100 * rate:.1f}"


def _bold(text: str, bold: bool) -> str:
    return f"**{text}**" if bold else text


def _paper(value: float) -> str:
    return f"{value:g}"


def table_md(summary: dict[str, Any], policies: list[str], config: dict[str, Any]) -> str:
    """Table 2's layout: success rate [%] per workspace and policy, then the paper's values.

    The paper's columns ("... (reported in the paper)") appear only if the paper reports at
    least one workspace of the run, and are filled only in that workspace's row: a custom or
    ``-Hidden`` workspace has no reported value.
    """
    with_paper = any(w in PAPER_TABLE2 for w in summary)
    paper = [f"{m} (reported in the paper)" for m in PAPER_COLUMNS] if with_paper else []
    policies = order_by_track(policies)
    tracks = tracks_of(policies)
    intro = (
        f"Success rate [%] over {config['trials']} trials (trial k = reset(seed="
        f"{config['seed']}+k), default start jitter); success = goal reached without "
        f"contact. Columns are grouped by what each policy reads (its track, first row; "
        f"{TRACKS_EXPLAINED}): rates compare fairly within a track, and a comparison "
        f"across tracks must name them. Bold: {BEST_RULE}."
    )
    if paper:
        intro += (
            f" The last {len(paper)} columns are the paper's Table 2 as reported there, "
            f"not measured here (each reads the known map)."
        )
    paper_tracks = [PAPER_TRACK] * len(paper)
    column_tracks = [tracks[p] for p in policies] + paper_tracks
    lines = [
        intro,
        "",
        "| " + " | ".join(["workspace", *policies, *paper]) + " |",
        "|---|" + "---:|" * (len(policies) + len(paper)),
        "| *track* | " + " | ".join(t.information for t in column_tracks) + " |",
        "| *planner* | " + " | ".join(t.planner for t in column_tracks) + " |",
    ]
    errored = 0
    for w, cells in summary.items():
        best = best_of_tracks(cells, tracks)
        measured = [_bold(_rate_cell(cells[p]), is_best(best, p)) for p in policies]
        errored += sum(cells[p].get("errors", 0) for p in policies)
        reported = [_paper(v) for v in PAPER_TABLE2[w]] if w in PAPER_TABLE2 else [""] * len(paper)
        lines.append("| " + " | ".join([w, *measured, *reported]) + " |")
    if errored:
        lines += [
            "",
            f'{errored} episode(s) raised instead of ending ("N err" in a cell): each counts '
            "as a failure in its rate; its traceback is in episodes.csv (outcome error).",
        ]
    backend = config.get("backend", "process")
    where = (
        f"on the Ray cluster at {config['address']}"
        if config.get("address")
        else f"on a machine with {config['cpu_count']} cores, --jobs {config['jobs']}"
        + (", --backend ray" if backend == "ray" else "")
    )
    lines += ["", f"Wall time {config['wall_time_s']:.1f} s {where}."]
    return "\n".join(lines) + "\n"


def _rate_cell(m: dict[str, Any]) -> str:
    """A success rate [%], with the number of errored episodes if there were any."""
    errors = m.get("errors", 0)
    return _pct(m["success_rate"]) + (f" ({errors} err)" if errors else "")


def _fmt(value: Any, digits: int = 3) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "-"
    if isinstance(value, float):
        return f"{value:.{digits}f}"
    return str(value)


def has_moving_collisions(summary: dict[str, Any]) -> bool:
    """Whether any (workspace, policy) cell of ``summary`` is of a workspace with moving
    obstacles (it measured ``min_moving_distance_m``) or had a contact with one (a
    ``collision_moving_rate`` above 0; a summary written before the rate existed has
    none)."""
    return any(
        "min_moving_distance_m" in m or (m.get("collision_moving_rate") or 0.0) > 0
        for cells in summary.values()
        for m in cells.values()
    )


def moving_md(summary: dict[str, Any]) -> str:
    """A section on the moving obstacles, ``""`` if no cell measured them: per (workspace,
    policy) the moving-collision rate, the smallest distance between the robot's edge and a
    moving obstacle, and the mean share of the steps closer than
    :data:`~hvff_gym.bench.metrics.DANGER_DISTANCE_M` (CrowdNav's danger frequency)."""
    rows = [
        f"| {w} | {p} | {_pct(m['collision_moving_rate'])} "
        f"| {_fmt(m['min_moving_distance_m'])} | {_pct(m['moving_danger_share'])} |"
        for w, cells in summary.items()
        for p in order_by_track(list(cells))
        if "min_moving_distance_m" in (m := cells[p])
    ]
    if not rows:
        return ""
    danger = f"{DANGER_DISTANCE_M:g} m"
    lines = [
        "",
        "## Moving obstacles",
        "",
        "Distances are between the robot's edge and the nearest moving obstacle after each "
        f"step. Danger = the share of an episode's steps closer than {danger} (CrowdNav's "
        "danger frequency, its discomfort distance), averaged over the episodes.",
        "",
        "| workspace | policy | collision moving [%] | min distance [m] "
        f"| danger (< {danger}) [% of steps] |",
        "|---|---|---:|---:|---:|",
        *rows,
    ]
    return "\n".join(lines) + "\n"


def metrics_md(summary: dict[str, Any]) -> str:
    """One table of every aggregate metric per (workspace, policy), the policies of each
    workspace grouped by track, the best of each ranked track in bold; then the policies'
    counters (:func:`counters_md`).

    Collisions are split by kind where any cell is of a workspace with moving obstacles or
    had a contact with one (:func:`has_moving_collisions`): ``collision static [%]`` (walls
    and static obstacles, ``collision_rate``) and ``collision moving [%]``
    (``collision_moving_rate``), and a section on the moving obstacles follows
    (:func:`moving_md`); a static run keeps its single ``collision [%]`` column as it was."""
    policies = order_by_track(policies_of(summary))
    tracks = tracks_of(policies)
    moving = has_moving_collisions(summary)
    collision_head = "collision static [%] | collision moving [%]" if moving else "collision [%]"
    head = (
        f"| workspace | policy | track | planner | success [%] (95% Wilson) | {collision_head} "
        "| timeout [%] | error [%] | path [m] (std) | efficiency | time to goal [s] "
        "| BARN score | smoothness [rad/m] | min clearance [m] | decision median / p99 [ms] |"
    )
    moving_note = (
        " Collision static = a contact with a wall or a static obstacle; collision moving = "
        "with a moving obstacle (outcome collision_moving; an episode touching both counts "
        "as static)."
        if moving
        else ""
    )
    lines = [
        "Path length, efficiency, time to goal and smoothness are over successful episodes. "
        "Efficiency = (oracle's shortest feasible length - goal radius) / path length. "
        "BARN score = mean over every trial of 1[success] * OT / clip(AT, 2 OT, 8 OT), "
        "OT = that length / the robot's maximum speed, AT = the time to the goal "
        "(the BARN challenge's navigation metric, Perille et al. 2020; at most 0.5). "
        "Error = the episode raised (a failure in every rate and a 0 in the score; its "
        "traceback is in episodes.csv). "
        "Decision times are wall-clock and vary between runs. "
        f"Track = what the policy reads ({TRACKS_EXPLAINED}); rows are grouped by it, and "
        f"metrics compare fairly within a track. Bold policy: {BEST_RULE}." + moving_note,
        "",
        head,
        "|---|---|---|---|" + "---:|" * (12 if moving else 11),
    ]
    for w, cells in summary.items():
        best = best_of_tracks(cells, tracks)
        for p in policies:
            m = cells[p]
            lo, hi = m["success_ci95"]
            collisions = _pct(m["collision_rate"])
            if moving:
                collisions += f" | {_pct(m.get('collision_moving_rate', 0.0))}"
            lines.append(
                f"| {w} | {_bold(p, is_best(best, p))} | {tracks[p].information} "
                f"| {tracks[p].planner} | {_pct(m['success_rate'])} ({_pct(lo)}-{_pct(hi)}) "
                f"| {collisions} | {_pct(m['timeout_rate'])} "
                f"| {_pct(m['error_rate'])} "
                f"| {_fmt(m['path_length_m'], 2)} ({_fmt(m['path_length_std_m'], 2)}) "
                f"| {_fmt(m['path_efficiency'])} | {_fmt(m['time_to_goal_s'], 1)} "
                f"| {_fmt(m['barn_score'])} "
                f"| {_fmt(m['smoothness_rad_per_m'])} | {_fmt(m['min_clearance_m'])} "
                f"| {_fmt(m['decision_ms_median'])} / {_fmt(m['decision_ms_p99'])} |"
            )
    return "\n".join(lines) + "\n" + moving_md(summary) + counters_md(summary)


_COUNTER_HEADS = {
    "replans": "replans",
    "stalls": "stalls",
    "sensed_replans": "sensed replans",
    "sighted_holds": "sighted holds",
    "vo_refusals": "VO refusals",
    "fallback_steps": "fallback steps",
    "planner_steps": "planner steps",
}


def _counter_cell(entry: dict[str, Any] | None) -> str:
    """``mean (max N)``, with the mean share of the steps for a step counter; ``-``."""
    if entry is None:
        return "-"
    text = f"{entry['mean']:.1f} (max {entry['max']})"
    if entry.get("mean_share") is not None:
        text += f", {_pct(entry['mean_share'])} % of steps"
    return text


def counters_md(summary: dict[str, Any]) -> str:
    """``metrics.md``'s section on the policies' own counters
    (:data:`~hvff_gym.policies.base.COUNTER_KEYS`), per workspace and policy that reports
    any: each counter's mean and maximum over the episodes (a step counter also as its mean
    share of the steps), and how many successes needed the grid fallback
    (``fallback_steps > 0``); ``-`` for a counter the policy does not report."""
    policies = order_by_track(policies_of(summary))
    tracks = tracks_of(policies)
    rows = []
    for w, cells in summary.items():
        for p in policies:
            m = cells[p]
            counters = m.get("counters") or {}
            if not counters:
                continue
            with_fallback = m.get("successes_with_fallback")
            fallback = "-" if with_fallback is None else f"{with_fallback} of {m['successes']}"
            rows.append(
                f"| {w} | {p} | {tracks[p].information} | "
                + " | ".join(_counter_cell(counters.get(k)) for k in COUNTER_KEYS)
                + f" | {fallback} |"
            )
    lines = [
        "",
        "## Policy counters",
        "",
    ]
    if not rows:
        lines.append(
            "No policy of this run reports counters (re-plans, stalls, fallback or planner steps)."
        )
        return "\n".join(lines) + "\n"
    lines += [
        "What each policy reports of itself at the end of an episode, mean (max) over the "
        "episodes that report it; a step counter also as its mean share of the episode's "
        "steps. Sighted holds = steps a virtual goal in reach was held, the next target out "
        "of sight on the sensed map (hvff+); VO refusals = virtual-obstacle sizes its safety "
        "check refused (hvff+); fallback steps = steps steered along a grid-fallback path; "
        "planner steps = steps steered toward a planner's point (a virtual goal, a graph "
        "vertex). "
        "Successes with fallback = successes with fallback steps > 0, of all successes. "
        "- = not reported by the policy.",
        "",
        "| workspace | policy | track | "
        + " | ".join(_COUNTER_HEADS[k] for k in COUNTER_KEYS)
        + " | successes with fallback |",
        "|---|---|---|" + "---:|" * (len(COUNTER_KEYS) + 1),
        *rows,
    ]
    return "\n".join(lines) + "\n"


def episodes_csv(
    episodes: list[Episode], unknown_fraction: Mapping[str, float] | None = None
) -> str:
    """One row per episode with every metric (empty cell = not applicable or, in an
    ``error`` row, not measured); the last column, ``error``, holds an errored episode's
    traceback (quoted, over several lines), empty otherwise.

    ``unknown_fraction`` (``{workspace: fraction}``, from ``--unknown-fraction``) adds a
    column of that name after ``workspace``; without it the columns are as they were."""
    buf = io.StringIO()
    fields = list(Episode.__dataclass_fields__)
    if unknown_fraction is not None:
        fields.insert(fields.index("workspace") + 1, "unknown_fraction")
    writer = csv.DictWriter(buf, fieldnames=fields, lineterminator="\n")
    writer.writeheader()
    for e in episodes:
        row = e.row()
        if unknown_fraction is not None:
            row["unknown_fraction"] = unknown_fraction[e.workspace]
        writer.writerow(
            {
                k: ("" if v is None else repr(v) if isinstance(v, float) else v)
                for k, v in row.items()
            }
        )
    return buf.getvalue()
