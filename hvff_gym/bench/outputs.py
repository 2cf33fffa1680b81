"""What a run writes into ``--out``, and in which order.

:func:`write_outputs` writes ``figures/<workspace>.png`` and ``figures/success.png``, then
``episodes.csv``, ``metrics.md``, ``summary.json`` and, last, ``table.md``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from hvff_gym.bench import figures, report
from hvff_gym.bench.metrics import EpisodeRun
from hvff_gym.bench.registry import WorkspaceSpec


def write_outputs(out: Path, workspaces: list[WorkspaceSpec], policies: list[str],
                  runs: list[EpisodeRun], config: dict[str, Any]) -> None:
    """Write every output of a run into ``out`` (which must exist, with ``figures/``).

    Args:
        out: The output folder.
        workspaces: The run's workspaces, in report order.
        policies: The run's policy specs, in report order.
        runs: Every episode, from :func:`hvff_gym.bench.runner.run_tasks`.
        config: ``summary.json``'s ``config`` (see :func:`hvff_gym.bench.report.summary_json`).
    """
    names = [w.key for w in workspaces]
    summary = report.summarise(runs, names, policies)
    for spec in workspaces:
        trial0 = [r for r in runs if r.episode.workspace == spec.key and r.episode.trial == 0]
        figures.workspace_figure(out / "figures" / figures.figure_name(spec.key),
                                 spec.workspace, trial0)
    figures.success_figure(out / "figures" / "success.png", summary, policies)
    report.write_text(out / "episodes.csv", report.episodes_csv([r.episode for r in runs]))
    report.write_text(out / "metrics.md", report.metrics_md(summary))
    report.write_text(out / "summary.json", report.summary_json(summary, config))
    # Last, so that a table.md present means the run completed.
    report.write_text(out / "table.md", report.table_md(summary, policies, config))
