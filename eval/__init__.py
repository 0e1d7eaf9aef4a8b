"""Evaluation of the mozzie environments, installed as ``mozzie_eval``; one sub-package per job:

- :mod:`mozzie_eval.benchmark`: evaluate a policy under a task's protocol, load policies by name,
  tune the scripted baselines, learned results over seeds, the report and the README's sections;
- :mod:`mozzie_eval.ceiling`: every task's ceiling and the model-based reference policies;
- :mod:`mozzie_eval.figures`: the dissertation's figures and tables, and the fidelity report;
- :mod:`mozzie_eval.speed`: steps and samples per second, against peer simulators;
- :mod:`mozzie_eval.common`: atomic writers, the batched sweeps and their executors (local, Ray),
  the pursuit rollout, the optional extras' checks;
- :mod:`mozzie_eval.cli`: the console scripts (``mozzie-report``, ``mozzie-train``, …).

The modules' earlier flat paths (``mozzie_eval.report``, ``python -m mozzie_eval.readme``, …)
still import and run: :data:`MOVED` maps each to its sub-package, and a finder on
``sys.meta_path`` hands out the module itself under the old name (with a DeprecationWarning),
so both names share one module object. Submodules are imported on demand.
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.machinery
import importlib.util
import sys
import warnings

#: Earlier flat module name -> its sub-package.
MOVED = {
    **dict.fromkeys(("evaluate", "report", "readme", "tune", "policies", "seeds", "record",
                     "reward_ranking", "decision_interval"), "benchmark"),
    **dict.fromkeys(("fidelity", "fidelity_checks", "capture_regions", "guardians_sweep",
                     "payoff_matrix", "pursuit_table", "swarm_behaviour", "swarm_speed",
                     "mosquito_swarms", "mating_success"), "figures"),
    **dict.fromkeys(("throughput", "rllib_throughput", "cell_speed", "train_speed"), "speed"),
    **dict.fromkeys(("io", "sweep", "ray_backend", "extras", "rollout"), "common"),
}


class _MovedLoader(importlib.abc.Loader):
    """Loads an old name as the module at its new path (the same object), and gives runpy
    (``python -m``) the new module's code."""

    def __init__(self, old: str, new: str):
        self.old, self.new = old, new

    def create_module(self, spec):
        warnings.warn(f"{self.old} moved to {self.new}", DeprecationWarning, stacklevel=2)
        return importlib.import_module(self.new)

    def exec_module(self, module) -> None:
        """Nothing to run: :meth:`create_module` returned the imported module."""

    def get_code(self, fullname):
        """The new module's code object (what ``python -m <old name>`` runs)."""
        spec = importlib.util.find_spec(self.new)
        return spec.loader.get_code(self.new)


class _MovedFinder(importlib.abc.MetaPathFinder):
    """Finds ``mozzie_eval.<old name>`` of :data:`MOVED`."""

    def find_spec(self, fullname, path=None, target=None):
        package, _, name = fullname.rpartition(".")
        if package != __name__ or name not in MOVED:
            return None
        new = f"{__name__}.{MOVED[name]}.{name}"
        # The new file as origin: ``python -m <old name>`` sets sys.argv[0] from it.
        origin = importlib.util.find_spec(new).origin
        return importlib.machinery.ModuleSpec(fullname, _MovedLoader(fullname, new),
                                              origin=origin)


if not any(isinstance(finder, _MovedFinder) for finder in sys.meta_path):
    # First: an editable install's finder would look for the old file in eval/ itself.
    sys.meta_path.insert(0, _MovedFinder())
