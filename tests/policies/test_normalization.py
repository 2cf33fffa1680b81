"""``vecnormalize.json`` (``hvff_gym.policies.normalization``): the shipped statistics are the
pickles' exactly and normalise bitwise as ``VecNormalize`` does; invalid files are named."""

from __future__ import annotations

import json
import pickle
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from hvff_gym.policies.model_files import SHIPPED_MODELS_DIR, load_normalization
from hvff_gym.policies.normalization import NORMALIZATION_FILE, NormalizationStats
from hvff_gym.policies.sb3 import ObservationNormalizer

NORMALIZED = sorted(p.parent for p in SHIPPED_MODELS_DIR.glob("*/*/vecnormalize.pkl"))


def test_every_shipped_pickle_has_its_statistics_as_data() -> None:
    assert len(NORMALIZED) == 8  # the seven specialists and the PPO generalist
    assert all((folder / NORMALIZATION_FILE).is_file() for folder in NORMALIZED)


@pytest.mark.parametrize("folder", NORMALIZED, ids=lambda p: p.name)
def test_shipped_statistics_normalise_as_the_pickle_bitwise(folder: Path) -> None:
    pytest.importorskip("stable_baselines3")
    # The shipped pickle (its sha256 is in the manifest), read as the loaders used to.
    with (folder / "vecnormalize.pkl").open("rb") as f:
        vecnormalize: Any = pickle.load(f)
    stats = load_normalization(folder / NORMALIZATION_FILE)
    assert isinstance(stats, NormalizationStats) and stats.training is False
    for key in ("mean", "var"):
        assert np.array_equal(getattr(stats.obs_rms, key), getattr(vecnormalize.obs_rms, key))
        assert np.array_equal(getattr(stats.ret_rms, key), getattr(vecnormalize.ret_rms, key))
    assert stats.obs_rms.count == vecnormalize.obs_rms.count
    for key in ("norm_obs", "norm_reward", "clip_obs", "clip_reward", "gamma", "epsilon"):
        assert getattr(stats, key) == getattr(vecnormalize, key), key
    fast = ObservationNormalizer(stats)
    rng = np.random.default_rng(0)
    dim = stats.obs_rms.mean.shape[0]
    for obs in rng.uniform(-1.5, 1.5, (300, dim)).astype(np.float32):
        want = vecnormalize.normalize_obs(obs)
        assert np.array_equal(stats.normalize_obs(obs), want)
        assert np.array_equal(fast(obs), want)


def test_the_file_round_trips_exactly(tmp_path: Path) -> None:
    stats = load_normalization(NORMALIZED[0] / NORMALIZATION_FILE)
    again = NormalizationStats.from_dict(
        json.loads(stats.save(tmp_path / NORMALIZATION_FILE).read_text()), "x"
    )
    assert np.array_equal(again.obs_rms.mean, stats.obs_rms.mean)
    assert np.array_equal(again.obs_rms.var, stats.obs_rms.var)
    assert again.to_dict() == stats.to_dict()
    off = NormalizationStats.from_dict({**stats.to_dict(), "norm_obs": False}, "x")
    obs = np.arange(29, dtype=np.float32)
    assert np.array_equal(off.normalize_obs(obs), obs)


@pytest.mark.parametrize(
    ("change", "error"),
    [
        ({"format": "other/1"}, r"format: expected 'hvff-vecnormalize/1', got 'other/1'"),
        ({"clip_obs": "10"}, r"clip_obs: expected a finite number, got '10'"),
        ({"clip_obs": 0.0}, r"clip_obs must be > 0"),
        ({"norm_obs": 1}, r"norm_obs: expected true or false, got 1"),
        ({"obs_rms": {"mean": [0.0], "var": [1.0, 2.0], "count": 1.0}}, r"obs_rms: mean has shape"),
        ({"obs_rms": {"mean": [0.0], "var": [-1.0], "count": 1.0}}, r"obs_rms\.var: a variance"),
        ({"ret_rms": {"mean": 0.0}}, r"ret_rms: expected \{'mean', 'var', 'count'\}"),
    ],
)
def test_an_invalid_file_is_named_with_its_field(change: dict[str, Any], error: str) -> None:
    doc = load_normalization(NORMALIZED[0] / NORMALIZATION_FILE).to_dict()
    with pytest.raises(ValueError, match=rf"^stats\.json: {error}"):
        NormalizationStats.from_dict({**doc, **change}, "stats.json")
