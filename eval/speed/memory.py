"""The memory probe: the resident-memory growth of a guardians batch, built, reset and stepped in a
fresh interpreter."""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np


def _rss_kib() -> tuple[int, int]:
    """(current, peak) resident set size of this process in KiB."""
    values = {}
    try:
        with open("/proc/self/status", encoding="utf-8") as handle:
            for line in handle:
                if line.startswith(("VmRSS:", "VmHWM:")):
                    values[line[:5]] = int(line.split()[1])
    except OSError:
        pass
    if len(values) == 2:
        return values["VmRSS"], values["VmHWM"]
    import resource  # not Linux: only the peak is known (bytes on macOS, KiB elsewhere)

    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    peak = peak // 1024 if sys.platform == "darwin" else peak
    return peak, peak


def memory_child(num_envs: int, steps: int) -> None:
    """Body of the memory subprocess: print the RSS growth (JSON) of building
    ``GuardiansBatch(GuardiansConfig(alert=True), num_envs)``, resetting and stepping it."""
    from mozzie_envs.guardians import layout
    from mozzie_envs.guardians.batch import GuardiansBatch
    from mozzie_envs.guardians.config import GuardiansConfig

    config = GuardiansConfig(alert=True)
    actions = np.random.default_rng(0).uniform(
        -1.0, 1.0, (num_envs, config.n_guardians, layout.action_size(config.alert)))
    try:  # reset the peak to the current RSS (Linux), so that import peaks do not count
        with open("/proc/self/clear_refs", "w", encoding="ascii") as handle:
            handle.write("5")
    except OSError:
        pass
    base, _ = _rss_kib()
    start = time.perf_counter()
    batch = GuardiansBatch(config, num_envs)
    batch.reset(seed=0)
    for _ in range(steps):
        batch.step(actions)
    seconds = time.perf_counter() - start
    current, peak = _rss_kib()
    print(json.dumps({"num_envs": num_envs, "steps": steps, "seconds": seconds,
                      "baseline_bytes": base * 1024, "final_growth_bytes": (current - base) * 1024,
                      "peak_growth_bytes": (peak - base) * 1024}))


def measure_memory(num_envs: int, steps: int, timeout: float = 600.0) -> dict[str, Any]:
    """Run :func:`memory_child` in a fresh interpreter; its result, or ``{"skipped": reason}``."""
    root = Path(__file__).resolve().parents[2]  # the checkout (eval/speed/ is two below)
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(root), env.get("PYTHONPATH")]))
    code = (f"from mozzie_eval.speed.memory import memory_child; "
            f"memory_child({num_envs}, {steps})")
    try:
        proc = subprocess.run([sys.executable, "-c", code], cwd=root, env=env, text=True,
                              capture_output=True, timeout=timeout, check=False)
    except subprocess.TimeoutExpired:
        return {"skipped": f"memory probe ran past {timeout:.0f} s"}
    if proc.returncode != 0:
        tail = proc.stderr.strip().splitlines()[-1:] or ["no output"]
        return {"skipped": f"memory probe failed (exit {proc.returncode}): {tail[0]}"}
    return json.loads(proc.stdout.strip().splitlines()[-1])


def run_memory(args: argparse.Namespace) -> dict[str, Any]:
    """Measure and print the guardians batch's memory at ``--memory-envs``."""
    if args.no_memory:
        return {"skipped": "--no-memory"}
    result = measure_memory(args.memory_envs, args.memory_steps)
    if "skipped" in result:
        print(f"memory skipped: {result['skipped']}")
    else:
        print(f"GuardiansBatch(GuardiansConfig(alert=True), {result['num_envs']}), reset + "
              f"{result['steps']} steps in a fresh process: RSS growth peak "
              f"{result['peak_growth_bytes'] / 2**20:,.0f} MiB, final "
              f"{result['final_growth_bytes'] / 2**20:,.0f} MiB "
              f"(over {result['baseline_bytes'] / 2**20:,.0f} MiB after imports)")
    return result
