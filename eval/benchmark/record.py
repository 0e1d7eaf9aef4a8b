"""Record one episode of a benchmark task as an animated GIF (or mp4), headless.

Usage::

    mozzie-record --task guardians-gamma0.9 --policy VelocityAlignment
    mozzie-record --task pursuit-intercept --policy BioInspired --max-seconds 3
    mozzie-record --task guardians-vs-intruders --team intruders --policy BreakAway \\
        --opponent RandomSwarming:k_r=0.2
    mozzie-record --task pursuit-noisy --policy runs/pursuit-noisy/ppo_seed0/model.zip
        [--seed S] [--out results] [--fps 30] [--every N] [--max-seconds T]
        [--format gif|mp4] [--size W]

``--policy``/``--team``/``--opponent`` are as in :mod:`mozzie_eval.benchmark.evaluate`. The episode
is the
environment seeded ``--seed`` (default ``task.seed``: episode 0 of the protocol), played through
the PettingZoo parallel face with ``render_mode="rgb_array"``; the policy sees its team's
observations stacked to the batch shape ((1, 5) for the pursuer, (1, N, D) for a swarm) and its
actions are split back per agent. Agents that leave (captured guardians and intruders) keep
their last observation in the stack and get no action.

A frame is drawn at the start, every ``--every`` steps and at the end; the default ``--every``
is ``round(1 / (fps · dt))`` (at least 1), so that playback at ``--fps`` is about real time
(speed-up ``every · dt · fps``). ``--max-seconds`` cuts the episode after that much simulated
time; ``--size`` scales the frames to that width in pixels.

Writes, atomically, ``<out>/record/<task id>/<team>__<policy label>_seed<S>.gif`` (``.mp4``),
the stem as :func:`mozzie_eval.benchmark.evaluate.output_stem` (so a game's file names its opponent
too:
``guardians__VelocityAlignment__vs__BreakAway_seed1000000.gif``). GIFs are written with Pillow
(identical consecutive frames are merged, their delays added); mp4 needs ``ffmpeg`` on PATH
(matplotlib's ``FFMpegWriter``). :func:`record` returns the frames from Python and
:func:`write_gif` / :func:`write_mp4` write them.
"""

from __future__ import annotations

import argparse
import math
import os
import shutil
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from mozzie_envs.core.validation import require_int
from mozzie_envs.tasks import Task, get_task
from mozzie_eval.benchmark.evaluate import add_policy_arguments, output_stem
from mozzie_eval.benchmark.policies import policy_label, task_policy
from mozzie_eval.common.extras import require_extra
from mozzie_eval.common.io import write_bytes_atomic, write_with_atomic
from mozzie_eval.common.sweep import prepare_policy

FORMATS = ("gif", "mp4")
#: GIF delays are whole hundredths of a second and viewers clamp delays under 20 ms.
MAX_GIF_FPS = 50
#: Frames a palette is drawn from when the frames have more than 256 colours.
PALETTE_SAMPLE = 32


# ------------------------------------------------------------------------------- validation
def _check_fps(fps: Any) -> float:
    try:
        value = float(fps)
    except (TypeError, ValueError) as err:
        raise ValueError(f"fps={fps!r} must be a number > 0") from err
    if not (math.isfinite(value) and value > 0):
        raise ValueError(f"fps={fps!r} must be a finite number > 0")
    return value


def _check_int(name: str, value: Any, minimum: int) -> int | None:
    """None, or ``value`` as an int >= ``minimum`` (see :func:`require_int`)."""
    return None if value is None else require_int(name, value, minimum)


def check_format(fmt: str) -> str:
    """``fmt`` lower-cased if it is one of :data:`FORMATS` (mp4 also needs ffmpeg on PATH)."""
    text = str(fmt).lower().lstrip(".")
    if text not in FORMATS:
        raise ValueError(f"format={fmt!r} must be one of {FORMATS}")
    if text == "mp4" and shutil.which("ffmpeg") is None:
        raise ValueError("format='mp4' needs ffmpeg on PATH (install it, e.g. apt-get install "
                         "ffmpeg), or record a GIF with --format gif")
    return text


def default_every(dt: float, fps: float) -> int:
    """Steps per frame for about real-time playback at ``fps``: ``round(1 / (fps·dt))``, ≥ 1."""
    return max(1, round(1.0 / (_check_fps(fps) * float(dt))))


# ---------------------------------------------------------------------------------- episode
#: The task families whose PettingZoo face renders (the mating swarm has no renderer).
RECORDABLE = ("pursuit", "guardians", "game")


def make_env(task: Task, render_mode: str | None = "rgb_array") -> Any:
    """The PettingZoo parallel face of ``task``'s configuration."""
    if task.family == "pursuit":
        from mozzie_envs.pursuit.parallel import PursuitParallelEnv

        return PursuitParallelEnv(config=task.config, render_mode=render_mode)
    from mozzie_envs.guardians.parallel import GuardiansParallelEnv

    return GuardiansParallelEnv(config=task.config, render_mode=render_mode)


def team_of(agent: str) -> str:
    """The team of a PettingZoo agent name: pursuer, target, guardians or intruders."""
    if agent.startswith("guardian_"):
        return "guardians"
    if agent.startswith("intruder_"):
        return "intruders"
    return agent


class _Team:
    """One team's agents played by one batch policy: stack observations, split actions."""

    def __init__(self, name: str, agents: list[str], policy: Any, action_shape: tuple[int, ...]):
        self.name, self.agents, self.policy = name, agents, policy
        self.action_shape = action_shape
        # The pursuer and the target are single agents: their batch is (B, D), not (B, 1, D).
        self.single = name in ("pursuer", "target")
        self.last: dict[str, np.ndarray] = {}

    def actions(self, observations: dict[str, np.ndarray], live: list[str]
                ) -> dict[str, np.ndarray]:
        self.last.update({a: observations[a] for a in self.agents if a in observations})
        mine = [a for a in self.agents if a in live]
        if not mine:
            return {}
        if self.policy is None:  # a learning target with no opponent given: it does not act
            return {a: np.zeros(self.action_shape) for a in mine}
        stack = np.stack([self.last[a] for a in self.agents]).astype(np.float64)
        batch = stack[0][None] if self.single else stack[None]
        out = np.asarray(self.policy(batch), dtype=np.float64)
        rows = out.reshape((len(self.agents),) + self.action_shape)
        return {a: rows[i] for i, a in enumerate(self.agents) if a in live}


def _teams(task: Task, env: Any, policy: Any, team: str, opponent: Any,
           seed: int) -> list[_Team]:
    groups: dict[str, list[str]] = {}
    for agent in env.possible_agents:
        groups.setdefault(team_of(agent), []).append(agent)
    if team not in groups:
        raise ValueError(f"team={team!r} has no agents in task {task.id} ({sorted(groups)})")
    teams = []
    for name, agents in groups.items():
        spec = policy if name == team else opponent
        pol = None
        if spec is not None:
            pol = prepare_policy(task_policy(spec, name, task), task.config, seed)
        elif name != "target":  # only a learning target may go without a policy (it idles)
            raise ValueError(f"team {name!r} of task {task.id} needs a policy (--opponent)")
        shape = tuple(env.action_space(agents[0]).shape)
        teams.append(_Team(name, agents, pol, shape))
    return teams


def _resize(frame: np.ndarray, width: int | None) -> np.ndarray:
    frame = np.ascontiguousarray(frame, dtype=np.uint8)
    if width is None or width == frame.shape[1]:
        return frame
    from PIL import Image

    height = max(1, round(frame.shape[0] * width / frame.shape[1]))
    image = Image.fromarray(frame).resize((width, height), Image.Resampling.LANCZOS)
    return np.asarray(image, dtype=np.uint8)


def play(task: Task | str, policy: Any, team: str | None = None, opponent: Any = None,
         seed: int | None = None, fps: float = 30, every: int | None = None,
         max_seconds: float | None = None, size: int | None = None) -> dict[str, Any]:
    """Play and draw one episode (see :func:`record`); returns the frames and a summary.

    Keys: ``frames`` (list of (H, W, 3) uint8), ``every``, ``steps``, ``sim_time`` (s),
    ``ended`` (the episode reached its end, not the cut), ``metrics`` (the face's
    ``episode_metrics()`` when it ended), ``task``, ``team``, ``policy``, ``opponent``, ``seed``.
    """
    task = get_task(task) if isinstance(task, str) else task
    if task.family not in RECORDABLE:
        raise ValueError(f"task {task.id!r}: the {task.family} environment has no renderer; "
                         f"mozzie-record draws the {', '.join(RECORDABLE)} tasks")
    fps = _check_fps(fps)
    every = _check_int("every", every, 1)
    size = _check_int("size", size, 2)
    if max_seconds is not None and not (math.isfinite(float(max_seconds))
                                        and float(max_seconds) > 0):
        raise ValueError(f"max_seconds={max_seconds!r} must be a finite number > 0")
    side = task.side(team)
    seed = task.seed if seed is None else int(seed)
    opponent_spec = side.opponent if opponent is None else opponent
    dt = float(task.config.dt)
    every = default_every(dt, fps) if every is None else every
    max_steps = task.config.max_steps
    if max_seconds is not None:
        max_steps = min(max_steps, max(1, math.ceil(float(max_seconds) / dt - 1e-9)))

    os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
    os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
    env = make_env(task, "rgb_array")
    try:
        teams = _teams(task, env, policy, side.team, opponent_spec, seed)
        observations, infos = env.reset(seed=seed)
        frames = [_resize(env.render(), size)]
        steps, ended = 0, False
        while env.agents and steps < max_steps:
            live = list(env.agents)
            actions: dict[str, np.ndarray] = {}
            for t in teams:
                actions.update(t.actions(observations, live))
            observations, _, terminated, truncated, infos = env.step(actions)
            steps += 1
            ended = not env.agents
            if steps % every == 0 or ended or steps == max_steps:
                frames.append(_resize(env.render(), size))
    finally:
        env.close()
    metrics = env.unwrapped.episode_metrics() if ended else None
    return {"frames": frames, "every": every, "steps": steps, "sim_time": steps * dt,
            "ended": ended, "metrics": metrics, "task": task.id, "team": side.team,
            "policy": policy_label(policy),
            "opponent": None if task.family != "game" else policy_label(opponent_spec),
            "seed": seed}


def record(task: Task | str, policy: Any, team: str | None = None, opponent: Any = None,
           seed: int | None = None, fps: float = 30, every: int | None = None,
           max_seconds: float | None = None, size: int | None = None) -> list[np.ndarray]:
    """The frames (H, W, 3) uint8 of one episode of ``task`` played by ``policy``.

    ``policy``/``opponent``: spec strings, model paths or batch policies (as
    :func:`mozzie_eval.benchmark.evaluate.evaluate`); ``opponent`` plays the other team of a game
    (default:
    the
    side's ``opponent``). ``seed`` defaults to ``task.seed``. A frame is drawn at reset, every
    ``every`` steps (default :func:`default_every`) and at the end; ``max_seconds`` cuts the
    episode; ``size`` scales the frames to that width.
    """
    return play(task, policy, team=team, opponent=opponent, seed=seed, fps=fps, every=every,
                max_seconds=max_seconds, size=size)["frames"]


# ---------------------------------------------------------------------------------- writers
def _check_frames(frames: Sequence[np.ndarray]) -> list[np.ndarray]:
    frames = [np.asarray(f) for f in frames]
    if not frames:
        raise ValueError("frames is empty: nothing to write")
    shape = frames[0].shape
    for f in frames:
        if f.ndim != 3 or f.shape[2] != 3 or f.shape != shape:
            raise ValueError(f"frames must all be (H, W, 3) of one size; got {f.shape} "
                             f"beside {shape}")
    return [np.ascontiguousarray(f, dtype=np.uint8) for f in frames]


def gif_palette(frames: Sequence[np.ndarray]) -> Any:
    """One palette image for all ``frames``: their exact colours when there are at most 256
    (the renderers draw flat colours, so unscaled frames are stored losslessly), otherwise a
    median cut of up to :data:`PALETTE_SAMPLE` frames spread over the episode."""
    from PIL import Image

    frames = _check_frames(frames)
    seen = np.zeros(1 << 24, bool)
    for frame in frames:
        packed = (frame[..., 0].astype(np.uint32) << 16 | frame[..., 1].astype(np.uint32) << 8
                  | frame[..., 2])
        seen[packed.ravel()] = True
        if np.count_nonzero(seen) > 256:
            break
    else:
        colours = np.flatnonzero(seen).astype(np.uint32)
        rgb = np.stack([colours >> 16, (colours >> 8) & 255, colours & 255], axis=-1)
        palette = Image.new("P", (1, 1))
        palette.putpalette(rgb.astype(np.uint8).ravel().tolist()
                           + [int(v) for v in rgb[-1]] * (256 - len(rgb)))
        return palette
    sample = np.unique(np.linspace(0, len(frames) - 1, min(len(frames), PALETTE_SAMPLE))
                       .round().astype(int))
    montage = Image.fromarray(np.concatenate([frames[i] for i in sample], axis=0))
    return montage.quantize(colors=256, method=Image.Quantize.MEDIANCUT,
                            dither=Image.Dither.NONE)


def gif_frames(frames: Sequence[np.ndarray], fps: float) -> tuple[list[Any], list[int]]:
    """The palette images (one shared palette, :func:`gif_palette`) and delays (ms) that
    :func:`write_gif` saves.

    Delays are whole hundredths of a second whose running sum follows ``k / fps`` (so 30 fps
    plays at 30 fps on average); identical consecutive frames are merged, delays added (Pillow
    would merge them anyway), so there can be fewer images than frames.
    """
    from PIL import Image

    fps = _check_fps(fps)
    if fps > MAX_GIF_FPS:
        raise ValueError(f"fps={fps!r}: GIF players show at most {MAX_GIF_FPS} frames/s; thin "
                         "the frames with --every or write mp4")
    frames = _check_frames(frames)
    palette = gif_palette(frames)
    images: list[Any] = []
    durations: list[int] = []
    last: np.ndarray | None = None
    for k, frame in enumerate(frames):
        delay = 10 * (round(100 * (k + 1) / fps) - round(100 * k / fps))
        image = Image.fromarray(frame).quantize(palette=palette, dither=Image.Dither.NONE)
        indices = np.asarray(image)
        if last is not None and np.array_equal(indices, last):
            durations[-1] += delay
            continue
        images.append(image)
        durations.append(delay)
        last = indices
    return images, durations


def write_gif(frames: Sequence[np.ndarray], path: str | os.PathLike, fps: float) -> Path:
    """Write ``frames`` as a looping GIF at ``fps`` to ``path`` atomically; returns the path."""
    images, durations = gif_frames(frames, fps)
    return write_with_atomic(path, lambda handle: images[0].save(
        handle, format="GIF", save_all=True, append_images=images[1:], duration=durations,
        loop=0, optimize=False))


def write_mp4(frames: Sequence[np.ndarray], path: str | os.PathLike, fps: float) -> Path:
    """Write ``frames`` as an H.264 mp4 at ``fps`` (needs ffmpeg) to ``path`` atomically."""
    fps = _check_fps(fps)
    check_format("mp4")
    frames = _check_frames(frames)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.animation import FFMpegWriter

    height, width = frames[0].shape[:2]
    pad = ((0, height % 2), (0, width % 2), (0, 0))  # yuv420p needs even sides
    dpi = 100
    fig = plt.figure(figsize=((width + width % 2) / dpi, (height + height % 2) / dpi), dpi=dpi)
    try:
        ax = fig.add_axes((0, 0, 1, 1))
        ax.set_axis_off()
        image = ax.imshow(np.pad(frames[0], pad, mode="edge"), interpolation="nearest")
        writer = FFMpegWriter(fps=fps, codec="libx264", extra_args=["-pix_fmt", "yuv420p"])
        with tempfile.TemporaryDirectory() as folder:
            tmp = Path(folder) / "video.mp4"
            with writer.saving(fig, str(tmp), dpi):
                for frame in frames:
                    image.set_data(np.pad(frame, pad, mode="edge"))
                    writer.grab_frame()
            return write_bytes_atomic(path, tmp.read_bytes())
    finally:
        plt.close(fig)


def write_video(frames: Sequence[np.ndarray], path: str | os.PathLike, fps: float,
                fmt: str = "gif") -> Path:
    """Write ``frames`` as ``fmt`` ("gif" or "mp4") to ``path`` atomically."""
    fmt = check_format(fmt)
    return write_gif(frames, path, fps) if fmt == "gif" else write_mp4(frames, path, fps)


def output_path(result: dict[str, Any], out: str | os.PathLike, fmt: str = "gif") -> Path:
    """``<out>/record/<task id>/<team>__<policy label>_seed<S>.<fmt>``."""
    return (Path(out) / "record" / result["task"]
            / f"{output_stem(result)}_seed{result['seed']}.{fmt}")


# -------------------------------------------------------------------------------------- CLI
def parse_args(argv: Sequence[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog="mozzie-record", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    add_policy_arguments(parser)
    parser.add_argument("--seed", type=int, default=None, help="episode seed (task.seed)")
    parser.add_argument("--out", type=Path, default=Path("results"))
    parser.add_argument("--fps", type=float, default=30.0, help="playback frames per second")
    parser.add_argument("--every", type=int, default=None,
                        help="draw every N-th step (default: about real time at --fps)")
    parser.add_argument("--max-seconds", type=float, default=None,
                        help="cut the episode after this much simulated time (s)")
    parser.add_argument("--format", default="gif", help="gif (Pillow) or mp4 (needs ffmpeg)")
    parser.add_argument("--size", type=int, default=None, help="frame width in pixels")
    return parser.parse_args(argv)


def main(argv: Sequence[str] | None = None) -> Path:
    """CLI entry point: record one episode and write it; returns the file's path."""
    args = parse_args(argv)
    fmt = check_format(args.format)
    # Before the episode is played: the frames are drawn with pygame, an mp4 by matplotlib.
    require_extra("pygame", "render", "mozzie-record")
    if fmt == "mp4":
        require_extra("matplotlib", "plot", "mozzie-record --format mp4")
    fps = _check_fps(args.fps)
    if fmt == "gif" and fps > MAX_GIF_FPS:
        raise ValueError(f"--fps {args.fps:g}: GIF players show at most {MAX_GIF_FPS} frames/s")
    if args.policy.endswith(".zip") or (args.opponent or "").endswith(".zip"):
        import torch

        torch.set_num_threads(1)
    start = time.perf_counter()
    result = play(args.task, args.policy, team=args.team, opponent=args.opponent,
                  seed=args.seed, fps=fps, every=args.every, max_seconds=args.max_seconds,
                  size=args.size)
    path = write_video(result["frames"], output_path(result, args.out, fmt), fps, fmt)
    vs = f" vs {result['opponent']}" if result["opponent"] else ""
    end = "episode end" if result["ended"] else "cut"
    print(f"{result['task']} — {result['team']}: {result['policy']}{vs}, seed {result['seed']}: "
          f"{result['steps']} steps ({result['sim_time']:.2f} s, {end}), "
          f"{len(result['frames'])} frames every {result['every']} steps "
          f"({time.perf_counter() - start:.1f} s)")
    print(f"wrote {path}")
    return path


if __name__ == "__main__":
    from mozzie_eval.cli import run as run_cli

    raise SystemExit(run_cli(main))
