"""baselines.imitation.card_seeds: the card's table over seeds and its held-out partial maps
come from the files given (the shipped run's, copied and edited here), never typed."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from baselines.imitation.card import PARTIAL_FILE, SEEDS_FILE, ship
from baselines.imitation.card_seeds import STUDENT_COLUMN, SeedRun, partial_figures
from baselines.imitation.student import SHIPPED_MODEL

SHIPPED = SHIPPED_MODEL.parent


def _partial_summary(path: Path, successes: list[int], trials: int = 40) -> Path:
    """A summary.json with the student's entries by unknown fraction (0, 0.5, 1)."""
    entries = [
        {
            "unknown_fraction": f,
            "trials": trials,
            "successes": ok,
            "collision_rate": 1 / trials,
            "timeout_rate": (trials - ok - 1) / trials,
        }
        for f, ok in zip((0.0, 0.5, 1.0), successes, strict=True)
    ]
    config = {
        "unknown_fractions": [0.0, 0.5, 1.0],
        "procedural_count": trials,
        "procedural_seed": 1_000_000,
        "families": ["convex", "procedural"],
        "difficulty": 1.0,
        "trials": 1,
        "jobs": 2,
    }
    path.write_text(
        json.dumps({"unknown_fraction": {"policies": {STUDENT_COLUMN: entries}}, "config": config})
    )
    return path


def _other_seed(tmp_path: Path) -> Path:
    """A copy of the shipped run folder as the run of training seed 1."""
    other = tmp_path / "seed-1"
    shutil.copytree(SHIPPED, other)
    run = json.loads((other / "run.json").read_text())
    run["config"]["seed"] = 1
    (other / "run.json").write_text(json.dumps(run))
    return other


def test_the_card_tables_every_seed_and_the_partial_maps_from_their_files(tmp_path: Path) -> None:
    other = _other_seed(tmp_path)
    more = [
        {"successes": 7, "collisions": 2, "episodes": 9},
        {"successes": 1, "collisions": 0, "episodes": 3},
    ]
    (other / "extval-procedural.json").write_text(json.dumps(more))
    bench = SHIPPED / "bench-table2-summary.json"
    mine = _partial_summary(tmp_path / "p0.json", [39, 31, 12])
    theirs = _partial_summary(tmp_path / "p1.json", [38, 30, 17])
    card = ship(
        SHIPPED,
        bench,
        SHIPPED / "test-split.json",
        tmp_path / "il",
        partial_summary=mine,
        seeds=[
            SeedRun(str(SHIPPED), str(bench), str(mine)),
            SeedRun(str(other), str(bench), str(theirs)),
        ],
    ).read_text()
    assert "| 0.5 | 31/40 | 1 | 8 | 77.5 |" in card  # the shipped model's own row
    assert "| **0** |" in card and "| 1 |" in card  # both seeds, the shipped one marked
    assert "42.5 (1)" in card and "30.0 (1)" in card  # each seed's cell at fraction 1
    assert "| 1 | 1.000 | 8/12 (2) |" in card and "| **0** | 1.000 | - |" in card  # more validation
    seeds = json.loads((tmp_path / "il" / SEEDS_FILE).read_text())
    assert [s["shipped"] for s in seeds] == [True, False]
    assert (tmp_path / "il" / PARTIAL_FILE).is_file()
    with pytest.raises(ValueError, match="do not include the shipped run"):
        ship(
            SHIPPED,
            bench,
            SHIPPED / "test-split.json",
            tmp_path / "x",
            seeds=[SeedRun(str(other), str(bench))],
        )


def test_a_summary_without_the_student_by_fraction_is_refused(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="by unknown fraction"):
        partial_figures({"workspaces": {}})
    with pytest.raises(ValueError, match="RUN,TABLE2"):
        SeedRun.parse("only-a-run")


def _heldout_summary(path: Path, successes: list[int]) -> Path:
    """An ``hvff-bench --procedural`` summary.json: one trial per map, the student's column."""
    cells = {
        f"map-{i}": {STUDENT_COLUMN: {"trials": 1, "successes": ok, "collision_rate": 1.0 - ok,
                                      "timeout_rate": 0.0}}
        for i, ok in enumerate(successes)
    }  # fmt: skip
    path.write_text(json.dumps({"workspaces": cells, "config": {"hide_map": True}}))
    return path


def test_held_out_maps_of_every_seed_are_tabled_with_their_spread(tmp_path: Path) -> None:
    other = _other_seed(tmp_path)
    bench = SHIPPED / "bench-table2-summary.json"
    mine = _heldout_summary(tmp_path / "h0.json", [1, 1, 1, 0])
    theirs = _heldout_summary(tmp_path / "h1.json", [1, 0, 0, 0])
    seeds = [SeedRun.parse(f"{SHIPPED},{bench},{mine}"), SeedRun.parse(f"{other},{bench},{theirs}")]
    assert seeds[0].heldout == str(mine) and seeds[0].partial is None
    card = ship(SHIPPED, bench, None, tmp_path / "il", heldout_summary=mine, seeds=seeds)
    text = card.read_text()
    assert "3/4 (75.0 %) | 1 |" in text and "1/4 (25.0 %) | 3 |" in text
    assert "held-out maps over the 2 seeds measured there: mean 50.0 %, range 25.0-75.0 %" in text
    figures = json.loads((tmp_path / "il" / SEEDS_FILE).read_text())
    assert [f["heldout"]["successes"] for f in figures] == [3, 1]
    with pytest.raises(ValueError, match="not a readable hvff-bench summary"):
        SeedRun.parse(f"{other},{bench},{tmp_path / 'missing.json'}")
