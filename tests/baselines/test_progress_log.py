"""``ProgressLog``: the one log of the imitation runs (a PPO run's steps, a DAgger run's rounds)."""

from __future__ import annotations

import csv
import json
import time
from pathlib import Path
from typing import Any

import pytest

pytest.importorskip("stable_baselines3")

from baselines.imitation.progress import ProgressLog

COLUMNS = ("round", "val_success_rate", "val_collision_rate", "wall_time_s")


def _row(round_index: int, success: float, collisions: float) -> dict[str, Any]:
    return {
        "round": round_index,
        "val_success_rate": success,
        "val_collision_rate": collisions,
        "wall_time_s": 0.0,
        "detail": {"only": "in run.json"},
    }


def _log(out: Path, command: str = "first") -> ProgressLog:
    return ProgressLog(
        out, "test-run/1", command, {"seed": 0}, {"train": "k"}, time.perf_counter(),
        columns=COLUMNS, step_column="round",
    )  # fmt: skip


def _checkpoint(out: Path, round_index: int) -> Path:
    path = out / f"round_{round_index}.zip"
    path.write_text(f"weights of round {round_index}")
    return path


def test_rows_by_round_pick_the_best_and_write_csv_and_run_json(tmp_path: Path) -> None:
    log = _log(tmp_path)
    # Best: success first, then fewer collisions, then the later round.
    for r, (success, collisions) in enumerate([(0.5, 0.5), (0.5, 0.25), (0.25, 0.0)]):
        log.add_row(_row(r, success, collisions), _checkpoint(tmp_path, r), env_steps=10 * r)
    assert log.best == (0.5, -0.25, 1)
    assert (tmp_path / "model.zip").read_text() == "weights of round 1"
    record = json.loads((tmp_path / "run.json").read_text())
    assert list(record)[-2:] == ["best_round", "env_steps"]
    assert (record["best_round"], record["env_steps"], len(record["rows"])) == (1, 20, 3)
    assert record["rows"][2]["detail"] == {"only": "in run.json"}
    with (tmp_path / "progress.csv").open() as f:
        table = list(csv.reader(f))
    assert table[0] == list(COLUMNS) and [row[0] for row in table[1:]] == ["0", "1", "2"]
    assert not (tmp_path / "run.json.tmp").exists()


def test_resume_takes_over_the_rows_best_and_commands(tmp_path: Path) -> None:
    first = _log(tmp_path)
    first.add_row(_row(0, 0.5, 0.0), _checkpoint(tmp_path, 0))
    first.add_row(_row(1, 0.25, 0.0), _checkpoint(tmp_path, 1))
    first.record["stopped"] = "wall time"
    first.save()
    prior = json.loads((tmp_path / "run.json").read_text())

    again = _log(tmp_path, command="second")
    again.resume(prior)
    assert again.best == (0.5, 0.0, 0) and len(again.rows) == 2
    assert again.record["commands"] == ["first", "second"] and "stopped" not in again.record
    again.add_row(_row(2, 0.75, 0.0), _checkpoint(tmp_path, 2))
    with (tmp_path / "progress.csv").open() as f:
        assert [row[0] for row in csv.reader(f)] == ["round", "0", "1", "2"]
    assert json.loads((tmp_path / "run.json").read_text())["best_round"] == 2
    assert (tmp_path / "model.zip").read_text() == "weights of round 2"
