"""Sweeps on a Ray cluster: a :class:`concurrent.futures.Executor` whose tasks run on Ray.

Every sweep of the project splits its episodes into chunks that are seeded by their index
(:func:`mozzie_eval.common.sweep.capture_probability`,
:func:`mozzie_eval.figures.payoff_matrix.run_cells`),
so a chunk's outcome depends only on what it is given, never on where or when it runs. The
scripts hand their chunks to an executor: in this process, a local process pool
(``--workers N``), or, with ``--ray``, :class:`RayExecutor`, which submits each chunk as a Ray
task. The results are the same, bit for bit, whichever runs them (``tests/test_ray.py``).

``--ray`` takes

- ``auto``: join the cluster this machine is part of (``ray start --head`` or
  ``ray start --address=HEAD:6379`` ran here first);
- ``HOST:PORT`` or ``ray://HOST:10001``: join that cluster (the head's address);
- ``local``: start a Ray instance of this machine's cores for this run only.

Every machine of the cluster needs the project installed (``pip install -e ".[rllib]"`` or
``pip install "ray>=2.61,<3"`` beside it): the chunks import ``mozzie_envs`` and
``mozzie_eval`` there. Ray is optional: without it ``--ray`` raises an error saying how to
install it.
"""

from __future__ import annotations

import argparse
import concurrent.futures
import contextlib
from collections.abc import Callable, Iterator
from typing import Any

from mozzie_eval.common.extras import require_extra

#: What ``--ray`` says in every script's help.
RAY_HELP = ("run the chunks on a Ray cluster: 'auto' (the cluster this machine joined with "
            "`ray start`), its head's HOST:PORT or ray://HOST:10001, or 'local' (a Ray "
            "instance of this machine for this run); the results equal the local run's")


def import_ray() -> Any:
    """The ``ray`` module, or a :class:`~mozzie_eval.common.extras.MissingExtraError` (a ValueError)
    that names the extra to install."""
    require_extra("ray", "rllib", "--ray")
    import ray

    return ray


class RayExecutor(concurrent.futures.Executor):
    """Run ``submit(fn, *args)`` as Ray tasks (one CPU each) on the cluster at ``address``.

    Joins the cluster unless this process is already connected to Ray (then it uses that
    connection and leaves it open on :meth:`shutdown`); ``"local"`` starts a Ray instance of
    this machine that :meth:`shutdown` stops. Futures are :class:`concurrent.futures.Future`,
    so ``concurrent.futures.as_completed`` and ``with`` work as with a process pool.
    """

    def __init__(self, address: str = "auto"):
        if not isinstance(address, str) or not address:
            raise ValueError(f"ray={address!r} must be 'auto', 'local' or a cluster address "
                             "(HOST:PORT or ray://HOST:10001)")
        self.ray = ray = import_ray()
        self.address = address
        self._owned = not ray.is_initialized()
        if self._owned:
            ray.init(address=None if address == "local" else address,
                     include_dashboard=False, log_to_driver=False, configure_logging=False)
        self._remote: dict[Callable, Any] = {}

    @property
    def workers(self) -> int:
        """The CPUs of the cluster (how many chunks run at once)."""
        return max(1, int(self.ray.cluster_resources().get("CPU", 1)))

    def submit(self, fn: Callable, /, *args: Any, **kwargs: Any) -> concurrent.futures.Future:
        """Run ``fn(*args, **kwargs)`` as a Ray task; its future."""
        remote = self._remote.get(fn)
        if remote is None:
            remote = self._remote[fn] = self.ray.remote(num_cpus=1)(fn)
        return remote.remote(*args, **kwargs).future()

    def shutdown(self, wait: bool = True, *, cancel_futures: bool = False) -> None:
        """Disconnect from (or stop, for ``"local"``) the Ray instance this executor started."""
        if self._owned and self.ray.is_initialized():
            self.ray.shutdown()
        self._owned = False


class RayAddress(argparse.Action):
    """``--ray ADDRESS``, stored once Ray is known to import: a missing Ray is refused while
    the command line is read, before any work, as a
    :class:`~mozzie_eval.common.extras.MissingExtraError` (one line from the console scripts; an
    argparse type error would print the usage too)."""

    def __call__(self, parser: argparse.ArgumentParser, namespace: argparse.Namespace,
                 values: Any, option_string: str | None = None) -> None:
        """Check that Ray imports, then store the address."""
        require_extra("ray", "rllib", option_string or "--ray")
        setattr(namespace, self.dest, values)


def add_ray_argument(parser: argparse.ArgumentParser) -> None:
    """The scripts' ``--ray ADDRESS`` option (default: none, the local run)."""
    parser.add_argument("--ray", metavar="ADDRESS", default=None, action=RayAddress,
                        help=RAY_HELP)


@contextlib.contextmanager
def open_executor(workers: int, ray: str | None = None
                  ) -> Iterator[concurrent.futures.Executor | None]:
    """The executor of a script's run: a :class:`RayExecutor` with ``ray``, a process pool of
    ``workers`` > 1, else None (inline); shut down at the end of the block."""
    if ray is None and workers <= 1:
        yield None
        return
    if ray is not None:
        executor: concurrent.futures.Executor = RayExecutor(ray)
    else:
        from mozzie_eval.common.sweep import make_executor

        executor = make_executor(workers)
    try:
        yield executor
    finally:
        executor.shutdown()
