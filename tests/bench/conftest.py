"""Shared fixtures of the benchmark tests: one tiny run, reused."""

from __future__ import annotations

from pathlib import Path

import pytest
from tiny_bench import TINY  # tests/bench is on sys.path

from hvff_gym.bench.cli import main


@pytest.fixture(scope="session")
def tiny_runs(tmp_path_factory: pytest.TempPathFactory) -> dict[int, Path]:
    """The tiny run with --jobs 1 and with --jobs 2: {jobs: out folder}."""
    outs = {}
    for jobs in (1, 2):
        out = tmp_path_factory.mktemp(f"tiny_jobs{jobs}")
        assert main([*TINY, "--jobs", str(jobs), "--out", str(out)]) == 0
        outs[jobs] = out
    return outs
