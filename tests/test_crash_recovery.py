"""Crashes lose nothing: pool workers die with a killed parent, a resumed run's logs are one
learning curve, stale temporary files go, damaged result files are named (caches recomputed)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from mozzie_eval.common.io import read_json, remove_stale_temps, write_text_atomic

WORKER_SCRIPT = textwrap.dedent("""
    import os, time
    from mozzie_eval.common.sweep import make_executor

    def pid(_):
        time.sleep(0.2)
        return os.getpid()

    pool = make_executor(2)
    print(*sorted(set(pool.map(pid, range(4)))), flush=True)
    time.sleep(120)
""")


def _alive(pid: int) -> bool:
    """Whether ``pid`` runs (a zombie, dead but not yet reaped, does not)."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except FileNotFoundError:
        return False
    except OSError:  # no /proc: ask the kernel
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            return False
        return True
    return state != "Z"


@pytest.mark.skipif(sys.platform == "win32", reason="kill -9 of a POSIX process")
def test_pool_workers_die_with_a_killed_parent(tmp_path):
    script = tmp_path / "pool.py"
    script.write_text(WORKER_SCRIPT)
    parent = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE, text=True)
    try:
        workers = [int(p) for p in parent.stdout.readline().split()]
        assert workers and all(_alive(pid) for pid in workers)
        parent.send_signal(signal.SIGKILL)  # no chance to shut its pool down
        parent.wait(timeout=10)
        deadline = time.monotonic() + 10
        while any(map(_alive, workers)) and time.monotonic() < deadline:
            time.sleep(0.1)
        assert not any(map(_alive, workers)), "pool workers outlived their parent"
    finally:
        parent.kill()
        for pid in workers if "workers" in locals() else []:
            if _alive(pid):
                os.kill(pid, signal.SIGKILL)


def test_stale_temporary_files_are_removed(tmp_path):
    (tmp_path / ".model.zip.k2j4_x.tmp").write_bytes(b"half a model")
    (tmp_path / ".cache.json.abc.tmp").write_text("{")
    keep = [tmp_path / "model.zip", tmp_path / "notes.tmp", tmp_path / "sub" / ".a.b.tmp"]
    for path in keep:
        path.parent.mkdir(exist_ok=True)
        path.write_text("x")
    removed = remove_stale_temps(tmp_path)
    assert sorted(p.name for p in removed) == [".cache.json.abc.tmp", ".model.zip.k2j4_x.tmp"]
    assert all(path.exists() for path in keep)
    write_text_atomic(tmp_path / "x.json", "{}")
    assert remove_stale_temps(tmp_path) == []  # an atomic write leaves none


@pytest.mark.parametrize("text,match", [('{"k": ', "truncated or damaged"),
                                        ("[1, 2]", "holds a list where a dict")])
def test_damaged_json_names_the_file(tmp_path, text, match):
    path = tmp_path / "evaluations.json"
    path.write_text(text)
    with pytest.raises(ValueError, match=match) as err:
        read_json(path)
    assert str(path) in str(err.value)


def test_truncated_report_cache_is_recomputed(tmp_path):
    from mozzie_eval.benchmark.report_cache import Cache

    path = tmp_path / "cache.json"
    path.write_text('{"k": ')
    with pytest.warns(UserWarning, match=f"{path}.*recomputed"):
        cache = Cache(path)
    assert cache.get_or_run("k", lambda: {"v": 1}) == {"v": 1} and cache.computed == 1
    assert json.loads(path.read_text()) == {"k": {"v": 1}}  # rewritten whole


@pytest.mark.parametrize("content,match", [
    ('{"strategy": "random", "cel', "truncated or damaged"),
    ('[]', "holds a list"),
    ('{"strategy": "random", "cells": [1, 2]}', "'cells' must map"),
    ('{"strategy": "random", "cells": {"k": 3}}', "'cells' must map"),
])
def test_damaged_sweep_file_names_the_file(tmp_path, content, match):
    from mozzie_eval.figures.guardians_sweep import load_store

    path = tmp_path / "random.json"
    path.write_text(content)
    with pytest.raises(ValueError, match=match) as err:
        load_store(path, "random")
    assert str(path) in str(err.value)


def test_damaged_evaluations_json_names_the_file(tmp_path):
    pytest.importorskip("stable_baselines3")
    from mozzie_train.callbacks import read_evaluations

    path = tmp_path / "evaluations.json"
    path.write_text('{"evaluations": [{"timesteps": 128, "sco')
    with pytest.raises(ValueError, match="truncated") as err:
        read_evaluations(tmp_path, 1000)
    assert str(path) in str(err.value)
    path.write_text('{"evaluations": [{"score": 1.0}]}')
    with pytest.raises(ValueError, match="'timesteps'"):
        read_evaluations(tmp_path, 1000)


# ------------------------------------------------------------------------- resumed run logs
def test_progress_csv_is_cut_back_to_the_checkpoint(tmp_path):
    pytest.importorskip("stable_baselines3")
    from mozzie_train.runs import truncate_progress

    path = tmp_path / "progress.csv"
    path.write_text("a,time/total_timesteps,b\n1,100,x\n2,200,\n3,300,y\n4,bad,z\n5,400\n6,5")
    assert truncate_progress(path, 200) == 4
    assert path.read_text() == "a,time/total_timesteps,b\n1,100,x\n2,200,\n"
    assert truncate_progress(path, 200) == 0


def test_resumed_tensorboard_hides_the_dead_process_events(tmp_path):
    pytest.importorskip("stable_baselines3")
    event_accumulator = pytest.importorskip(
        "tensorboard.backend.event_processing.event_accumulator")
    from torch.utils.tensorboard import SummaryWriter

    from mozzie_train.runs import make_logger

    dead = SummaryWriter(str(tmp_path / "tb"))  # a run killed at 400, checkpointed at 200
    for step in (100, 200, 300, 400):
        dead.add_scalar("rollout/ep_rew_mean", float(step), step)
    dead.close()
    logger = make_logger(tmp_path, tensorboard=True, verbose=0, resume_from=200)
    for step in (300, 400, 500):
        logger.record("rollout/ep_rew_mean", -float(step))
        logger.dump(step)
    logger.close()
    events = event_accumulator.EventAccumulator(str(tmp_path / "tb"))
    events.Reload()
    curve = [(e.step, e.value) for e in events.Scalars("rollout/ep_rew_mean")]
    assert curve == [(100, 100.0), (200, 200.0), (300, -300.0), (400, -400.0), (500, -500.0)]


@pytest.mark.parametrize("content,match", [('{"rows": [', "truncated"),
                                           ('{"rows": []}', "needs 'rows' and 'settings'")])
def test_damaged_refit_file_is_a_one_line_error(tmp_path, content, match, monkeypatch, capsys):
    from mozzie_eval.cli import run
    from mozzie_eval.figures import swarm_speed

    path = tmp_path / "swarm_speed.json"
    path.write_text(content)
    monkeypatch.setattr(sys, "argv", ["mozzie-swarm-speed", "--refit", str(path)])
    assert run(swarm_speed.main) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and str(path) in err and match in err
