"""The environment pages' pictures (``docs/_static/envs/``), made anew with::

    python docs/_ext/pictures.py

Each rendering environment is one recorded episode of a benchmark task with its best scripted
baseline (``mozzie-record``, the task's episode 0); the mating swarm has no renderer, so its
picture is the tracks of one episode of the §3.4 model drawn with matplotlib. The files are
committed: the site's build does not play episodes.
"""

from __future__ import annotations

import shutil
import tempfile
from pathlib import Path

import numpy as np

STATIC = Path(__file__).resolve().parents[1] / "_static" / "envs"

#: Picture -> the mozzie-record arguments of its episode.
RECORDINGS = {
    "pursuit.gif": ["--task", "pursuit-intercept", "--policy", "BioInspired", "--fps", "15"],
    "guardians.gif": ["--task", "guardians-gamma0.9", "--policy", "VelocityAlignment",
                      "--fps", "10", "--every", "10"],
    "game.gif": ["--task", "guardians-vs-intruders", "--policy",
                 "Circling:radius=0.329,speed=0.9424,c=1.229,b=17.75", "--opponent", "BreakAway",
                 "--fps", "10", "--every", "10"],
}


def record_all() -> None:
    """Record the rendering environments' episodes into :data:`STATIC`."""
    from mozzie_eval.benchmark import record

    with tempfile.TemporaryDirectory() as tmp:
        for name, args in RECORDINGS.items():
            path = record.main([*args, "--size", "320", "--out", tmp])
            shutil.copyfile(path, STATIC / name)


def mating_tracks(path: Path, seconds: float = 12.0, seed: int = 0) -> None:
    """The §3.4 swarm's males (grey) and the female (red) over ``seconds``, seen from above."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from mozzie_envs.mosquito import MatingModelConfig, MatingSwarm

    config = MatingModelConfig()
    swarm = MatingSwarm(config, 1, seed)
    males, females = [], []
    for _ in range(int(round(seconds / config.dt))):
        swarm.step()
        males.append(swarm.male_pos[0, :, :2].copy())
        females.append(swarm.female_pos[0, :, :2].copy())
    males, females = np.array(males), np.array(females)
    fig, ax = plt.subplots(figsize=(3.2, 3.2), dpi=100)
    for i in range(males.shape[1]):
        ax.plot(males[:, i, 0], males[:, i, 1], color="0.45", lw=0.6)
    for j in range(females.shape[1]):
        ax.plot(females[:, j, 0], females[:, j, 1], color="tab:red", lw=1.2)
    ax.plot(0, 0, "k+", ms=8)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title("mating swarm, 12 s (§3.4)", fontsize=8)
    ax.tick_params(labelsize=7)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def main() -> None:
    """Write every picture."""
    STATIC.mkdir(parents=True, exist_ok=True)
    record_all()
    mating_tracks(STATIC / "mating.png")


if __name__ == "__main__":
    main()
