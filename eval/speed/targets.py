"""The project's throughput and memory targets, checked (PASS, FAIL or SKIP) on one run's numbers,
and their printed lines."""

from __future__ import annotations

from typing import Any

from mozzie_eval.speed.timing import paired_ratio, row_at

GIB = 2**30
# The project's targets (checked by :func:`evaluate_targets`).
#: "Batched" means B >= this.
BATCHED_MIN_ENVS = 1024
#: The cost per agent-step at the largest N_P over the smallest's stays below this.
NP_COST_RATIO = 2.0
#: Guardians batch agent-steps/s over MPE simple_tag agent-steps/s.
GUARDIANS_VS_MPE = 300.0
#: Guardians parallel_env (B = 1, dictionaries) agent-steps/s over MPE's.
FACE_VS_MPE = 10.0
#: Pursuit batch env-steps/s.
PURSUIT_ENV_STEPS = 500_000.0
#: The guardians core's rate may not fall with the batch: its agent-steps/s at B = CURVE_ENVS
#: over those at B = BATCHED_MIN_ENVS, at least CURVE_MIN_RATIO (in one run, interleaved).
CURVE_ENVS, CURVE_MIN_RATIO = 8192, 0.9
#: Resident memory of a guardians batch at B = MEMORY_ENVS, GiB (upper bound).
MEMORY_ENVS, MEMORY_GIB = 8192, 1.0


def best_row(rows: list[dict[str, Any]] | None, key: str,
             min_envs: int = 1) -> dict[str, Any] | None:
    """The row with the largest ``key`` among those with B ≥ ``min_envs`` (None: no such row)."""
    rows = [row for row in rows or [] if row["num_envs"] >= min_envs]
    return max(rows, key=lambda row: row[key]) if rows else None


def _target(name: str, value: float | None, threshold: float, unit: str, higher: bool,
            detail: str) -> dict[str, Any]:
    """One checked target: PASS/FAIL against ``threshold`` (SKIP when ``value`` is None)."""
    if value is None:
        status = "SKIP"
    else:
        status = "PASS" if (value >= threshold if higher else value < threshold) else "FAIL"
    return {"name": name, "value": value, "threshold": threshold, "unit": unit,
            "rule": ">=" if higher else "<", "status": status, "detail": detail}


def evaluate_targets(pursuit: list[dict[str, Any]] | None,
                     guardians: list[dict[str, Any]] | None,
                     face: list[dict[str, Any]] | None, mpe: dict[str, Any] | None,
                     memory: dict[str, Any] | None) -> list[dict[str, Any]]:
    """The project's throughput and memory targets, checked on one run's measurements.

    ``pursuit``/``guardians``/``face`` are :func:`~mozzie_eval.speed.timing.measure_throughput`
    rows, ``mpe`` the :func:`~mozzie_eval.speed.peers.run_mpe` report and ``memory`` the
    :func:`~mozzie_eval.speed.memory.measure_memory` result (any may be None).
    """
    mpe_row = (mpe or {}).get("rows", [None])[0]
    mpe_rate = mpe_row["agent_steps_per_s"] if mpe_row else None
    targets = []
    core = best_row(guardians, "agent_steps_per_s", BATCHED_MIN_ENVS)
    face_row = best_row(face, "agent_steps_per_s")
    for name, row, threshold in (
            (f"guardians batch (B >= {BATCHED_MIN_ENVS}) / MPE simple_tag, agent-steps/s", core,
             GUARDIANS_VS_MPE),
            ("guardians parallel_env (B = 1, dicts) / MPE simple_tag, agent-steps/s", face_row,
             FACE_VS_MPE)):
        if row is None or mpe_rate is None:
            missing = "MPE peer" if mpe_rate is None else "such measurement"
            targets.append(_target(name, None, threshold, "x", True, f"no {missing} in this run"))
            continue
        detail = (f"{row['agent_steps_per_s']:,.0f} at B = {row['num_envs']} vs "
                  f"{mpe_rate:,.0f} agent-steps/s")
        targets.append(_target(name, row["agent_steps_per_s"] / mpe_rate, threshold, "x", True,
                               detail))
    small, large = row_at(guardians, BATCHED_MIN_ENVS), row_at(guardians, CURVE_ENVS)
    name = (f"guardians batch agent-steps/s at B = {CURVE_ENVS} / at B = {BATCHED_MIN_ENVS} "
            "(the rate does not fall with the batch)")
    if small is None or large is None:
        targets.append(_target(name, None, CURVE_MIN_RATIO, "x", True,
                               f"B = {BATCHED_MIN_ENVS} and B = {CURVE_ENVS} not both measured "
                               "in this run"))
    else:
        ratio, interval = paired_ratio(large, small)
        spread = ("" if interval is None else f"median of {len(large['seconds'])} rounds' "
                  f"ratios, 95 % interval [{interval[0]:.2f}, {interval[1]:.2f}]; ")
        targets.append(_target(name, ratio, CURVE_MIN_RATIO, "x", True,
                               f"{spread}medians {large['agent_steps_per_s']:,.0f} vs "
                               f"{small['agent_steps_per_s']:,.0f} agent-steps/s"))
    row = best_row(pursuit, "env_steps_per_s", BATCHED_MIN_ENVS)
    targets.append(_target(
        f"pursuit batch (B >= {BATCHED_MIN_ENVS}), env-steps/s",
        row["env_steps_per_s"] if row else None, PURSUIT_ENV_STEPS, "env-steps/s", True,
        f"at B = {row['num_envs']}" if row else f"no B >= {BATCHED_MIN_ENVS} in this run"))
    memory = memory or {"skipped": "not measured"}
    value = None
    if "peak_growth_bytes" not in memory:
        detail = memory.get("skipped", "not measured")
    elif memory["num_envs"] < MEMORY_ENVS:
        detail = f"measured at B = {memory['num_envs']}, the target is at B = {MEMORY_ENVS}"
    else:
        value = memory["peak_growth_bytes"] / GIB
        detail = (f"peak RSS growth at B = {memory['num_envs']} "
                  f"(final {memory['final_growth_bytes'] / GIB:.3f} GiB)")
    targets.append(_target(f"guardians batch memory at B = {MEMORY_ENVS:,}, GiB", value,
                           MEMORY_GIB, "GiB", False, detail))
    return targets


def format_targets(targets: list[dict[str, Any]]) -> str:
    """One ``PASS|FAIL|SKIP  name: value (target rule threshold) — detail`` line per target."""
    lines = []
    for t in targets:
        unit = "×" if t["unit"] == "x" else f" {t['unit']}"
        rule = "≥" if t["rule"] == ">=" else "<"
        digits = {"GiB": 3, "x": 1 if abs(t["value"] or 0) >= 10 else 2}.get(t["unit"], 0)
        value = "-" if t["value"] is None else f"{t['value']:,.{digits}f}"
        lines.append(f"{t['status']}  {t['name']}: {value}{'' if t['value'] is None else unit} "
                     f"(target {rule} {t['threshold']:,g}{unit}) — {t['detail']}")
    return "\n".join(lines)


def np_curve_target(rows: list[dict[str, Any]] | None) -> dict[str, Any]:
    """The swarm-size target: the default search's cost per agent-step at the largest N_P over
    the smallest's, below NP_COST_RATIO, as the median over the rounds of the ratio within a
    round (:func:`~mozzie_eval.speed.timing.paired_ratio`: the two ran back to back, under the
    same load)."""
    auto = sorted((r for r in rows or [] if r["neighbours"] == "auto"),
                  key=lambda r: r["n_guardians"])
    name = "guardians cost per agent-step at the largest N_P / at the smallest"
    if len(auto) < 2:
        return _target(name, None, NP_COST_RATIO, "x", False, "no N_P curve in this run")
    small, large = auto[0], auto[-1]
    rate, interval = paired_ratio(large, small)
    spread = ("" if interval is None else f"median of {len(large['seconds'])} rounds' ratios, "
              f"95 % interval [{1 / interval[1]:.2f}, {1 / interval[0]:.2f}]; ")
    return _target(name, 1.0 / rate, NP_COST_RATIO, "x", False,
                   f"{spread}medians {large['ns_per_agent_step']:.0f} ns at N_P = "
                   f"{large['n_guardians']} vs {small['ns_per_agent_step']:.0f} ns at N_P = "
                   f"{small['n_guardians']}")
