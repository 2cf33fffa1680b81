"""``gymnasium.wrappers.RecordVideo`` on an HVFF env, with the ``video`` extra (moviepy).

The mp4 is written by moviepy through the ffmpeg binary inside imageio-ffmpeg's wheel:
nothing is downloaded at run time.
"""

from __future__ import annotations

import importlib.metadata
import os
from pathlib import Path

import gymnasium as gym
import pytest

import hvff_gym  # noqa: F401 - registers the ids
from hvff_gym.policies import HVFFPolicy
from hvff_gym.policies.rollout import rollout


def test_the_video_extra_brings_moviepy_and_ffmpeg() -> None:
    requires = importlib.metadata.requires("hvff-gym") or []
    video = [r.split(";")[0].strip() for r in requires if 'extra == "video"' in r]
    assert any(r.startswith("moviepy") for r in video), requires
    assert any(r.startswith("imageio-ffmpeg") for r in video), requires


def test_record_video_writes_an_mp4_of_an_hvff_episode(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    pytest.importorskip("moviepy", reason="needs the video extra: pip install -e '.[video]'")
    import imageio_ffmpeg
    from gymnasium.wrappers import RecordVideo

    monkeypatch.delenv("IMAGEIO_FFMPEG_EXE", raising=False)  # the wheel's own binary
    exe = Path(imageio_ffmpeg.get_ffmpeg_exe())
    assert exe.is_file() and Path(imageio_ffmpeg.__file__).parent in exe.parents
    steps = 30
    env = RecordVideo(
        gym.make("HVFF-SPSet01-v0", render_mode="rgb_array", max_episode_steps=steps),
        str(tmp_path / "videos"),
        episode_trigger=lambda episode: True,
        name_prefix="hvff",
    )
    run = rollout(env, HVFFPolicy.from_env(env), seed=0)
    env.close()
    assert run.steps == steps and run.truncated
    videos = sorted((tmp_path / "videos").glob("*.mp4"))
    assert [v.name for v in videos] == ["hvff-episode-0.mp4"]
    assert os.path.getsize(videos[0]) > 5_000
    # The reset frame and one per step, 512 x 512, at the env's 10 frames/s.
    frames, seconds = imageio_ffmpeg.count_frames_and_secs(str(videos[0]))
    assert frames == steps + 1 and seconds == pytest.approx((steps + 1) / 10, abs=0.11)
    reader = imageio_ffmpeg.read_frames(str(videos[0]))
    meta = next(reader)
    reader.close()
    assert tuple(meta["size"]) == (512, 512)
