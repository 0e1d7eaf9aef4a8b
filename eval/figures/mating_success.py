"""Does velocity alignment raise pursuit success? The claim of §3.5, measured on the §3.4 model
(``mozzie-mating-success``).

Usage::

    mozzie-mating-success [--swarms 1000] [--horizon 10] [--nu-a 0.3] [--seed 0] [--out results]

§3.5 argues (after Props. 3.1–3.2) that a male's velocity alignment makes the pursuit's initial
condition (3.12) / (3.15) likelier and so raises the chance of a successful pursuit
(Definition 3.1). Here ``--swarms`` swarms of :class:`~mozzie_envs.mosquito.MatingSwarm` (the
default :class:`~mozzie_envs.mosquito.MatingModelConfig`, every male scripted) fly for
``--horizon`` seconds, once with alignment (ν_a = ``--nu-a``) and once without (ν_a = 0), on the
same seeds. Reported for each, with 95 % intervals:

* ``p_coupled``: the share of swarms where a male coupled within the horizon (Wilson);
* ``success_per_pursuit``: successes over the pursuits that ended (success, or the female leaving
  ρ_s; a pursuit dropped because another male coupled first is not counted), a ratio over swarms
  with a bootstrap interval over swarms (pursuits of one swarm are not independent);
* ``pursuits_per_swarm`` and ``success_time`` (mean of the swarms that coupled).

Writes ``<out>/mating_success/mating_success.json`` atomically.
"""

from __future__ import annotations

import argparse
import dataclasses
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from mozzie_envs.mosquito import MatingModelConfig, MatingSwarm
from mozzie_eval.benchmark.evaluate import mean, proportion
from mozzie_eval.common.io import write_json_atomic

#: Bootstrap resamples of the swarms for the ratio's interval.
BOOTSTRAP = 2000


def run(config: MatingModelConfig, swarms: int, horizon: float, seed: int) -> dict[str, Any]:
    """Fly ``swarms`` swarms for ``horizon`` s; per swarm the successes and the lost pursuits."""
    model = MatingSwarm(config, swarms, seed)
    succeeded = np.zeros(swarms)
    lost = np.zeros(swarms)
    for _ in range(int(round(horizon / config.dt))):
        events = model.step()
        succeeded += events["success"].sum(axis=1)
        lost += events["ended"].sum(axis=1)
    records = model.metrics()
    return {"succeeded": succeeded, "lost": lost, "coupled": records["success"],
            "pursuits": records["pursuits"], "success_time": records["success_time"]}


def ratio_interval(numerator: np.ndarray, denominator: np.ndarray, seed: int
                   ) -> dict[str, Any]:
    """Σ numerator / Σ denominator with a percentile bootstrap interval over the units."""
    rng = np.random.default_rng(seed)
    total = denominator.sum()
    estimate = float(numerator.sum() / total) if total else float("nan")
    picks = rng.integers(0, len(numerator), (BOOTSTRAP, len(numerator)))
    with np.errstate(invalid="ignore", divide="ignore"):
        samples = numerator[picks].sum(axis=1) / denominator[picks].sum(axis=1)
    samples = samples[np.isfinite(samples)]
    low, high = (np.percentile(samples, [2.5, 97.5]) if samples.size else (np.nan, np.nan))
    return {"kind": "ratio", "estimate": estimate, "ci": [float(low), float(high)],
            "n": int(len(numerator))}


def summarise(result: dict[str, Any], seed: int) -> dict[str, Any]:
    """The reported statistics of one :func:`run`."""
    coupled = result["coupled"]
    return {"p_coupled": proportion(int(coupled.sum()), len(coupled)),
            "success_per_pursuit": ratio_interval(result["succeeded"],
                                                  result["succeeded"] + result["lost"], seed),
            "pursuits_per_swarm": mean(result["pursuits"].astype(float)),
            "success_time": mean(result["success_time"])}


def measure(swarms: int, horizon: float, nu_a: float, seed: int) -> dict[str, Any]:
    """Alignment on (ν_a = ``nu_a``) against off (ν_a = 0), same seeds."""
    base = MatingModelConfig(nu_a=nu_a)
    settings = {f"alignment (nu_a = {nu_a:g})": base,
                "no alignment (nu_a = 0)": dataclasses.replace(base, nu_a=0.0)}
    return {"swarms": swarms, "horizon": horizon, "seed": seed,
            "config": dataclasses.asdict(base),
            "results": {label: summarise(run(cfg, swarms, horizon, seed), seed)
                        for label, cfg in settings.items()}}


def parse_args(argv: Sequence[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog="mozzie-mating-success",
                                     description=__doc__.split("\n\n")[0])
    parser.add_argument("--swarms", type=int, default=1000)
    parser.add_argument("--horizon", type=float, default=10.0, help="seconds")
    parser.add_argument("--nu-a", type=float, default=MatingModelConfig().nu_a)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, default=Path("results"))
    args = parser.parse_args(argv)
    if args.swarms < 2:
        parser.error("--swarms must be >= 2")
    if not args.horizon > 0:
        parser.error("--horizon must be > 0")
    if not args.nu_a > 0:
        parser.error("--nu-a must be > 0 (it is compared with 0)")
    return args


def main(argv: Sequence[str] | None = None) -> dict[str, Any]:
    """CLI entry point: measure both settings, print them, write the JSON."""
    args = parse_args(argv)
    report = measure(args.swarms, args.horizon, args.nu_a, args.seed)
    for label, stats in report["results"].items():
        p, s = stats["p_coupled"], stats["success_per_pursuit"]
        print(f"{label:<24} coupled within {args.horizon:g} s: {p['estimate']:.3f} "
              f"[{p['ci'][0]:.3f}, {p['ci'][1]:.3f}]; success per ended pursuit: "
              f"{s['estimate']:.3f} [{s['ci'][0]:.3f}, {s['ci'][1]:.3f}]; pursuits per swarm "
              f"{stats['pursuits_per_swarm']['estimate']:.2f}")
    path = write_json_atomic(args.out / "mating_success" / "mating_success.json", report)
    print(f"wrote {path}")
    return report


if __name__ == "__main__":
    from mozzie_eval.cli import run as run_cli

    raise SystemExit(run_cli(main))
