"""The checked loader (``hvff_gym.policies.model_files``): the manifest lists every shipped
file that loaders read; a shipped zip loads without running one of its pickles (a crafted
one runs its payload under ``PPO.load``); a changed shipped file is refused with both
hashes; a model from elsewhere is refused unless accepted, and then warns once."""

from __future__ import annotations

import base64
import contextlib
import io
import json
import pickle
import shutil
import warnings
import zipfile
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from gymnasium import spaces

import hvff_gym  # noqa: F401 - registers the ids
from hvff_gym.bench import TABLE2_WORKSPACES
from hvff_gym.policies import model_files as mf
from hvff_gym.policies.sb3 import SB3Policy

ENV_ID = "HVFF-Fig3b-TouchingPair-v0"
SPECIALIST = "ppo/HVFF-SPSet08-v0"
BOX = "<class 'gymnasium.spaces.box.Box'>"


@pytest.fixture
def sb3() -> Any:
    """stable-baselines3 (the ``rl`` extra), or skip."""
    return pytest.importorskip("stable_baselines3")


def _tiny(path: Path) -> Path:
    """An untrained PPO model saved at ``path`` (a file that is not shipped)."""
    from stable_baselines3 import PPO

    path.parent.mkdir(parents=True, exist_ok=True)
    env = gym.make(ENV_ID)
    PPO(
        "MlpPolicy",
        env,
        n_steps=64,
        batch_size=32,
        seed=0,
        policy_kwargs={"net_arch": [8]},
        device="cpu",
    ).save(path)
    return path


class _Payload:
    """Unpickled, it writes its marker file: what a crafted model.zip does instead."""

    def __init__(self, marker: Path) -> None:
        self.marker = marker

    def __reduce__(self) -> tuple[Any, tuple[str]]:
        return exec, (f"open({str(self.marker)!r}, 'w').write('ran')",)


def _crafted(src: Path, dst: Path, markers: Path) -> list[str]:
    """Copy ``src`` to ``dst`` with a payload in every pickled entry of its ``data`` (each
    writes ``markers/<key>``); the keys."""
    with zipfile.ZipFile(src) as z:
        members = {name: z.read(name) for name in z.namelist()}
    data = json.loads(members["data"])
    keys = [k for k, v in data.items() if isinstance(v, dict) and ":serialized:" in v]
    for key in keys:
        payload = pickle.dumps(_Payload(markers / key))
        data[key][":serialized:"] = base64.b64encode(payload).decode()
    members["data"] = json.dumps(data).encode()
    dst.parent.mkdir(parents=True, exist_ok=True)
    with zipfile.ZipFile(dst, "w") as z:
        for name, content in members.items():
            z.writestr(name, content)
    return keys


def _flip_a_byte(path: Path) -> None:
    data = bytearray(path.read_bytes())
    data[len(data) // 2] ^= 0x01
    path.write_bytes(bytes(data))


def _shipped_copy(root: Path, folder: str = SPECIALIST) -> Path:
    """``root/<folder>/`` holding copies of the shipped model.zip and vecnormalize.json."""
    out = root / folder
    out.mkdir(parents=True)
    for name in ("model.zip", "vecnormalize.json"):
        shutil.copy(mf.SHIPPED_MODELS_DIR / folder / name, out / name)
    return out


# ------------------------------------------------------------------------------ manifest


def test_the_manifest_lists_every_shipped_file_that_loaders_read() -> None:
    root = mf.SHIPPED_MODELS_DIR
    files = {
        p.relative_to(root).as_posix(): mf.sha256_hex(p.read_bytes())
        for p in root.rglob("*")
        if p.name in mf.CHECKED_NAMES
    }
    assert mf.read_manifest() == files  # every file, matching, and no stale entry
    assert {n for n in files if n.endswith("/model.zip")} == {
        f"ppo/HVFF-{w}-v0/model.zip" for w in ("Random", *TABLE2_WORKSPACES)
    } | {"il/HVFF-Random-v0/model.zip", "il-partial-map/model.zip", "il-sensed/model.zip"}
    # A model trained with normalisation carries its statistics as data too.
    for name in files:
        if name.endswith("/vecnormalize.pkl"):
            assert name.replace(".pkl", ".json") in files
    # The committed text is write_manifest's: sorted, in sha256sum's format.
    assert mf.MANIFEST.read_text() == "".join(f"{files[n]}  {n}\n" for n in sorted(files))


def test_a_malformed_manifest_line_is_named(tmp_path: Path) -> None:
    manifest = tmp_path / "SHA256SUMS"
    manifest.write_text(f"{'0' * 64}  ppo/a/model.zip\nnot-a-hash  ppo/b/model.zip\n")
    with pytest.raises(mf.ModelFileError, match=r"SHA256SUMS:2: expected '<64 hex digits>"):
        mf.read_manifest(manifest)


# ------------------------------------------------------------------------------ shipped


def test_a_shipped_zip_loads_without_running_its_pickles(
    sb3: Any, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    tiny = _tiny(tmp_path / "tiny.zip")
    markers = tmp_path / "markers"
    markers.mkdir()
    crafted = tmp_path / "crafted" / "model.zip"
    keys = _crafted(tiny, crafted, markers)
    assert {"observation_space", "action_space", "policy_class", "clip_range"} <= set(keys)
    # SB3's own load runs every payload (the model it then builds is broken: no matter).
    with contextlib.suppress(Exception):
        sb3.PPO.load(crafted, device="cpu")
    assert sorted(p.name for p in markers.iterdir()) == sorted(keys)
    for marker in markers.iterdir():
        marker.unlink()
    # Listed in the manifest, the crafted file counts as shipped: not one pickle runs.
    manifest = tmp_path / "SHA256SUMS"
    manifest.write_text(f"{mf.sha256_hex(crafted.read_bytes())}  {SPECIALIST}/model.zip\n")
    monkeypatch.setattr(mf, "MANIFEST", manifest)
    policy = SB3Policy(str(crafted))
    assert list(markers.iterdir()) == []
    assert sorted(mf.safe_custom_objects(crafted.read_bytes(), crafted)) == sorted(keys)
    # ... and it is the model: the same weights act as the original does.
    original = sb3.PPO.load(tiny, device="cpu")
    obs, info = gym.make(ENV_ID).reset(seed=0)
    want, _ = original.predict(obs, deterministic=True)
    assert np.array_equal(policy.act(obs, info), want)


@pytest.mark.slow
def test_every_shipped_zip_loads_safely_as_ppo_load_would(sb3: Any) -> None:
    import torch

    for name in mf.read_manifest():
        if not name.endswith("model.zip"):
            continue
        path = mf.SHIPPED_MODELS_DIR / name
        safe, plain = mf.load_sb3(path), sb3.PPO.load(path, device="cpu")
        for key in ("observation_space", "action_space"):
            a, b = getattr(safe, key), getattr(plain, key)
            assert (a.shape, a.dtype) == (b.shape, b.dtype), (name, key)
            assert np.array_equal(a.low, b.low) and np.array_equal(a.high, b.high), (name, key)
        assert type(safe.policy) is type(plain.policy)
        mine, theirs = safe.policy.state_dict(), plain.policy.state_dict()
        assert mine.keys() == theirs.keys()
        assert all(torch.equal(mine[k], theirs[k]) for k in mine), name
        opt = (safe.policy.optimizer.state_dict(), plain.policy.optimizer.state_dict())
        assert opt[0]["param_groups"] == opt[1]["param_groups"]
        assert safe.clip_range(1.0) == plain.clip_range(1.0)
        assert safe.lr_schedule(0.5) == plain.lr_schedule(0.5)
        assert (safe.gamma, safe.n_steps, safe.batch_size) == (
            plain.gamma,
            plain.n_steps,
            plain.batch_size,
        )


def test_a_changed_file_in_the_shipped_folder_is_refused_even_when_accepted(
    sb3: Any, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, trusted_models: None
) -> None:
    root = tmp_path / "models"
    folder = _shipped_copy(root)
    mf.write_manifest(root)
    monkeypatch.setattr(mf, "SHIPPED_MODELS_DIR", root)
    monkeypatch.setattr(mf, "MANIFEST", root / mf.MANIFEST_FILE)
    expected = mf.read_manifest()[f"{SPECIALIST}/model.zip"]
    model = folder / "model.zip"
    _flip_a_byte(model)
    actual = mf.sha256_hex(model.read_bytes())
    with pytest.raises(mf.ModelHashError) as info:
        SB3Policy(str(model))
    message = str(info.value)
    assert message.startswith(f"{model}: sha256 {actual} does not match {expected}")
    assert f"records for {SPECIALIST}/model.zip" in message
    assert "python -m baselines.ship --hash" in message and "git checkout" in message
    # A data file is checked too (it runs no code, but it decides the actions).
    stats = folder / "vecnormalize.json"
    stats.write_text(stats.read_text().replace('"clip_obs": 10.0', '"clip_obs": 5.0'))
    with pytest.raises(mf.ModelHashError, match=r"vecnormalize\.json: sha256"):
        mf.load_normalization(stats)
    # A model put in the shipped folder without an entry is refused as well.
    extra = _tiny(root / "ppo" / "HVFF-Extra-v0" / "model.zip")
    with pytest.raises(mf.ModelHashError, match=r"has no entry for ppo/HVFF-Extra-v0/model\.zip"):
        mf.check_file(extra, runs_code=True)


# ------------------------------------------------------------------------------ elsewhere


def test_a_model_from_elsewhere_is_refused_unless_accepted_then_warns_once(
    sb3: Any, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    path = _tiny(tmp_path / "model.zip")
    digest = mf.sha256_hex(path.read_bytes())
    with pytest.raises(mf.UntrustedModelError) as info:
        SB3Policy(str(path))
    message = str(info.value)
    assert message.startswith(f"{path}: not a shipped model file: its sha256 {digest}")
    assert "Loading it runs code stored in the file" in message
    assert "hvff-bench --trust-models or HVFF_GYM_TRUST_MODELS=1" in message
    monkeypatch.setenv(mf.TRUST_MODELS_ENV, "1")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")  # once per file by our own bookkeeping, not a filter
        first, second = SB3Policy(str(path)), SB3Policy(str(path))
    ours = [w for w in caught if str(path) in str(w.message)]
    assert len(ours) == 1 and ours[0].category is UserWarning
    assert f"not shipped (sha256 {digest})" in str(ours[0].message)
    assert first.model is second.model
    obs, info2 = gym.make(ENV_ID).reset(seed=0)
    assert first.act(obs, info2).shape == (2,)


def test_an_accepted_pickle_beside_a_model_is_used_and_one_not_accepted_is_refused(
    sb3: Any, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    venv = VecNormalize(DummyVecEnv([lambda: gym.make(ENV_ID)]))
    venv.obs_rms.mean = np.linspace(0.0, 0.5, venv.observation_space.shape[0])
    stats = tmp_path / "vecnormalize.pkl"
    venv.save(str(stats))
    with pytest.raises(mf.UntrustedModelError, match=r"vecnormalize\.pkl: not a shipped .*pickle"):
        mf.load_normalization(stats)
    monkeypatch.setenv(mf.TRUST_MODELS_ENV, "1")
    with pytest.warns(UserWarning, match="vecnormalize.pkl: loading a model file that is not"):
        loaded = mf.load_normalization(stats)
    assert np.array_equal(loaded.obs_rms.mean, venv.obs_rms.mean)


def test_the_trust_variable_takes_one_or_zero(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    model = tmp_path / "model.zip"
    model.write_bytes(b"not even a zip")
    monkeypatch.setenv(mf.TRUST_MODELS_ENV, "maybe")
    with pytest.raises(mf.ModelFileError, match="HVFF_GYM_TRUST_MODELS='maybe': expected 1"):
        mf.check_file(model, runs_code=True)
    monkeypatch.setenv(mf.TRUST_MODELS_ENV, "0")
    with pytest.raises(mf.UntrustedModelError):
        mf.check_file(model, runs_code=True)
    # A data file runs no code: it needs no acceptance.
    assert not mf.check_file(model, runs_code=False).shipped


# ------------------------------------------------------------------------------ safe loader


def _zip(data: dict[str, Any]) -> bytes:
    out = io.BytesIO()
    with zipfile.ZipFile(out, "w") as z:
        z.writestr("data", json.dumps(data))
    return out.getvalue()


def _box_entry(low: str = "[0. 0.]", high: str = "[1. 1.]") -> dict[str, Any]:
    # ":serialized:" is not even base64 here: the safe loader never decodes it.
    return {
        ":type:": BOX,
        ":serialized:": "?",
        "dtype": "float32",
        "_shape": [2],
        "low": low,
        "high": high,
    }


def test_the_safe_loader_rebuilds_spaces_and_constants_from_the_plain_json() -> None:
    objects = mf.safe_custom_objects(
        _zip(
            {
                "observation_space": _box_entry("[-1.  0.]", "[inf 1.]"),
                "clip_range": {":serialized:": "?", "value_schedule": "ConstantSchedule(val=0.2)"},
                "_last_obs": {":type:": "<class 'numpy.ndarray'>", ":serialized:": "?"},
                "gamma": 0.99,
            }
        ),
        "m.zip",
    )
    assert sorted(objects) == ["_last_obs", "clip_range", "observation_space"]  # not gamma
    box = objects["observation_space"]
    low, high = np.array([-1.0, 0.0], np.float32), np.array([np.inf, 1.0], np.float32)
    assert box == spaces.Box(low, high, dtype=np.float32)
    assert box.dtype == np.float32 and np.array_equal(box.high, np.array([np.inf, 1.0]))
    assert objects["clip_range"] == 0.2 and objects["_last_obs"] is None


@pytest.mark.parametrize(
    ("key", "entry", "error"),
    [
        ("my_thing", {":type:": "<class 'x.Y'>", ":serialized:": "?"}, "with no safe replacement"),
        (
            "action_space",
            {**_box_entry(), ":type:": "<class 'gymnasium.spaces.dict.Dict'>"},
            "not a Box",
        ),
        ("action_space", _box_entry(low="[0.12345679 0.        ]"), "may not be exact"),
        ("action_space", _box_entry(low="[0. ... 0.]"), "not a printed array"),
        ("action_space", {**_box_entry(), "_shape": [3]}, "do not hold 3 values"),
        (
            "policy_class",
            {
                ":serialized:": "?",
                "__module__": "evil",
                "__init__": "<function Evil.__init__ at 0x1>",
            },
            "accepts stable_baselines3.common.policies.ActorCriticPolicy only",
        ),
        (
            "clip_range",
            {":serialized:": "?", "value_schedule": "<function f at 0x1>"},
            "not a constant schedule",
        ),
    ],
)
def test_the_safe_loader_refuses_what_it_cannot_rebuild(
    key: str, entry: dict[str, Any], error: str
) -> None:
    with pytest.raises(mf.ModelFileError, match=rf"^m\.zip: data\['{key}'\].*{error}"):
        mf.safe_custom_objects(_zip({key: entry}), "m.zip")
