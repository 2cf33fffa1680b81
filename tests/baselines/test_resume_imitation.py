"""``python -m baselines.imitation train`` resumes a run found in ``--out``."""

from __future__ import annotations

import csv
import json
from pathlib import Path
from typing import Any

import pytest
from _imitation_args import tiny_train_args


def _train(out: Path, *extra: str) -> dict[str, Any]:
    from baselines.imitation.__main__ import main

    record: dict[str, Any] = main(
        tiny_train_args(
            out, *extra, net_arch="8", max_steps="60", train_maps="1",
            unknown_fraction_range="0,1",
        )
    )  # fmt: skip
    return record


def _rows(out: Path) -> list[dict[str, Any]]:
    """run.json's rows without the wall time (the one column a resume changes)."""
    rows = json.loads((out / "run.json").read_text())["rows"]
    return [{k: v for k, v in row.items() if k != "wall_time_s"} for row in rows]


def test_a_run_stopped_by_its_round_limit_resumes_as_if_never_stopped(tmp_path: Path) -> None:
    whole = tmp_path / "whole"
    _train(whole, "--rounds", "2")
    parts = tmp_path / "parts"
    _train(parts, "--rounds", "0")
    first = _rows(parts)
    assert [r["round"] for r in first] == [0]
    record = _train(parts, "--rounds", "2")
    assert [r["round"] for r in record["rows"]] == [0, 1, 2]
    assert json.dumps(_rows(parts)[:1]) == json.dumps(first)  # the finished round as it was
    # ... and the rounds after it are those of the uninterrupted run, bit for bit.
    assert json.dumps(_rows(parts)) == json.dumps(_rows(whole))
    run = json.loads((parts / "run.json").read_text())
    assert len(run["commands"]) == 2 and "--rounds 0" in run["commands"][0]
    assert run["env_steps"] == json.loads((whole / "run.json").read_text())["env_steps"]
    assert run["unknown_drawn"] == json.loads((whole / "run.json").read_text())["unknown_drawn"]
    progress = list(csv.DictReader((parts / "progress.csv").open()))
    assert [int(p["round"]) for p in progress] == [0, 1, 2]
    assert (parts / "checkpoints" / "round_2.zip").is_file()


def test_a_crashed_run_continues_from_its_last_finished_round(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from baselines.imitation import dagger, validation

    real = validation.validate_student
    calls = {"n": 0}

    def crash_in_round_1(*args: Any, **kwargs: Any) -> Any:
        calls["n"] += 1
        if calls["n"] == 2:
            raise RuntimeError("injected fault")
        return real(*args, **kwargs)

    out = tmp_path / "run"
    monkeypatch.setattr(dagger, "validate_student", crash_in_round_1)
    with pytest.raises(RuntimeError, match="injected fault"):
        _train(out, "--rounds", "2")
    before = _rows(out)
    assert [r["round"] for r in before] == [0]
    monkeypatch.setattr(dagger, "validate_student", real)
    record = _train(out, "--rounds", "2")
    assert [r["round"] for r in record["rows"]] == [0, 1, 2]
    assert json.dumps(_rows(out)[:1]) == json.dumps(before)
    # Nothing left to do: a third call changes no row.
    again = _train(out, "--rounds", "2")
    assert [r["round"] for r in again["rows"]] == [0, 1, 2]
    kept = [{k: v for k, v in r.items() if k != "wall_time_s"} for r in record["rows"]]
    assert json.dumps(_rows(out)) == json.dumps(kept)  # (json: nan equals nan)


def test_resuming_with_other_settings_names_them(tmp_path: Path) -> None:
    out = tmp_path / "run"
    _train(out, "--rounds", "0")
    with pytest.raises(ValueError, match=r"learning_rate: run 0\.001, given 0\.01") as info:
        _train(out, "--rounds", "1", "--learning-rate", "0.01")
    assert "run.json" in str(info.value) and "new --out" in str(info.value)
    # The wall-time limit may change (it extends a run).
    record = _train(out, "--rounds", "1", "--max-wall-time-min", "60")
    assert [r["round"] for r in record["rows"]] == [0, 1]


def test_a_run_without_saved_state_is_refused(tmp_path: Path) -> None:
    out = tmp_path / "run"
    _train(out, "--rounds", "0")
    run = json.loads((out / "run.json").read_text())
    del run["resume_state"]
    (out / "run.json").write_text(json.dumps(run))
    with pytest.raises(ValueError, match="cannot resume"):
        _train(out, "--rounds", "1")
