"""Progress: one line per finished (workspace, policy) cell when stderr is not a terminal."""

from __future__ import annotations

import io
import re
from pathlib import Path

import pytest

from hvff_gym.bench import registry, runner
from hvff_gym.bench.cli import main

LINE = re.compile(
    r"hvff-bench: (\S+) (\S+) (\d+)/(\d+) trials, (\d+\.\d) % success "
    r"\[(\d+)/(\d+) cells, (\d+) s\]"
)


@pytest.mark.slow
@pytest.mark.parametrize("jobs", [1, 2])
def test_one_line_per_finished_cell_when_stderr_is_not_a_terminal(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, jobs: int
) -> None:
    assert (
        main(
            [
                "--workspaces",
                "Fig3b-TouchingPair,SPSet01",
                "--policies",
                "oracle,bench_plugin:KnownMapPolicy",
                "--trials",
                "2",
                "--jobs",
                str(jobs),
                "--out",
                str(tmp_path),
            ]
        )
        == 0
    )
    lines = [
        m.groups()
        for m in map(LINE.fullmatch, capsys.readouterr().err.splitlines())
        if m is not None
    ]
    assert len(lines) == 4
    assert [int(g[5]) for g in lines] == [1, 2, 3, 4]  # cells done, in finishing order
    assert {g[6] for g in lines} == {"4"}
    cells = {(g[0], g[1]): (g[2], g[3], g[4]) for g in lines}
    assert cells == {
        ("Fig3b-TouchingPair", "oracle"): ("2", "2", "100.0"),
        ("Fig3b-TouchingPair", "bench_plugin:KnownMapPolicy"): ("2", "2", "0.0"),
        ("SPSet01", "oracle"): ("2", "2", "100.0"),
        ("SPSet01", "bench_plugin:KnownMapPolicy"): ("2", "2", "0.0"),
    }
    seconds = [int(g[7]) for g in lines]
    assert seconds == sorted(seconds)


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_a_terminal_gets_the_bar_and_no_lines() -> None:
    pytest.importorskip("tqdm")
    from hvff_gym.bench.progress import Progress

    specs = registry.resolve_workspaces(["Fig3b-TouchingPair"])
    tasks = runner.make_tasks(specs, ["bench_plugin:KnownMapPolicy"], 2, 0)
    runs = runner.run_tasks(tasks, jobs=1)
    for stream, lines in ((_Terminal(), 0), (io.StringIO(), 1)):
        with Progress(tasks, stream=stream) as progress:
            for run in runs:
                progress.update(run)
        text = stream.getvalue()
        assert len([x for x in text.splitlines() if LINE.fullmatch(x)]) == lines, text
        if lines == 0:
            assert "2/2" in text  # tqdm's bar: 2 of 2 episodes
