"""Console scripts of the distribution (``mozzie-report``, ``mozzie-train``, …).

Each runs one module's ``main()``. A user's mistake (a ``ValueError`` such as an unknown task or a
bad ``--set`` value, a missing optional extra (:mod:`mozzie_eval.common.extras`), a missing file,
or an
``OSError`` about a path: an output folder that is a file, read-only or on a full disk) is
printed as one line on stderr with exit status 2, the way argparse reports a bad flag;
``MOZZIE_TRACEBACK=1`` shows the full traceback instead. The commands check what they can
(options, output folders, extras) before any work, so that a refused command writes nothing.
"""

from __future__ import annotations

import errno
import os
import sys
from collections.abc import Callable
from importlib import import_module
from typing import Any

#: console script -> module whose ``main(argv)`` it runs.
COMMANDS = {
    "mozzie-report": "mozzie_eval.benchmark.report",
    "mozzie-evaluate": "mozzie_eval.benchmark.evaluate",
    "mozzie-record": "mozzie_eval.benchmark.record",
    "mozzie-train": "mozzie_train.sb3",
    "mozzie-train-rllib": "mozzie_train.rllib",
    "mozzie-game": "mozzie_train.game",
    "mozzie-pursuit-table": "mozzie_eval.figures.pursuit_table",
    "mozzie-guardians-sweep": "mozzie_eval.figures.guardians_sweep",
    "mozzie-swarm-speed": "mozzie_eval.figures.swarm_speed",
    "mozzie-capture-regions": "mozzie_eval.figures.capture_regions",
    "mozzie-payoff-matrix": "mozzie_eval.figures.payoff_matrix",
    "mozzie-throughput": "mozzie_eval.speed.throughput",
    "mozzie-fidelity": "mozzie_eval.figures.fidelity",
    "mozzie-tune": "mozzie_eval.benchmark.tune",
    "mozzie-cell-speed": "mozzie_eval.speed.cell_speed",
    "mozzie-train-speed": "mozzie_eval.speed.train_speed",
    "mozzie-mosquito-swarms": "mozzie_eval.figures.mosquito_swarms",
    "mozzie-mating-success": "mozzie_eval.figures.mating_success",
    "mozzie-ceiling": "mozzie_eval.ceiling.cli",
}


#: Errors of the file system that a user's choice of path causes (a file where a folder
#: should be, a read-only or full disk, …): reported as one line naming the path, like a
#: ValueError, rather than as a traceback.
PATH_ERRNOS = frozenset({errno.ENOENT, errno.ENOTDIR, errno.EISDIR, errno.EACCES, errno.EPERM,
                         errno.EROFS, errno.ENOSPC, errno.EDQUOT, errno.EEXIST,
                         errno.ENAMETOOLONG, errno.EFBIG})


def run(main: Callable[[], Any], prog: str | None = None) -> int:
    """Run ``main()``; a user's mistake becomes one line on stderr and exit status 2.

    Mistakes are a ``ValueError`` (a bad value, a missing optional extra), a missing file, and
    an ``OSError`` about a path in :data:`PATH_ERRNOS` (the line names the path).
    """
    prog = prog or os.path.basename(sys.argv[0])
    try:
        main()
    except (ValueError, OSError) as exc:
        if os.environ.get("MOZZIE_TRACEBACK") or not _user_error(exc):
            raise
        print(f"{prog}: error: {_one_line(exc)}", file=sys.stderr)
        return 2
    return 0


def _user_error(exc: BaseException) -> bool:
    """A ValueError, or an OSError about a path the user chose (see :data:`PATH_ERRNOS`)."""
    if isinstance(exc, (ValueError, FileNotFoundError)):
        return True
    return isinstance(exc, OSError) and exc.errno in PATH_ERRNOS and exc.filename is not None


def _one_line(exc: BaseException) -> str:
    """The error as one line: an OSError as ``<path>: <reason>``, others their message with
    any line breaks folded."""
    if isinstance(exc, OSError) and exc.filename is not None:
        text = f"{exc.filename}: {exc.strerror or exc}"
    else:
        text = str(exc)
    return " ".join(text.split())


def _command(module: str) -> Callable[[], int]:
    def command() -> int:
        # Imported inside run: an import-time mistake (e.g. a MOZZIE_TUNED_BASELINES file that
        # is not there) is one line too.
        return run(lambda: import_module(module).main())

    command.__doc__ = f"Run ``{module}.main()`` as a console script."
    return command


report = _command(COMMANDS["mozzie-report"])
evaluate = _command(COMMANDS["mozzie-evaluate"])
record = _command(COMMANDS["mozzie-record"])
train = _command(COMMANDS["mozzie-train"])
train_rllib = _command(COMMANDS["mozzie-train-rllib"])
game = _command(COMMANDS["mozzie-game"])
pursuit_table = _command(COMMANDS["mozzie-pursuit-table"])
guardians_sweep = _command(COMMANDS["mozzie-guardians-sweep"])
swarm_speed = _command(COMMANDS["mozzie-swarm-speed"])
capture_regions = _command(COMMANDS["mozzie-capture-regions"])
payoff_matrix = _command(COMMANDS["mozzie-payoff-matrix"])
throughput = _command(COMMANDS["mozzie-throughput"])
fidelity = _command(COMMANDS["mozzie-fidelity"])
tune = _command(COMMANDS["mozzie-tune"])
cell_speed = _command(COMMANDS["mozzie-cell-speed"])
train_speed = _command(COMMANDS["mozzie-train-speed"])
mosquito_swarms = _command(COMMANDS["mozzie-mosquito-swarms"])
mating_success = _command(COMMANDS["mozzie-mating-success"])
ceiling = _command(COMMANDS["mozzie-ceiling"])
