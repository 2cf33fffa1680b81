"""Shared fixtures of the benchmark tests: one tiny run, reused."""

from __future__ import annotations

import signal
from collections.abc import Iterator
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


@pytest.fixture
def ctrl_c_raises() -> Iterator[None]:
    """SIGINT raises KeyboardInterrupt here and in the children a test starts, as in a shell.

    A pytest-xdist worker inherits SIGINT ignored (execnet's workers ignore it), and an
    ignored signal stays ignored across ``exec``: a child hvff-bench would then run to the end
    through a Ctrl-C, as any program started in the background of a script does (on purpose:
    hvff-bench keeps an inherited SIG_IGN). A handled signal is reset to the default at
    ``exec``, so with Python's own handler here the children get Ctrl-C as from a terminal.
    """
    before = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, before)
