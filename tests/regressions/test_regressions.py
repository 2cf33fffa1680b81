"""Every mined failure (``benchmarks/mine_failures.py``) must now succeed under ``hvff``.

Each ``*.json`` here is a family map on which ``hvff`` once failed; the test runs the
trials the miner ran (``reset(seed=0..2)``). Maps still failing are listed in
:data:`KNOWN_UNFIXED` with the reason and are xfailed; take one off the list once it is
fixed.
"""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import pytest

import hvff_gym
from hvff_gym.policies import HVFFPolicy
from hvff_gym.policies.rollout import rollout

HERE = Path(__file__).parent
FILES = sorted(HERE.glob("*.json"))
TRIALS = 3

KNOWN_UNFIXED: dict[str, str] = {}
"""File name -> why ``hvff`` still fails there."""


@pytest.mark.parametrize("path", FILES, ids=[p.stem for p in FILES])
def test_mined_failure_is_fixed(path: Path) -> None:
    if path.name in KNOWN_UNFIXED:
        pytest.xfail(KNOWN_UNFIXED[path.name])
    ws = hvff_gym.load_workspace(path)
    assert "Mined failure" in ws.description
    env = gym.make("HVFF-Custom-v0", workspace=ws)
    policy = HVFFPolicy.from_env(env)
    outcomes = [rollout(env, policy, seed=k).outcome for k in range(TRIALS)]
    assert outcomes == ["success"] * TRIALS


def test_known_unfixed_files_exist() -> None:
    assert set(KNOWN_UNFIXED) <= {p.name for p in FILES}
