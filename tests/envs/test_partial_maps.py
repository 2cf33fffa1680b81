"""``gym.make(id, unknown_fraction=p, unknown_seed=s)``: the paper's partially known maps."""

from __future__ import annotations

import pickle

import gymnasium as gym
import numpy as np
import pytest

import hvff_gym
from hvff_gym import generate_workspace
from hvff_gym.envs import CUSTOM_ENV_ID, RANDOM_ENV_ID, unwrap
from hvff_gym.policies.oracle import PathFollowerPolicy

IDS = sorted(i for i in gym.registry if i.startswith("HVFF-"))
REQUIRED_KWARGS: dict[str, dict[str, object]] = {CUSTOM_ENV_ID: {"workspace": "SPSet02"}}


def _drive(env: gym.Env, seed: int, steps: int = 60) -> list[tuple[np.ndarray, float]]:
    """A fixed sequence of actions: the observations and rewards it gives."""
    obs, _ = env.reset(seed=seed)
    out = [(obs, 0.0)]
    actions = np.random.default_rng(7).uniform(-1.0, 1.0, size=(steps, 2))
    for action in actions:
        obs, reward, terminated, truncated, _ = env.step(action.astype(np.float32))
        out.append((obs, float(reward)))
        if terminated or truncated:
            break
    return out


@pytest.mark.parametrize("ident", IDS)
def test_every_id_takes_unknown_fraction(ident: str) -> None:
    kwargs = REQUIRED_KWARGS.get(ident, {})
    full = unwrap(gym.make(ident, **kwargs))
    half = unwrap(gym.make(ident, **kwargs, unknown_fraction=0.5))
    half.reset(seed=2)
    full.reset(seed=2)
    ws = half.workspace
    # The physics is the same map; only the a-priori map lost obstacles.
    assert [o.vertices for o in ws.obstacles] == [o.vertices for o in full.workspace.obstacles]
    n = len(full.workspace.known_obstacles)
    assert len(half.known_map.obstacles) == n - int(np.floor(0.5 * n + 0.5))
    assert half.known_map.obstacles == ws.known_obstacles


def test_a_shipped_id_hides_the_chosen_obstacles_from_the_known_map_only() -> None:
    env = gym.make("HVFF-SPSet08-v0", unknown_fraction=0.5)
    u = unwrap(env)
    expected = hvff_gym.load_workspace("SPSet08").with_unknown(0.5, 0)
    assert u.workspace == expected and u.workspace.name == "SPSet08-u50s0"
    assert u.known_map.obstacles == expected.known_obstacles and len(u.known_map.obstacles) == 4
    assert len(u.world.scene.obstacles) == 9  # every obstacle is simulated and sensed
    # Same actions, same seed: bitwise the same episode as the fully known map.
    a, b = _drive(env, 3), _drive(gym.make("HVFF-SPSet08-v0"), 3)
    assert len(a) == len(b)
    for (obs_a, r_a), (obs_b, r_b) in zip(a, b, strict=True):
        np.testing.assert_array_equal(obs_a, obs_b)
        assert r_a == r_b
    # The choice is made once: every reset keeps the map.
    env.reset(seed=11)
    assert u.workspace == expected
    # The oracle still reads every obstacle.
    oracle = PathFollowerPolicy.from_env(env)
    assert len(oracle.workspace.obstacles) == 9 and len(oracle.known_map.obstacles) == 4


def test_the_seed_picks_the_choice_and_pickling_keeps_it() -> None:
    a = unwrap(gym.make("HVFF-SPSet01-v0", unknown_fraction=0.5, unknown_seed=4))
    b = unwrap(gym.make("HVFF-SPSet01-v0", unknown_fraction=0.5))
    assert a.workspace == hvff_gym.load_workspace("SPSet01").with_unknown(0.5, 4)
    assert a.known_map.obstacles != b.known_map.obstacles
    a.reset(seed=0)
    clone = pickle.loads(pickle.dumps(a))
    assert clone.workspace == a.workspace and clone.known_map == a.known_map
    assert (clone.unknown_fraction, clone.unknown_seed) == (0.5, 4)


def test_one_is_hide_map_and_zero_is_the_map() -> None:
    ws = hvff_gym.load_workspace("SPSet05")
    one = unwrap(gym.make(CUSTOM_ENV_ID, workspace=ws, unknown_fraction=1))
    assert one.workspace == ws.with_map_hidden() and one.known_map.obstacles == ()
    zero = unwrap(gym.make(CUSTOM_ENV_ID, workspace=ws, unknown_fraction=0.0))
    assert zero.workspace is ws


def test_random_env_chooses_per_map_from_its_seed() -> None:
    env = gym.make(RANDOM_ENV_ID, unknown_fraction=0.5)
    plain = gym.make(RANDOM_ENV_ID)
    for seed in (0, 5):
        obs, info = env.reset(seed=seed)
        obs0, info0 = plain.reset(seed=seed)
        s = info["workspace_seed"]
        assert s == info0["workspace_seed"]  # the choice draws nothing from np_random
        np.testing.assert_array_equal(obs, obs0)
        u = unwrap(env)
        assert u.workspace == generate_workspace(s).with_unknown(0.5, s)
        assert u.known_map.obstacles == u.workspace.known_obstacles
        assert len(u.known_map.obstacles) < len(unwrap(plain).known_map.obstacles)
    fixed = gym.make(RANDOM_ENV_ID, unknown_fraction=0.5, unknown_seed=9)
    _, info = fixed.reset(seed=5)
    s = info["workspace_seed"]
    assert unwrap(fixed).workspace == generate_workspace(s).with_unknown(0.5, 9)


def test_make_vec_passes_it_on() -> None:
    envs = gym.make_vec(
        "HVFF-SPSet08-v0",
        num_envs=2,
        vectorization_mode="vector_entry_point",
        unknown_fraction=0.5,
    )
    try:
        for sub in envs.unwrapped.envs:  # type: ignore[attr-defined]
            assert len(sub.known_map.obstacles) == 4 and len(sub.workspace.obstacles) == 9
    finally:
        envs.close()


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"unknown_fraction": 1.5}, r"unknown_fraction=\.\.\.\): .* in \[0, 1\], got 1\.5"),
        ({"unknown_fraction": "half"}, r"got 'half'"),
        ({"unknown_fraction": True}, r"got True"),
        ({"unknown_seed": -1}, r"unknown_seed=\.\.\.\): .* int >= 0, got -1"),
        ({"unknown_seed": 1.0}, r"got 1\.0"),
    ],
)
def test_bad_arguments_are_refused(kwargs: dict[str, object], match: str) -> None:
    with pytest.raises(ValueError, match=match):
        gym.make("HVFF-SPSet01-v0", **kwargs)
    with pytest.raises(ValueError, match=match):
        gym.make(RANDOM_ENV_ID, **kwargs)
