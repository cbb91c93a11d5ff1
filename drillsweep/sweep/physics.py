"""The physics of a sweep's slice: drill string, bit-rock law and solver, and the
fingerprint of everything that determines a point's result."""

import dataclasses
import hashlib
import json
from dataclasses import dataclass

import numpy as np

from ..laws import BitRockLaw, make_law
from ..numerics.cache import PACKAGE_DIGEST
from ..outputs import N_METRICS
from ..parameters import DrillString
from ..solver import SolverOptions

# solver options that only the labels read: not part of the fingerprint
CLASSIFICATION_OPTIONS = ("stationary_tolerance", "bounce_tolerance", "decay_rate", "decay_ceiling")


def _law_source_digest(law: BitRockLaw) -> str:
    """Digest of the module that defines ``law`` (a law from outside the package)."""
    import inspect

    try:
        return hashlib.sha256(inspect.getsource(inspect.getmodule(type(law))).encode()).hexdigest()
    except (OSError, TypeError):
        return "unknown"


# the digest of the numerics' sources, the one the compiled kernels are cached by
# (taken once, at import: the code this process runs). It is part of every fingerprint,
# so that a change of the numerics gives new run directories and tiles computed by an
# older kernel are never resumed into a map of a newer one. The label rules (labels.py)
# are not part of it: labels are decided from the stored metrics when a map is built,
# so a change of a rule relabels saved tiles
NUMERICS_DIGEST = PACKAGE_DIGEST


@dataclass(frozen=True)
class Physics:
    """Everything that determines a point's result."""

    drillstring: DrillString
    law: BitRockLaw
    solver: SolverOptions

    def fingerprint(self, omega0: np.ndarray, nu: np.ndarray) -> str:
        """SHA-256 of the physics and the grid, in canonical JSON."""
        solver = dataclasses.asdict(self.solver)
        for name in CLASSIFICATION_OPTIONS:
            solver.pop(name)
        payload = {
            "drillstring": dataclasses.asdict(self.drillstring),
            "law": {"name": self.law.name, **self.law.options()},
            "solver": solver,
            "omega0": [float(x).hex() for x in omega0],
            "nu": [float(x).hex() for x in nu],
            "kernel_metrics": N_METRICS,
            "numerics": NUMERICS_DIGEST,
        }
        if not type(self.law).__module__.startswith("drillsweep."):
            payload["law_source"] = _law_source_digest(self.law)
        text = json.dumps(payload, sort_keys=True)
        return hashlib.sha256(text.encode()).hexdigest()


def with_values(physics: Physics, values: dict, solver_factors=()) -> Physics:
    """``physics`` with the configuration keys of ``values`` set ({"model.n_rows": 7})."""
    sections = {"drillstring": {}, "model": {}, "solver": {}}
    for key, value in values.items():
        section_name, name = key.split(".", 1)
        sections[section_name][name] = value
    drillstring, law, solver = physics.drillstring, physics.law, physics.solver
    if sections["drillstring"]:
        drillstring = DrillString.from_mapping(
            {**dataclasses.asdict(drillstring), **sections["drillstring"]}
        )
    if sections["model"]:
        law = make_law(law.name, **{**law.options(), **sections["model"]})
    if sections["solver"]:
        solver = SolverOptions(**{**dataclasses.asdict(solver), **sections["solver"]})
    for name, factor in solver_factors:
        solver = dataclasses.replace(solver, **{name: getattr(solver, name) * factor})
    return Physics(drillstring, law, solver)
