"""hvff_gym.bench.partial_merge: one unknown-fraction table from several runs on the same maps."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from hvff_gym.bench import partial_merge

MAPS = ["convex-1000000", "split-u-1000001"]


def _names(fractions: list[float]) -> list[str]:
    out = []
    for f in fractions:
        for m in MAPS:
            out.append(m if f == 0 else f"{m}-Hidden" if f == 1 else f"{m}-u{round(100 * f)}s0")
    return out


def _entry(fraction: float, rate: float) -> dict[str, Any]:
    return {
        "unknown_fraction": fraction,
        "trials": 2,
        "success_rate": rate,
        "success_ci95": [max(rate - 0.2, 0.0), min(rate + 0.2, 1.0)],
        "path_efficiency": 0.9 if rate else None,
        "path_efficiency_ci95": [0.85, 0.95] if rate else None,
        "workspaces": len(MAPS),
        "cvar10_success_rate": rate,
        "collision_rate": 0.0,
        "timeout_rate": 1.0 - rate,
        "error_rate": 0.0,
    }


def _run(
    tmp: Path, name: str, policies: dict[str, list[float]], fractions: list[float], **config: Any
) -> Path:
    folder = tmp / name
    folder.mkdir()
    cfg = {
        "unknown_seed": 0,
        "seed": 0,
        "trials": 1,
        "procedural": 2,
        "workspaces": _names(fractions),
    }
    cfg.update(config)
    summary = {
        "config": cfg,
        "unknown_fraction": {
            "fractions": fractions,
            "policies": {
                p: [_entry(f, r) for f, r in zip(fractions, rates, strict=True)]
                for p, rates in policies.items()
            },
        },
    }
    (folder / "summary.json").write_text(json.dumps(summary), encoding="utf-8")
    return folder


def test_merge_keeps_each_runs_cells_and_marks_the_rest_missing(tmp_path: Path) -> None:
    known = _run(tmp_path, "known", {"hvff": [1.0, 0.5, 0.0]}, [0.0, 0.5, 1.0])
    sensors = _run(tmp_path, "sensors", {"vff": [0.5]}, [0.0])
    table, policies, _ = partial_merge.merge(
        [partial_merge.load_run(known), partial_merge.load_run(sensors)]
    )
    assert policies == ["hvff", "vff"]
    assert table["fractions"] == [0.0, 0.5, 1.0]
    assert [m["success_rate"] for m in table["policies"]["hvff"]] == [1.0, 0.5, 0.0]
    assert len(table["policies"]["vff"]) == 1  # nothing filled in


def test_main_writes_the_section_and_the_figure(tmp_path: Path) -> None:
    known = _run(tmp_path, "known", {"hvff": [1.0, 0.5]}, [0.0, 1.0])
    sensors = _run(tmp_path, "sensors", {"vff": [0.5, 0.5]}, [0.0, 1.0])
    md, png = tmp_path / "t.md", tmp_path / "f.png"
    assert (
        partial_merge.main([str(known), str(sensors), "--markdown", str(md), "--figure", str(png)])
        == 0
    )
    text = md.read_text(encoding="utf-8")
    # Grouped by track: the sensors policy (second run) before the known-map one.
    assert "| unknown fraction | vff | hvff |" in text
    assert "| *track* | sensors | known-map |" in text
    assert "| *planner* | none | global |" in text
    # One policy per ranked track: nothing is bold.
    assert "| 1 | 50.0 (30.0-70.0) | 50.0 (30.0-70.0) |" in text
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_the_best_of_each_track_is_bold_at_each_fraction(tmp_path: Path) -> None:
    known = _run(tmp_path, "known", {"hvff": [1.0, 0.5], "hvff-literal": [0.5, 0.5]}, [0.0, 1.0])
    oracle = _run(tmp_path, "oracle", {"oracle": [1.0, 1.0]}, [0.0, 1.0])
    md = tmp_path / "t.md"
    assert partial_merge.main([str(oracle), str(known), "--markdown", str(md)]) == 0
    text = md.read_text(encoding="utf-8")
    assert "| unknown fraction | hvff | hvff-literal | oracle |" in text
    # Fraction 0: hvff leads its track; fraction 1: a tie in rate and efficiency marks both.
    # The oracle (full-map) is a reference and never bold.
    assert "| 0 | **100.0 (80.0-100.0)** | 50.0 (30.0-70.0) | 100.0 (80.0-100.0) |" in text
    assert "| 1 | **50.0 (30.0-70.0)** | **50.0 (30.0-70.0)** | 100.0 (80.0-100.0) |" in text


def test_later_wins_takes_a_re_run_policy_from_the_last_run(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    first = _run(tmp_path, "first", {"hvff": [0.5, 0.5], "vff": [0.5, 0.5]}, [0.0, 1.0])
    again = _run(tmp_path, "again", {"hvff": [1.0, 1.0]}, [0.0, 1.0])
    assert partial_merge.main([str(first), str(again)]) == 2
    assert "--later-wins" in capsys.readouterr().err
    md, metrics = tmp_path / "t.md", tmp_path / "m.md"
    args = [
        str(first),
        str(again),
        "--later-wins",
        "--markdown",
        str(md),
        "--metrics",
        str(metrics),
    ]
    assert partial_merge.main(args) == 0
    assert "'hvff' taken from" in capsys.readouterr().err
    text = md.read_text(encoding="utf-8")
    assert "| unknown fraction | vff | hvff |" in text
    assert "| 1 | 50.0 (30.0-70.0) | 100.0 (80.0-100.0) |" in text
    rows = metrics.read_text(encoding="utf-8")
    assert "| hvff | known-map | global | 1 |" in rows and "100.0 (80.0-100.0)" in rows


@pytest.mark.parametrize(
    ("config", "field"),
    [
        ({"unknown_seed": 3}, "config.unknown_seed"),
        ({"trials": 2}, "config.trials"),
        ({"workspaces": ["other-1"]}, "config.workspaces"),
    ],
)
def test_runs_on_other_maps_are_refused_naming_the_field(
    tmp_path: Path, config: dict[str, Any], field: str, capsys: pytest.CaptureFixture[str]
) -> None:
    a = _run(tmp_path, "a", {"hvff": [1.0]}, [0.0])
    b = _run(tmp_path, "b", {"vff": [1.0]}, [0.0], **config)
    assert partial_merge.main([str(a), str(b)]) == 2
    err = capsys.readouterr().err
    assert field in err and str(b / "summary.json") in err


def test_a_policy_in_two_runs_and_a_run_without_the_table_are_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    a = _run(tmp_path, "a", {"hvff": [1.0]}, [0.0])
    b = _run(tmp_path, "b", {"hvff": [0.0]}, [0.0])
    assert partial_merge.main([str(a), str(b)]) == 2
    assert "policy 'hvff' is also in" in capsys.readouterr().err
    plain = tmp_path / "plain"
    plain.mkdir()
    (plain / "summary.json").write_text(json.dumps({"config": {}}), encoding="utf-8")
    assert partial_merge.main([str(plain)]) == 2
    assert "--unknown-fraction" in capsys.readouterr().err
    assert partial_merge.main([str(tmp_path / "missing")]) == 2
    assert "no such file" in capsys.readouterr().err


def test_base_workspaces_drops_the_fraction_suffix_only() -> None:
    config = {
        "workspaces": ["split-u-1000174", "split-u-1000174-u25s0", "SPSet05-Hidden", "SPSet05"]
    }
    assert partial_merge.base_workspaces(config) == ["split-u-1000174", "SPSet05"]
