"""The moving families (``moving``, ``moving-<family>``) and the default families unchanged."""

from __future__ import annotations

import hashlib
import json

import pytest

from hvff_gym.bench import cli
from hvff_gym.bench.families import (
    DEFAULT_FAMILIES,
    DRAWS,
    FAMILIES,
    HELD_OUT_SEED_MIN,
    MOVING_FAMILIES,
    family_of,
    family_workspace,
    is_held_out,
    procedural_workspaces,
    static_family,
)
from hvff_gym.workspace.moving_procedural import moving_count

DEFAULT_MAPS_SHA256 = "16001f031ca73dd2394bca124174832dc89902ad26d1048841bf9b17bd4bb8f8"
"""sha256 of the JSON of every default family's and ``mixed``'s maps for seeds 0, 1 and
10^6, as drawn before the moving families were added (commit 9422997). Since issue 26 the
procedural maps' description names ``hvff_gym.workspace.procedural.generate_workspace``
(was ``hvff_gym.procedural...``, a removed module); with the old name put back the JSON
hashes to the digest of 9422997, bd7535459665..., so the maps themselves are unchanged."""


def test_the_default_families_draw_the_maps_they_always_drew() -> None:
    digest = hashlib.sha256()
    for family in (*DEFAULT_FAMILIES, "mixed"):
        for seed in (0, 1, HELD_OUT_SEED_MIN):
            digest.update(family_workspace(family, seed).to_json().encode())
    assert digest.hexdigest() == DEFAULT_MAPS_SHA256


def test_moving_families_are_offered_but_never_drawn_by_default() -> None:
    assert set(MOVING_FAMILIES) <= set(FAMILIES)
    assert not set(MOVING_FAMILIES) & set(DEFAULT_FAMILIES)
    expected = ("moving", *(f"moving-{f}" for f in (*DRAWS, "procedural")))
    assert expected == MOVING_FAMILIES
    assert static_family("moving") == "mixed" and static_family("moving-split-u") == "split-u"
    assert static_family("convex") == "convex"
    assert is_held_out("moving-gap-wall", 0) and not is_held_out("moving-convex", 0)
    assert is_held_out("moving", HELD_OUT_SEED_MIN)


@pytest.mark.parametrize("family", MOVING_FAMILIES)
def test_each_is_its_static_map_plus_moving_obstacles(family: str) -> None:
    for seed in (0, HELD_OUT_SEED_MIN):
        ws = family_workspace(family, seed)
        static = family_workspace(static_family(family), seed)
        assert ws == family_workspace(family, seed)
        assert (ws.obstacles, ws.start, ws.goal, ws.size_m) == (
            static.obstacles,
            static.start,
            static.goal,
            static.size_m,
        )
        assert len(ws.moving_obstacles) == moving_count(1.0) == 5
        assert ws.name == f"{family}-{seed}" and family_of(ws.name) == (family, seed)
        assert family_of(f"{ws.name}-Hidden") == (family, seed)
        assert f"Moving family '{family}'" in ws.description
        assert ("held-out split" in ws.description) == is_held_out(family, seed)
    easy = family_workspace(family, 3, difficulty=0.0)
    assert len(easy.moving_obstacles) == 1
    assert easy.moving_obstacles[0].motion.speed_mps == pytest.approx(0.15, abs=1e-3)


def test_held_out_moving_maps_draw_without_error() -> None:
    maps = procedural_workspaces(20, ["moving"], seed=HELD_OUT_SEED_MIN)
    assert [m.name for m in maps][:2] == ["moving-1000000", "moving-1000001"]
    assert all(len(m.moving_obstacles) == 5 for m in maps)
    kinds = {o.motion.type for m in maps for o in m.moving_obstacles}
    assert kinds == {"waypoints", "velocity", "random-walk"}


def test_cli_runs_the_moving_family(tmp_path) -> None:
    out = tmp_path / "run"
    code = cli.main(
        ["--procedural", "1", "--families", "moving-convex", "--procedural-seed", "1000000",
         "--policies", "vff", "--trials", "1", "--jobs", "1", "--out", str(out)]
    )  # fmt: skip
    assert code == 0
    doc = json.loads((out / "summary.json").read_text())
    assert list(doc["workspaces"]) == ["moving-convex-1000000"]
    vff = doc["procedural"]["policies"]["vff"]
    assert "collision_moving_rate" in json.dumps(doc) and vff["success_rate"] in (0.0, 1.0)


def test_a_draw_without_room_is_a_value_error_naming_the_family(monkeypatch) -> None:
    from hvff_gym.workspace import moving_procedural

    monkeypatch.setattr(moving_procedural, "moving_count", lambda difficulty: 400)
    with pytest.raises(ValueError, match=r"family_workspace\('moving-convex', seed=3\).*add fewer"):
        family_workspace("moving-convex", 3)
