"""Every registered id: check_env (Gymnasium and SB3), determinism, pickling, rendering."""

from __future__ import annotations

import pickle
import subprocess
import sys
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import hvff_gym
from hvff_gym.envs import BARN_ENV_ID, CUSTOM_ENV_ID, RANDOM_ENV_ID, env_id

IDS = sorted(i for i in gym.registry if i.startswith("HVFF-"))

# HVFF-Custom-v0 requires workspace=; it gets a shipped one that the sweep also runs alone.
REQUIRED_KWARGS: dict[str, dict[str, object]] = {CUSTOM_ENV_ID: {"workspace": "Fig2-UTrap"}}


def make(ident: str, **kwargs: object) -> gym.Env:
    """``gym.make`` with the arguments an id requires."""
    return gym.make(ident, **{**REQUIRED_KWARGS.get(ident, {}), **kwargs})


# Warnings gymnasium's checker may raise that do not indicate a defect here.
ALLOWED_WARNINGS: tuple[str, ...] = (
    # check_env calls render() on an env made without a render_mode; ours warns, as
    # Gymnasium's own envs do.
    "render() called without a render_mode",
)


def test_every_shipped_workspace_custom_and_random_are_registered() -> None:
    names = hvff_gym.shipped_workspace_names() + hvff_gym.moving_workspace_names()
    expected = {env_id(n) for n in names} | {
        CUSTOM_ENV_ID,
        RANDOM_ENV_ID,
        BARN_ENV_ID,
    }
    assert set(IDS) == expected
    assert len(hvff_gym.shipped_workspace_names()) == 10
    moving = ["Corridor-People", "Door-Periodic", "UTrap-MovingBar"]
    assert hvff_gym.moving_workspace_names() == moving


@pytest.mark.parametrize("ident", IDS)
def test_gymnasium_check_env(ident: str, monkeypatch: pytest.MonkeyPatch) -> None:
    # check_env also builds the env with render_mode="human", which opens a pygame window:
    # give SDL its off-screen driver so that no display is needed.
    monkeypatch.setenv("SDL_VIDEODRIVER", "dummy")
    env = make(ident)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped, skip_render_check=False)
    unexpected = [
        str(w.message) for w in caught if not any(a in str(w.message) for a in ALLOWED_WARNINGS)
    ]
    assert unexpected == []
    env.close()


@pytest.mark.parametrize("ident", IDS)
def test_sb3_check_env(ident: str) -> None:
    sb3_env_checker = pytest.importorskip("stable_baselines3.common.env_checker")
    env = make(ident)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        sb3_env_checker.check_env(env.unwrapped, warn=True)
    assert [str(w.message) for w in caught] == []


def _rollout(ident: str, seed: int, steps: int) -> list[tuple]:
    env = make(ident)
    obs, info = env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    out: list[tuple] = [(obs.tobytes(), repr(sorted(info.items())))]
    for _ in range(steps):
        action = rng.uniform(-1.0, 1.0, size=2).astype(np.float32)
        obs, reward, terminated, truncated, info = env.step(action)
        out.append((obs.tobytes(), reward, terminated, truncated, repr(sorted(info.items()))))
        if terminated or truncated:
            obs, info = env.reset()
            out.append((obs.tobytes(), repr(sorted(info.items()))))
    return out


@pytest.mark.parametrize("ident", IDS)
def test_same_seed_same_actions_bitwise_identical(ident: str) -> None:
    a = _rollout(ident, seed=11, steps=150)
    assert a == _rollout(ident, seed=11, steps=150)
    assert a != _rollout(ident, seed=12, steps=150)


@pytest.mark.parametrize("ident", IDS)
def test_noisy_sensor_is_deterministic_per_seed(ident: str) -> None:
    def run(seed: int) -> bytes:
        env = make(ident, sensor={"noise_std_m": 0.05, "dropout_prob": 0.1})
        obs, _ = env.reset(seed=seed)
        chunks = [obs.tobytes()]
        for _ in range(20):
            chunks.append(env.step(np.array([0.3, 0.2], dtype=np.float32))[0].tobytes())
        return b"".join(chunks)

    assert run(5) == run(5)
    assert run(5) != run(6)


@pytest.mark.parametrize("ident", IDS)
def test_pickle_round_trip(ident: str) -> None:
    env = make(ident, render_mode="rgb_array")
    env.reset(seed=2)
    env.render()  # a live pygame surface must not break pickling
    for _ in range(10):
        env.step(np.array([0.6, 0.4], dtype=np.float32))
    clone = pickle.loads(pickle.dumps(env))
    action = np.array([0.5, 0.5], dtype=np.float32)
    for _ in range(10):
        a = env.step(action)
        b = clone.step(action)
        np.testing.assert_array_equal(a[0], b[0])
        assert a[1:4] == b[1:4]
    assert clone.render().shape == env.render().shape
    env.close()
    env.close()  # twice is safe
    clone.close()


@pytest.mark.parametrize("ident", IDS)
def test_rgb_array_frame_headless(ident: str) -> None:
    env = make(ident, render_mode="rgb_array")
    env.reset(seed=0)
    env.step(np.array([0.5, 0.5], dtype=np.float32))
    frame = env.render()
    assert isinstance(frame, np.ndarray) and frame.dtype == np.uint8
    assert frame.ndim == 3 and frame.shape[2] == 3 and max(frame.shape[:2]) == 512
    colours = np.unique(frame.reshape(-1, 3), axis=0)
    assert len(colours) >= 6  # background, walls, obstacles, goal, robot, rays at least
    env.close()


def test_overlay_hook_changes_the_frame() -> None:
    env = gym.make("HVFF-SPSet08-v0", render_mode="rgb_array")
    env.reset(seed=0)
    plain = env.render()
    env.unwrapped.add_overlay(lambda canvas: canvas.circle((8.0, 8.0), 1.0, (255, 0, 255)))
    drawn = env.render()
    assert (plain != drawn).any()
    assert tuple(drawn[256, 256]) == (255, 0, 255)


def _run_python(code: str) -> str:
    result = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        check=True,
        env={"PATH": "/usr/bin:/bin"},
    )
    return result.stdout.strip()


def test_import_pulls_in_neither_pygame_nor_torch_nor_the_physics() -> None:
    # pymunk and numba come with the first World (hvff_gym.sim.scene, which
    # Workspace.sim_scene imports, holds plain dataclasses).
    out = _run_python(
        "import sys, hvff_gym; print(sorted(m for m in ('pygame', 'torch', "
        "'stable_baselines3', 'pymunk', 'numba') if m in sys.modules))"
    )
    assert out == "[]"


def test_module_prefixed_id_works_without_importing_first() -> None:
    out = _run_python(
        "import gymnasium as gym; env = gym.make('hvff_gym:HVFF-SPSet08-v0'); "
        "print(env.unwrapped.workspace.name, env.spec.max_episode_steps)"
    )
    assert out.split()[0] == "SPSet08"


def test_registering_twice_is_harmless() -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        ids = hvff_gym.envs.register_envs()
    assert set(ids) == set(IDS)


def test_custom_takes_a_name_a_path_or_a_workspace(tmp_path) -> None:  # type: ignore[no-untyped-def]
    ws = hvff_gym.load_workspace("SPSet01")
    path = tmp_path / "room.json"
    path.write_text(ws.to_json())
    for arg in ("SPSet01", str(path), path, ws):
        env = gym.make(CUSTOM_ENV_ID, workspace=arg)
        assert env.unwrapped.workspace == ws
        obs, _ = env.reset(seed=0)
        assert env.observation_space.contains(obs)
    with pytest.raises(hvff_gym.WorkspaceError, match="unknown workspace name"):
        gym.make(CUSTOM_ENV_ID, workspace="SPSet03")


@pytest.mark.slow  # the first call compiles the batched env's kernels (numba, cached after)
@pytest.mark.parametrize("ident", IDS)
def test_make_vec_vector_entry_point(ident: str) -> None:
    # The batched env for every id, moving obstacles included (equivalence with single
    # envs: test_vector_equivalence).
    kwargs = REQUIRED_KWARGS.get(ident, {})
    envs = gym.make_vec(ident, num_envs=2, vectorization_mode="vector_entry_point", **kwargs)
    single = make(ident)
    assert isinstance(envs, gym.vector.VectorEnv) and envs.num_envs == 2
    assert envs.single_observation_space == single.observation_space
    assert envs.metadata["autoreset_mode"] == gym.vector.AutoresetMode.NEXT_STEP
    assert envs.spec is not None and envs.spec.id == ident
    assert envs.max_episode_steps == single.unwrapped.max_episode_steps  # type: ignore[attr-defined]
    obs, info = envs.reset(seed=0)
    assert obs in envs.observation_space and info["_pose"].all()
    obs, reward, terminated, truncated, info = envs.step(envs.action_space.sample())
    assert obs in envs.observation_space and reward.shape == (2,) and reward.dtype == np.float64
    assert terminated.dtype == truncated.dtype == np.bool_
    envs.close()
