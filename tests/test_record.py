"""mozzie_eval.benchmark.record: short headless recordings of one task of each family, the GIF CLI,
bad
input."""

from __future__ import annotations

import math
import os

import numpy as np
import pytest

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
pytest.importorskip("pygame")
Image = pytest.importorskip("PIL.Image")

from mozzie_envs.tasks import get_task  # noqa: E402
from mozzie_eval.benchmark import record as rec  # noqa: E402

SIZE = 96


@pytest.mark.parametrize("task, policy, team", [
    ("pursuit-intercept", "BioInspired", None),
    ("guardians-gamma0.9", "VelocityAlignment", None),
    ("guardians-vs-intruders", "VelocityAlignment", "guardians"),
])
def test_record_short_cut_of_each_family(task, policy, team):
    result = rec.play(task, policy, team=team, max_seconds=1.0, size=SIZE)
    frames = result["frames"]
    assert len(frames) > 1
    for frame in frames:
        assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape == (SIZE, SIZE, 3)
    assert any(not np.array_equal(frames[0], f) for f in frames[1:])
    dt = get_task(task).config.dt
    every = rec.default_every(dt, 30)
    assert result["every"] == every
    assert result["steps"] == math.ceil(1.0 / dt - 1e-9) and not result["ended"]
    # the start, every `every` steps, and the cut
    assert len(frames) == 1 + math.ceil(result["steps"] / every)


def test_cli_writes_a_gif_pillow_reads_back(tmp_path):
    args = dict(max_seconds=0.5, size=64)
    frames = rec.record("pursuit-intercept", "BioInspired", **args)
    path = rec.main(["--task", "pursuit-intercept", "--policy", "BioInspired",
                     "--max-seconds", "0.5", "--size", "64", "--out", str(tmp_path)])
    assert path == tmp_path / "record" / "pursuit-intercept-v1" / \
        "pursuer__BioInspired_seed1000000.gif"
    assert not [p for p in path.parent.iterdir() if p.name.startswith(".")]  # no temp files
    images, durations = rec.gif_frames(frames, 30)
    with Image.open(path) as gif:
        assert gif.format == "GIF" and gif.size == (64, 64)
        assert gif.n_frames == len(images) > 1
        back = []
        for k in range(gif.n_frames):
            gif.seek(k)
            back.append(np.asarray(gif.convert("RGB")))
    # one shared palette: the last frame comes back close to what was rendered
    assert np.abs(back[-1].astype(int) - frames[-1].astype(int)).mean() < 4
    # delays are whole centiseconds that add up to len(frames) / fps
    assert all(d % 10 == 0 and d > 0 for d in durations)
    assert sum(durations) == 10 * round(100 * len(frames) / 30)


def test_game_file_names_the_opponent():
    result = {"task": "guardians-vs-intruders-v1", "team": "intruders", "policy": "BreakAway",
              "opponent": "RandomSwarming:k_r=0.2", "seed": 7}
    assert rec.output_path(result, "out").name == \
        "intruders__BreakAway__vs__RandomSwarming_k_r=0.2_seed7.gif"


def test_bad_input_raises(tmp_path, monkeypatch):
    frames = [np.zeros((8, 8, 3), np.uint8), np.full((8, 8, 3), 255, np.uint8)]
    with pytest.raises(ValueError, match="format"):
        rec.main(["--task", "pursuit-intercept", "--policy", "BioInspired",
                  "--format", "avi", "--out", str(tmp_path)])
    for fps in (0, -1, float("nan")):
        with pytest.raises(ValueError, match="fps"):
            rec.record("pursuit-intercept", "BioInspired", fps=fps, max_seconds=0.1)
        with pytest.raises(ValueError, match="fps"):
            rec.write_gif(frames, tmp_path / "x.gif", fps)
    with pytest.raises(ValueError, match="fps"):
        rec.main(["--task", "pursuit-intercept", "--policy", "BioInspired", "--fps", "0",
                  "--out", str(tmp_path)])
    with pytest.raises(ValueError, match="every"):
        rec.record("pursuit-intercept", "BioInspired", every=0)
    with pytest.raises(ValueError, match="max_seconds"):
        rec.record("pursuit-intercept", "BioInspired", max_seconds=0)
    with pytest.raises(ValueError, match="frames"):
        rec.write_gif([], tmp_path / "x.gif", 30)
    with pytest.raises(ValueError, match="mating-swarm-v0.*no renderer"):
        rec.main(["--task", "mating-swarm", "--policy", "Chapter3Male", "--out", str(tmp_path)])
    monkeypatch.setattr(rec.shutil, "which", lambda name: None)
    with pytest.raises(ValueError, match="ffmpeg"):
        rec.main(["--task", "pursuit-intercept", "--policy", "BioInspired",
                  "--format", "mp4", "--out", str(tmp_path)])
    assert not (tmp_path / "record").exists()


@pytest.mark.skipif(rec.shutil.which("ffmpeg") is None, reason="mp4 needs ffmpeg on PATH")
def test_mp4_with_ffmpeg(tmp_path):
    pytest.importorskip("matplotlib")
    frames = [np.full((31, 33, 3), 40 * k, np.uint8) for k in range(5)]  # odd sides get padded
    path = rec.write_video(frames, tmp_path / "clip.mp4", 10, "mp4")
    assert path.stat().st_size > 0
    assert [p.name for p in tmp_path.iterdir()] == ["clip.mp4"]
