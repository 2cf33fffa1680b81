"""``hvff-bench --unknown-fraction``: partially known maps as a dimension of the run."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest
from cli_errors import cli_error  # tests/bench is on sys.path

import hvff_gym
from hvff_gym.bench import TIMING_KEYS
from hvff_gym.bench.cli import main
from hvff_gym.bench.figures import SOFTWARE_TAG
from hvff_gym.bench.metrics import Episode
from hvff_gym.bench.outputs import _png_software
from hvff_gym.bench.partial import mean_interval
from hvff_gym.bench.registry import (
    BenchInputError,
    WorkspaceSpec,
    partial_maps,
    resolve_workspaces,
    shipped_model_path,
)

TINY_RUNS_GROUP = pytest.mark.xdist_group("bench-tiny-runs")
RUN = [
    "--workspaces",
    "Fig3b-TouchingPair",  # 2 obstacles: 0.5 hides one of them
    "--policies",
    "hvff,oracle",
    "--trials",
    "2",
    "--jobs",
    "1",
]


def _rows(out: Path) -> list[dict[str, str]]:
    with (out / "episodes.csv").open() as f:
        return list(csv.DictReader(f))


@pytest.fixture(scope="module")
def fraction_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("fractions")
    assert main([*RUN, "--unknown-fraction", "0,0.5,1", "--out", str(out)]) == 0
    return out


@pytest.mark.slow
def test_every_fraction_is_a_dimension_of_the_run(fraction_run: Path) -> None:
    rows = _rows(fraction_run)
    header = list(rows[0])
    assert header[:3] == ["workspace", "unknown_fraction", "policy"]
    names = {
        "0.0": "Fig3b-TouchingPair",
        "0.5": "Fig3b-TouchingPair-u50s0",
        "1.0": "Fig3b-TouchingPair-Hidden",
    }
    assert {(r["unknown_fraction"], r["workspace"]) for r in rows} == set(names.items())
    assert len(rows) == 3 * 2 * 2
    doc = json.loads((fraction_run / "summary.json").read_text())
    assert list(doc["workspaces"]) == list(names.values())
    config = doc["config"]
    assert config["unknown_fractions"] == [0.0, 0.5, 1.0] and config["unknown_seed"] == 0
    table = doc["unknown_fraction"]
    assert table["fractions"] == [0.0, 0.5, 1.0]
    for policy in ("hvff", "oracle"):
        entries = table["policies"][policy]
        assert [m["unknown_fraction"] for m in entries] == [0.0, 0.5, 1.0]
        for m in entries:
            mine = [
                r
                for r in rows
                if r["policy"] == policy and float(r["unknown_fraction"]) == m["unknown_fraction"]
            ]
            assert m["trials"] == len(mine) == 2 and m["workspaces"] == 1
            assert m["successes"] == sum(r["outcome"] == "success" for r in mine)
            lo, hi = m["success_ci95"]
            assert lo <= m["success_rate"] <= hi
    # Only the a-priori map changed: the oracle, which reads every obstacle, drives the same.
    oracle = [r for r in rows if r["policy"] == "oracle"]
    by_trial = {(r["trial"], r["path_length_m"]) for r in oracle}
    assert len(by_trial) == 2
    # Every map has its figure, and the curve over the fractions is drawn.
    figure = fraction_run / "figures" / "unknown_fraction.png"
    assert (_png_software(figure) or "").startswith(SOFTWARE_TAG)
    assert (fraction_run / "figures" / "Fig3b-TouchingPair-u50s0.png").is_file()
    table_md = (fraction_run / "table.md").read_text()
    assert "## By unknown fraction" in table_md and "| 0.5 |" in table_md
    metrics = (fraction_run / "metrics.md").read_text()
    assert "| hvff | known-map | global | 0.5 | 1 | 2 |" in metrics
    assert "| oracle | full-map | global | 1 | 1 | 2 |" in metrics
    assert metrics.index("| hvff | known-map |") < metrics.index("| oracle | full-map |")
    assert "| *track* | known-map | full-map |" in table_md


@pytest.mark.slow
@TINY_RUNS_GROUP
def test_without_the_flag_the_outputs_are_as_before(
    tiny_runs: dict[int, Path], fraction_run: Path
) -> None:
    plain = tiny_runs[1]
    with (plain / "episodes.csv").open() as f:
        assert next(csv.reader(f)) == list(Episode.__dataclass_fields__)
    doc = json.loads((plain / "summary.json").read_text())
    assert "unknown_fraction" not in doc
    assert not {"unknown_fractions", "unknown_seed"} & set(doc["config"])
    assert "unknown fraction" not in (plain / "table.md").read_text()
    assert not (plain / "figures" / "unknown_fraction.png").exists()
    # Fraction 0 is the run without the flag, row for row (the tiny run has the same map,
    # policies, trials and seed).
    skip = {*TIMING_KEYS, "unknown_fraction"}

    def strip(rows: list[dict[str, str]]) -> list[dict[str, str]]:
        return [{k: v for k, v in r.items() if k not in skip} for r in rows]

    zero = [r for r in _rows(fraction_run) if r["unknown_fraction"] == "0.0"]
    before = [r for r in _rows(plain) if r["workspace"] == "Fig3b-TouchingPair"]
    assert strip(zero) == strip(before)


def test_fraction_one_is_hide_map(tmp_path: Path) -> None:
    base = ["--workspaces", "Fig2-UTrap", "--policies", "oracle", "--trials", "1"]
    base += ["--jobs", "1", "--out"]
    assert main([*base, str(tmp_path / "a"), "--unknown-fraction", "1"]) == 0
    assert main([*base, str(tmp_path / "b"), "--hide-map"]) == 0
    a, b = (json.loads((tmp_path / d / "summary.json").read_text()) for d in "ab")
    assert list(a["workspaces"]) == list(b["workspaces"]) == ["Fig2-UTrap-Hidden"]
    # One fraction: the column and the table, but no curve to draw.
    assert not (tmp_path / "a" / "figures" / "unknown_fraction.png").exists()
    assert a["unknown_fraction"]["fractions"] == [1.0]


@pytest.mark.slow
def test_procedural_maps_at_several_fractions(tmp_path: Path) -> None:
    out = tmp_path / "run"
    argv = ["--procedural", "2", "--families", "convex,unknown-trap", "--policies", "oracle"]
    argv += ["--trials", "1", "--jobs", "1", "--unknown-fraction", "0,0.5", "--out", str(out)]
    assert main(argv) == 0
    doc = json.loads((out / "summary.json").read_text())
    assert list(doc["workspaces"]) == [
        "convex-0",
        "unknown-trap-1",
        "convex-0-u50s0",
        "unknown-trap-1-u50s0",
    ]
    failures = doc["procedural"]["policies"]["oracle"]
    assert failures["workspaces"] == 4 and failures["success_rate"] == 1.0
    families = failures["families"]
    assert families["convex"]["tuning"]["workspaces"] == 2
    assert [m["workspaces"] for m in doc["unknown_fraction"]["policies"]["oracle"]] == [2, 2]
    assert (out / "figures" / "unknown_fraction.png").is_file()
    assert not (out / "figures" / "convex-0.png").exists()  # no per-map figures, as before


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--unknown-fraction", "0.5", "--hide-map"], "--hide-map: not with --unknown-fraction"),
        (["--unknown-seed", "3"], "--unknown-seed: only with --unknown-fraction"),
        (["--unknown-fraction", "0,1.5"], "each fraction must be in [0, 1]"),
        (["--unknown-fraction", "half"], "expected comma-separated numbers in [0, 1], got 'half'"),
        (["--unknown-fraction", "0.5,0.50"], "fraction 0.50 is given twice"),
        (["--unknown-fraction", "nan"], "each fraction must be in [0, 1]"),
        (["--unknown-fraction", "0.5", "--unknown-seed", "-1"], "must be an integer >= 0"),
    ],
)
def test_bad_flags_are_refused(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, argv: list[str], message: str
) -> None:
    assert message in cli_error(capsys, [*argv, "--out", str(tmp_path)])


def test_partial_maps_order_names_and_ids() -> None:
    specs = resolve_workspaces(["SPSet01", "SPSet02"])
    maps = partial_maps(specs, [0.0, 0.25, 1.0], seed=7)
    assert [m.key for m in maps] == [
        "SPSet01",
        "SPSet02",
        "SPSet01-u25s7",
        "SPSet02-u25s7",
        "SPSet01-Hidden",
        "SPSet02-Hidden",
    ]
    assert [m.shipped for m in maps] == [True, True, False, False, False, False]
    assert [m.unknown_fraction for m in maps] == [0.0, 0.0, 0.25, 0.25, 1.0, 1.0]
    assert maps[2].workspace == hvff_gym.load_workspace("SPSet01").with_unknown(0.25, 7)
    # PPO reads no map: a partial map runs the specialist of the map it came from.
    assert shipped_model_path("ppo", "SPSet01-u25s7") == shipped_model_path("ppo", "SPSet01")


def test_a_file_named_like_another_maps_partial_map_is_refused() -> None:
    ws = hvff_gym.load_workspace("Fig2-UTrap")
    clash = WorkspaceSpec("Fig2-UTrap-u50s0", ws.with_unknown(0.5, 0), shipped=False)
    own = WorkspaceSpec(ws.name, ws, shipped=True)
    with pytest.raises(BenchInputError, match="Fig2-UTrap-u50s0 would stand for two maps"):
        partial_maps([own, clash], [0.0, 0.5], seed=0)


def test_a_file_may_not_take_a_shipped_maps_partial_name(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    data = hvff_gym.load_workspace("SPSet05").with_unknown(0.5, 0).to_dict()
    path = tmp_path / "mine.json"
    path.write_text(json.dumps(data))
    # The same partial map under its own name is accepted ...
    assert resolve_workspaces([str(path)])[0].key == "SPSet05-u50s0"
    # ... another map under that name is not.
    data["obstacles"][0]["known"] = not data["obstacles"][0]["known"]
    path.write_text(json.dumps(data))
    err = cli_error(capsys, ["--workspaces", str(path), "--out", str(tmp_path / "out")])
    assert (
        "differs from the shipped SPSet05 with --unknown-fraction 0.5 --unknown-seed 0 "
        "(obstacles' known flags)" in err
    )


def test_mean_interval() -> None:
    assert mean_interval([0.9]) is None and mean_interval([]) is None
    lo, hi = mean_interval([0.8, 1.0]) or (0.0, 0.0)
    # mean 0.9, s = 0.1414, z s / sqrt(2) = 0.196
    assert lo == pytest.approx(0.9 - 0.196, abs=1e-3) and hi == pytest.approx(0.9 + 0.196, abs=1e-3)
