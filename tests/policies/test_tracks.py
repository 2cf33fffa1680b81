"""Every policy's declared track (what it reads, how it plans), checked against what it does."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from hvff_gym.envs.navigation import NavigationEnv
from hvff_gym.policies import SCRIPTED_POLICIES
from hvff_gym.policies.base import (
    INFORMATION_TRACKS,
    PLANNERS,
    TRACK_ORDER,
    UNKNOWN,
    ScriptedPolicy,
    Track,
    declared_track,
)
from hvff_gym.policies.learned import RecurrentStudentPolicy, SB3Policy, StudentPolicy
from hvff_gym.policies.rollout import rollout
from hvff_gym.workspace import load_workspace

EXPECTED: dict[str, tuple[str, str]] = {
    "vff": ("sensors", "none"),
    "hvff": ("known-map", "global"),
    "hvff-literal": ("known-map", "global"),
    "hvff+": ("known-map", "global"),
    "vgraph-vff": ("known-map", "global"),
    "oracle": ("full-map", "global"),
    "ga-geisler": ("known-map", "global"),
    "ga-hermanu": ("known-map", "global"),
    "ga-sedighi": ("known-map", "global"),
    "dwa": ("sensors", "local"),
    "dwa-global": ("known-map", "global"),
    "dwa-vo": ("sensors", "local"),
    "vfh+": ("sensors", "local"),
    "bug2": ("sensors", "none"),
    "tangent-bug": ("sensors", "local"),
}
"""The track of every scripted policy and why (each read in its code):

- vff, bug2: ranges, pose and goal, a rule (forces; the m-line); vfh+, dwa, dwa-vo (its
  tracker too reads only the ranges and the pose), tangent-bug the
  same with a search around the robot (candidate valleys, admissible arcs, the local tangent
  graph); none reads ``known_map.obstacles``.
- hvff, hvff-literal, hvff+ (its hidden map still a known map, however empty), vgraph-vff:
  the known obstacles' visibility graph; the GAs evolve a path on the known map's grid;
  dwa-global aims at the known map's grid path.
- oracle: ``env.unwrapped.workspace``, every obstacle.
"""


def test_the_vocabulary_and_its_order() -> None:
    assert INFORMATION_TRACKS == ("sensors", "known-map", "full-map")
    assert PLANNERS == ("none", "local", "global")
    assert TRACK_ORDER[:-1] == INFORMATION_TRACKS and TRACK_ORDER[-1] == UNKNOWN


def test_every_scripted_policy_declares_its_own_track() -> None:
    # On the class itself, not inherited: hvff-literal would otherwise be VFF's "sensors".
    for name, cls in SCRIPTED_POLICIES.items():
        assert "information" in vars(cls) and "planner" in vars(cls), name
    tracks = {n: declared_track(c) for n, c in SCRIPTED_POLICIES.items()}
    assert {n: (t.information, t.planner) for n, t in tracks.items()} == EXPECTED


def test_the_base_class_and_learned_policies() -> None:
    assert "information" not in vars(ScriptedPolicy)  # nothing to inherit by mistake
    assert declared_track(ScriptedPolicy) == Track(UNKNOWN, UNKNOWN)
    assert declared_track(SB3Policy) == Track("sensors", "none")
    # il-general reads the known map's cost-to-go window, a global search's result.
    assert declared_track(StudentPolicy) == Track("known-map", "global")
    # il-sensors: a GRU over the env's observation alone.
    assert declared_track(RecurrentStudentPolicy) == Track("sensors", "none")


class _Silent:
    def reset(self, observation: np.ndarray, info: dict[str, Any]) -> None:
        """Nothing."""


class _Misdeclared(_Silent):
    information = "lidar"


def test_undeclared_is_unknown_and_a_wrong_value_is_refused() -> None:
    assert declared_track(_Silent) == Track(UNKNOWN, UNKNOWN)
    assert declared_track(_Silent()) == Track(UNKNOWN, UNKNOWN)
    with pytest.raises(ValueError, match=r"_Misdeclared\.information = 'lidar' is not one of"):
        declared_track(_Misdeclared)


def _poses(name: str, hidden: bool) -> np.ndarray:
    ws = load_workspace("Fig2-UTrap")
    env = NavigationEnv(ws.with_map_hidden() if hidden else ws)
    return rollout(env, SCRIPTED_POLICIES[name].from_env(env), seed=3, max_steps=120).poses


@pytest.mark.parametrize("name", sorted(SCRIPTED_POLICIES))
def test_the_track_is_what_the_policy_reads(name: str) -> None:
    # Fig2-UTrap's U lies across the line of sight. Marking it unknown must change nothing
    # for a policy that reads only its sensors, or every obstacle anyway (the oracle); a
    # policy that reads the known map must notice (within 120 steps, here every one does).
    known, hidden = _poses(name, False), _poses(name, True)
    same = known.shape == hidden.shape and np.array_equal(known, hidden)
    assert same == (SCRIPTED_POLICIES[name].information != "known-map")
