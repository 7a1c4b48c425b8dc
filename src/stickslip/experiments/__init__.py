"""The catalogue of experiments: importing this package registers every experiment, in the order listed.

Each module turns a study of :mod:`stickslip.studies` (or a robot function) into a command that writes files:
its options, its estimate of the work, its figures. The contract they register by (:class:`Option`,
:class:`Experiment`, :func:`register`, :func:`get`) is :mod:`stickslip.runs.experiment`.
"""

# isort: off
# Importing a module registers its experiments; this order is the order of ``stickslip list`` and ``run all``.
from stickslip.experiments import parameter_studies, motion_map, drive, scenario_runs  # noqa: F401
from stickslip.experiments import identifier_check, siso_suite, benchmark, safe_adaptation  # noqa: F401

# isort: on
from stickslip.runs.experiment import REGISTRY, get

__all__ = ["REGISTRY", "get"]
