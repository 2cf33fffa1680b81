"""Learned policies (``hvff_gym.policies.learned``) and ``il-general`` in ``hvff-bench``:
the fast actor is ``model.predict`` bitwise, the shipped student is registered with clear
errors and identified in ``summary.json``, and importing the package loads no torch."""

from __future__ import annotations

import csv
import hashlib
import re
import shutil
import subprocess
import sys
import types
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import hvff_gym  # noqa: F401 - registers the ids
from hvff_gym.bench import TIMING_KEYS, registry
from hvff_gym.bench.cli import default_policies, main
from hvff_gym.envs import env_id
from hvff_gym.policies.base import Track
from hvff_gym.policies.learned import (
    DeterministicActor,
    ObservationNormalizer,
    SB3Policy,
    StudentObservation,
    StudentPolicy,
    deterministic_action,
)

REPO = Path(__file__).resolve().parents[2]


def test_importing_the_package_and_the_registry_imports_no_torch() -> None:
    code = (
        "import sys, hvff_gym, hvff_gym.policies.learned, hvff_gym.bench.registry, "
        "hvff_gym.bench.cli; "
        "print(sorted(m for m in ('torch', 'stable_baselines3') if m in sys.modules))"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=REPO
    )
    assert out.stdout.strip() == "[]"


# ------------------------------------------------------------------------------ the actor


@pytest.fixture
def sb3() -> Any:
    """stable-baselines3 (the ``rl`` extra), or skip."""
    return pytest.importorskip("stable_baselines3")


def _reference(policy: Any, env: gym.Env) -> Any:
    """The action ``policy`` took before the fast path: SB3's own normalisation and
    ``model.predict``, on an observation built independently of ``policy``'s."""
    if isinstance(policy, StudentPolicy):
        observe = StudentObservation.from_dict(policy.observe.to_dict())

        def student(obs: np.ndarray, info: dict, first: bool) -> np.ndarray:
            x = observe.reset(env, obs, info) if first else observe(obs, info)
            return policy.model.predict(x, deterministic=True)[0]

        return student

    def ppo(obs: np.ndarray, info: dict, first: bool) -> np.ndarray:
        if policy.normalizer is not None:
            obs = policy.normalizer.normalize_obs(obs)
        return policy.model.predict(obs, deterministic=True)[0]

    return ppo


def _episode_matches_predict(
    policy_name: str, workspace: str, seed: int = 0, max_steps: int | None = None
) -> tuple[int, bool]:
    """Drive one whole episode (or its first ``max_steps``) with ``policy_name``'s fast
    actions, checking each against ``model.predict`` bitwise; (steps, success)."""
    env = gym.make(env_id(workspace))
    policy: Any = registry.make_policy(policy_name, env)
    assert policy.actor.fast
    reference = _reference(policy, env)
    obs, info = env.reset(seed=seed)
    policy.reset(obs, info)
    first, steps, done = True, 0, False
    while not done:
        action = policy.act(obs, info)
        want = reference(obs, info, first)
        assert action.dtype == np.float32 and want.dtype == np.float32
        assert np.array_equal(action, want), (policy_name, workspace, steps, action, want)
        first = False
        obs, _, terminated, truncated, info = env.step(action)
        steps += 1
        done = terminated or truncated or steps == max_steps
    return steps, bool(info["is_success"])


@pytest.mark.slow
def test_il_general_acts_as_predict_bitwise(sb3: Any) -> None:
    if not registry.shipped_il_available():
        pytest.skip("the shipped il-general model is not here")
    assert _episode_matches_predict("il-general", "SPSet05", max_steps=40) == (40, False)


@pytest.mark.slow
@pytest.mark.parametrize("policy", registry.SHIPPED_LEARNED)
def test_shipped_models_act_as_predict_bitwise_over_whole_table2_episodes(
    sb3: Any, policy: str
) -> None:
    if not (registry.shipped_ppo_available() and registry.shipped_il_available()):
        pytest.skip("the shipped models are not here")
    from hvff_gym.bench import TABLE2_WORKSPACES

    # ppo-general times out on every Table 2 workspace (its episodes are the longest):
    # two of them; the others' episodes end at the goal, all seven.
    workspaces = ("SPSet01", "SPSet05") if policy == "ppo-general" else TABLE2_WORKSPACES
    steps = [_episode_matches_predict(policy, w)[0] for w in workspaces]
    assert min(steps) > 100  # whole episodes: none ends at once


@pytest.mark.slow
@pytest.mark.parametrize(
    ("policy", "workspace"),
    [*(("ppo", w) for w in ("SPSet01", "SPSet02", "SPSet04", "SPSet05", "SPSet06", "SPSet07",
                            "SPSet08")), ("ppo-general", "SPSet05"), ("il-general", "SPSet05")],
)  # fmt: skip
def test_shipped_policies_act_as_before_the_checked_loader_bitwise(
    sb3: Any, policy: str, workspace: str
) -> None:
    """Before ``model_files``, a shipped policy was SB3's ``PPO.load`` (which unpickles the
    zip's entries) and the unpickled ``vecnormalize.pkl``; now it is the safe load and
    ``vecnormalize.json``. These files are the manifest's, so unpickling them here is safe."""
    import pickle

    if not (registry.shipped_ppo_available() and registry.shipped_il_available()):
        pytest.skip("the shipped models are not here")
    env = gym.make(env_id(workspace))
    new: Any = registry.make_policy(policy, env)
    files = registry.model_files(policy, workspace)
    assert files is not None
    path, stats = files
    old_model = sb3.PPO.load(path, device="cpu")
    old_normalizer = None
    if stats is not None:
        assert stats.name == "vecnormalize.json"
        with stats.with_name("vecnormalize.pkl").open("rb") as f:
            old_normalizer = pickle.load(f)
    observe = StudentObservation.beside(path) if policy == "il-general" else None
    obs, info = env.reset(seed=0)
    new.reset(obs, info)
    x = observe.reset(env, obs, info) if observe is not None else obs
    for step in range(80):
        if old_normalizer is not None:
            x = old_normalizer.normalize_obs(x)
        want = old_model.predict(x, deterministic=True)[0]
        action = new.act(obs, info)
        assert np.array_equal(action, want), (policy, workspace, step)
        obs, _, terminated, truncated, info = env.step(action)
        if terminated or truncated:
            break
        x = observe(obs, info) if observe is not None else obs
    assert step > 20


def _tiny(env: gym.Env, **kwargs: Any) -> Any:
    """An untrained PPO model (its initial network is all the actor tests need)."""
    from stable_baselines3 import PPO

    return PPO("MlpPolicy", env, seed=0, device="cpu", n_steps=64, batch_size=32, **kwargs)


def test_actor_is_exact_for_other_mlps_and_clips_like_predict(sb3: Any) -> None:
    import torch

    env = gym.make("HVFF-Fig3b-TouchingPair-v0")
    model = _tiny(
        env,
        policy_kwargs={"net_arch": {"pi": [16, 8], "vf": [4]}, "activation_fn": torch.nn.ReLU},
    )
    with torch.no_grad():
        model.policy.action_net.weight.mul_(100.0)  # many means outside [-1, 1]: clipped
    actor = DeterministicActor(model)
    assert actor.fast
    rng = np.random.default_rng(0)
    observations = rng.normal(0.0, 2.0, (300, env.observation_space.shape[0]))
    clipped = []
    for obs in observations:  # float64 in: rounded to float32 as predict rounds it
        want = model.predict(obs, deterministic=True)[0]
        got = actor(obs)
        assert np.array_equal(got, want) and got.dtype == np.float32
        clipped.append(bool(np.any(np.abs(actor.forward(obs).numpy()) > 1.0)))
    assert 30 < sum(clipped) < 270  # both regimes are compared
    # In-place training (as an optimiser does it) is seen by the cached actor too.
    obs = observations[0].astype(np.float32)
    before = deterministic_action(model, obs)
    with torch.no_grad():
        model.policy.action_net.weight.mul_(0.01)
    after = deterministic_action(model, obs)
    assert not np.array_equal(before, after)
    assert np.array_equal(after, model.predict(obs, deterministic=True)[0])
    with pytest.raises(ValueError, match="expected an observation of 29 values"):
        actor(np.zeros(28, dtype=np.float32))


def test_actor_falls_back_to_predict_where_it_cannot_be_exact(sb3: Any) -> None:
    env = gym.make("HVFF-Fig3b-TouchingPair-v0")
    model = _tiny(env, use_sde=True, policy_kwargs={"net_arch": [8]})
    actor = DeterministicActor(model)
    assert not actor.fast
    obs, _ = env.reset(seed=0)
    assert np.array_equal(actor(obs), model.predict(obs, deterministic=True)[0])


def test_normalizer_equals_vecnormalize_bitwise(sb3: Any) -> None:
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    venv = VecNormalize(DummyVecEnv([lambda: gym.make("HVFF-Fig3b-TouchingPair-v0")]))
    rng = np.random.default_rng(1)
    dim = venv.observation_space.shape[0]
    venv.obs_rms.mean = rng.normal(0.0, 1.0, dim)
    venv.obs_rms.var = rng.uniform(1e-4, 3.0, dim)
    normalize = ObservationNormalizer(venv)
    assert venv.training is False
    for obs in rng.normal(0.0, 5.0, (200, dim)).astype(np.float32):
        want = venv.normalize_obs(obs)
        got = normalize(obs)
        assert got.dtype == np.float32 and np.array_equal(got, want)
    assert np.any(np.abs(normalize(np.full(dim, 1e3, dtype=np.float32))) == venv.clip_obs)


def test_sb3_policy_caches_the_model_per_file(
    sb3: Any, tmp_path: Path, trusted_models: None
) -> None:
    env = gym.make("HVFF-Fig3b-TouchingPair-v0")
    path = tmp_path / "model.zip"
    _tiny(env, policy_kwargs={"net_arch": [8]}).save(path)
    first, second = SB3Policy(str(path)), SB3Policy(str(path))
    assert first.model is second.model and first.normalizer is None
    _tiny(env, policy_kwargs={"net_arch": [4]}).save(path)  # rewritten: loaded anew
    assert SB3Policy(str(path)).model is not first.model


# ------------------------------------------------------------------------------ registry


def test_il_general_is_a_default_policy_with_clear_errors(
    sb3: Any, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    if not registry.shipped_il_available():
        pytest.skip("the shipped il-general model is not here")
    registry.validate_policy("il-general")
    learned = [n for n in registry.IL_STUDENTS if registry.shipped_il_available(n)]
    if registry.shipped_il_sensors_available():
        learned.append(registry.IL_SENSORS)
    assert learned == ["il-general", "il-partial-map", "il-sensed", "il-sensors"]  # all shipped
    assert default_policies()[-len(learned) :] == learned
    monkeypatch.setattr(registry, "rl_available", lambda: False)
    with pytest.raises(registry.BenchInputError, match="'il-general' needs stable-baselines3"):
        registry.validate_policy("il-general")
    monkeypatch.undo()
    monkeypatch.setenv(registry.MODELS_DIR_ENV, str(tmp_path))
    assert "il-general" not in default_policies()
    with pytest.raises(registry.BenchInputError, match=r"no model at .*il/HVFF-Random-v0"):
        registry.validate_policy("il-general")
    folder = tmp_path / "il" / "HVFF-Random-v0"
    folder.mkdir(parents=True)
    shutil.copy(REPO / "baselines/models/il/HVFF-Random-v0/model.zip", folder)
    with pytest.raises(registry.BenchInputError, match=r"no observation\.json beside"):
        registry.validate_policy("il-general")
    with pytest.raises(registry.BenchInputError, match="il-general"):
        registry.validate_policy("il-generl")  # the did-you-mean lists it


def test_il_partial_map_is_registered_from_its_own_folder_in_the_known_map_track(
    sb3: Any, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    assert registry.policy_track("il-partial-map") == Track("known-map", "global")
    folder = REPO / "baselines/models/il-partial-map"
    assert registry.shipped_model_path("il-partial-map") == folder / "model.zip"
    if registry.shipped_il_available("il-partial-map"):
        registry.validate_policy("il-partial-map")
        assert "il-partial-map" in default_policies()  # issue 24: in the default run
    monkeypatch.setenv(registry.MODELS_DIR_ENV, str(tmp_path))
    with pytest.raises(registry.BenchInputError, match=r"no model at .*il-partial-map"):
        registry.validate_policy("il-partial-map")


def test_summary_records_the_model_and_its_observation_layout(sb3: Any) -> None:
    from hvff_gym.bench.report import models_config

    if not registry.shipped_il_available():
        pytest.skip("the shipped il-general model is not here")
    models = models_config(["hvff", "il-general"], ["SPSet01", "SPSet05"])
    assert list(models) == ["il-general"] and list(models["il-general"]) == ["SPSet01", "SPSet05"]
    record = models["il-general"]["SPSet05"]
    folder = REPO / "baselines/models/il/HVFF-Random-v0"
    for key, name in ((None, "model.zip"), ("observation", "observation.json")):
        entry = record if key is None else record[key]
        assert entry["path"] == f"baselines/models/il/HVFF-Random-v0/{name}"
        assert entry["sha256"] == hashlib.sha256((folder / name).read_bytes()).hexdigest()
    assert record["vecnormalize"] is None


@pytest.mark.slow
def test_il_general_gives_the_plugins_episodes(sb3: Any, tmp_path: Path) -> None:
    if not registry.shipped_il_available():
        pytest.skip("the shipped il-general model is not here")
    plugin = "baselines.imitation.student:ILStudent"
    out = tmp_path / "out"
    args = ["--workspaces", "SPSet05", "--policies", f"il-general,{plugin}", "--trials", "2"]
    assert main([*args, "--jobs", "1", "--out", str(out)]) == 0
    with (out / "episodes.csv").open() as f:
        rows = [{k: v for k, v in r.items() if k not in TIMING_KEYS} for r in csv.DictReader(f)]
    by_policy: dict[str, list[dict[str, str]]] = {}
    for row in rows:
        by_policy.setdefault(row.pop("policy"), []).append(row)
    assert by_policy["il-general"] == by_policy[plugin] and len(by_policy[plugin]) == 2
    assert [r["outcome"] for r in by_policy[plugin]] == ["success", "success"]


def test_a_model_of_another_observation_shape_is_refused_by_name() -> None:
    env = gym.make("HVFF-SPSet08-v0")
    model = types.SimpleNamespace(observation_space=gym.spaces.Box(0.0, 1.0, (3,)))
    with pytest.raises(ValueError, match=r"StudentPolicy: .*shape \(3,\).*gives \(29,\)"):
        StudentPolicy(model, StudentObservation(), env)


def test_il_sensed_is_registered_in_the_sensors_track_and_refuses_a_map_layout(
    sb3: Any, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from hvff_gym.envs.observations import KnownMapObservationConfig
    from hvff_gym.policies.learned import SensedStudentPolicy, StudentObservation

    assert registry.policy_track("il-sensed") == Track("sensors", "global")
    assert registry.policy_class("il-sensed") is SensedStudentPolicy
    folder = REPO / "baselines/models/il-sensed"
    assert registry.shipped_model_path("il-sensed") == folder / "model.zip"
    if registry.shipped_il_available("il-sensed"):
        registry.validate_policy("il-sensed")
        layout = StudentObservation.beside(folder / "model.zip").known_map
        assert layout is not None and layout.map_source == "sensed"
    # A layout that reads the a-priori map is not a sensors-track student.
    env = gym.make("HVFF-SPSet01-v0")
    for source in ("known", "known+sensed"):
        observe = StudentObservation(KnownMapObservationConfig(map_source=source))
        with pytest.raises(ValueError, match=re.escape(f"map_source is '{source}'")):
            SensedStudentPolicy(object(), observe, env)
    monkeypatch.setenv(registry.MODELS_DIR_ENV, str(tmp_path))
    with pytest.raises(registry.BenchInputError, match=r"no model at .*il-sensed"):
        registry.validate_policy("il-sensed")
