"""The trap families of ``hvff-bench --procedural`` and the robustness summary."""

from __future__ import annotations

import json

import pytest

from hvff_gym.bench import cli, robustness
from hvff_gym.bench.families import (
    DRAWS,
    FAMILIES,
    HELD_OUT_FAMILIES,
    HELD_OUT_SEED_MIN,
    family_of,
    family_workspace,
    is_held_out,
    procedural_workspaces,
)
from hvff_gym.planning import DEFAULT_MARGIN_M
from hvff_gym.planning.search import path_exists


@pytest.mark.parametrize("family", list(DRAWS))
def test_every_family_is_solvable_known_and_deterministic(family: str) -> None:
    for seed in (0, 1, HELD_OUT_SEED_MIN):
        ws = family_workspace(family, seed)
        assert ws == family_workspace(family, seed)
        assert ws.name == f"{family}-{seed}" and family_of(ws.name) == (family, seed)
        assert all(o.known for o in ws.obstacles)
        assert ws.robot_diameter_m == 0.5 and ws.size_m in (
            (16.0, 16.0),
            (12.0, 10.0),
            (10.0, 12.0),
        )
        assert path_exists(
            ws.scene(),
            (ws.start.x, ws.start.y),
            (ws.goal.x, ws.goal.y),
            cell_m=0.05,
            margin_m=DEFAULT_MARGIN_M,
            approx="under",
        )
        assert family in ws.description and str(seed) in ws.description


def test_held_out_split() -> None:
    assert HELD_OUT_FAMILIES == ("gap-wall",)
    assert is_held_out("convex", HELD_OUT_SEED_MIN) and not is_held_out("convex", 5)
    assert is_held_out("gap-wall", 0)
    assert "held-out split" in family_workspace("convex", HELD_OUT_SEED_MIN).description


def test_mixed_and_procedural_and_errors() -> None:
    maps = procedural_workspaces(3, ["mixed", "procedural"], seed=4)
    assert [m.name for m in maps] == ["mixed-4", "procedural-5", "mixed-6"]
    with pytest.raises(ValueError, match="valid: convex"):
        family_workspace("bogus", 0)
    assert set(FAMILIES) >= {"procedural", "mixed", *DRAWS}


def test_cvar_is_the_mean_of_the_worst_tenth() -> None:
    assert robustness.cvar([1.0] * 18 + [0.0, 0.5]) == pytest.approx(0.25)
    assert robustness.cvar([0.2]) == pytest.approx(0.2)
    assert robustness.cvar([]) is None


def test_episodes_that_raised_are_counted_apart_from_navigation_failures() -> None:
    cell = {"success_rate": 0.5, "successes": 1, "trials": 2, "errors": 1}
    ok = {"success_rate": 1.0, "successes": 2, "trials": 2, "errors": 0}
    doc = robustness.summarise({"convex-0": {"p": cell}, "convex-1": {"p": ok}}, ["p"])
    p = doc["policies"]["p"]
    assert p["errors"] == 1 and p["success_rate"] == 0.75
    assert p["families"]["convex"]["tuning"]["errors"] == 1
    assert [(f["workspace"], f["errors"]) for f in p["failures"]] == [("convex-0", 1)]
    text = robustness.markdown(doc)
    assert "convex-0 1/2 (1 raised)" in text and "1 episodes raised" in text


def test_cli_procedural_writes_rates_cvar_and_failure_seeds(tmp_path) -> None:
    out = tmp_path / "run"
    code = cli.main(
        [
            "--procedural",
            "2",
            "--families",
            "convex,dead-end",
            "--policies",
            "hvff-literal,oracle",
            "--trials",
            "1",
            "--jobs",
            "1",
            "--out",
            str(out),
        ]
    )
    assert code == 0
    doc = json.loads((out / "summary.json").read_text())
    assert list(doc["workspaces"]) == ["convex-0", "dead-end-1"]
    lit = doc["procedural"]["policies"]["hvff-literal"]
    # hvff-literal fails on convex-0; dead-end-1's three bars frame a pocket (its corridor;
    # traps.find_pockets), so I_LS sends it round: one success in two, the failure's seed.
    assert lit["success_rate"] == 0.5 and lit["cvar10_success_rate"] == 0.0
    assert [f["seed"] for f in lit["failures"]] == [0]
    assert doc["procedural"]["policies"]["oracle"]["success_rate"] == 1.0
    assert doc["config"]["procedural"] is True and doc["config"]["difficulty"] == 1.0
    assert "## Procedural workspaces" in (out / "metrics.md").read_text()


def test_cli_procedural_with_the_map_hidden_names_each_family(tmp_path) -> None:
    # --hide-map renames every map <family>-<seed>-Hidden; the summary still finds its family.
    assert family_of("split-u-7-Hidden") == ("split-u", 7)
    out = tmp_path / "run"
    code = cli.main(
        [
            "--procedural",
            "2",
            "--families",
            "convex,dead-end",
            "--hide-map",
            "--policies",
            "oracle",
            "--trials",
            "1",
            "--jobs",
            "1",
            "--out",
            str(out),
        ]
    )
    assert code == 0
    doc = json.loads((out / "summary.json").read_text())
    assert list(doc["workspaces"]) == ["convex-0-Hidden", "dead-end-1-Hidden"]
    assert doc["procedural"]["policies"]["oracle"]["success_rate"] == 1.0
