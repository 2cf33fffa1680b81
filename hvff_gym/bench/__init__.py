"""The benchmark: every policy on every workspace over seeded trials (``hvff-bench``).

- :mod:`~hvff_gym.bench.registry`: workspaces and policies by name (scripted names, a dotted
  path to a third-party class, ``ppo:model.zip``), with "did you mean" on a typo;
- :mod:`~hvff_gym.bench.runner`: one episode per (workspace, policy, trial), in parallel;
  :mod:`~hvff_gym.bench.ray_backend`: the same as Ray tasks, on a local instance or a cluster;
- :mod:`~hvff_gym.bench.progress`: a bar on a terminal, one line per finished cell in a log;
- :mod:`~hvff_gym.bench.metrics`: per-episode metrics and their aggregates;
- :mod:`~hvff_gym.bench.report`: ``table.md``, ``metrics.md``, ``summary.json``,
  ``episodes.csv``; :mod:`~hvff_gym.bench.figures`: the PNGs (matplotlib, imported lazily);
- :mod:`~hvff_gym.bench.outputs`: what a run writes into ``--out``, in which order, staged
  in ``--out/incomplete/`` until complete; :mod:`~hvff_gym.bench.interrupt`: Ctrl-C and
  SIGTERM (one line, exit 130 or 143);
- :mod:`~hvff_gym.bench.cli`: the ``hvff-bench`` console script.
"""

from __future__ import annotations

TABLE2_WORKSPACES: tuple[str, ...] = (
    "SPSet01",
    "SPSet02",
    "SPSet04",
    "SPSet05",
    "SPSet06",
    "SPSet07",
    "SPSet08",
)
"""The workspaces of the paper's Table 2, the benchmark's default."""

TIMING_KEYS: frozenset[str] = frozenset({"decision_ms_median", "decision_ms_p99"})
"""Metrics measured in wall-clock time: the only ones that differ between identical runs."""

RUN_KEYS: frozenset[str] = frozenset({"jobs", "backend", "address", "cpu_count", "wall_time_s"})
"""Keys of ``summary.json``'s ``config`` that describe the run, not the results."""

__all__ = ["RUN_KEYS", "TABLE2_WORKSPACES", "TIMING_KEYS"]
