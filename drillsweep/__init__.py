"""drillsweep: where a drill string drills smoothly, and where it sticks, slips or bounces.

Public names are imported lazily (PEP 562), so ``import drillsweep`` stays light: it
imports xarray only, to register the ``ds.drill`` accessor of maps (``accessor.py``).
The command lines live in ``drillsweep/cli/``.
"""

import importlib

from ._version import __version__ as __version__  # re-exported: drillsweep.__version__

_PUBLIC = {
    "DrillString": "parameters",
    "ParameterError": "validation",
    "LABEL_NAMES": "outputs",
    "METRICS": "outputs",
    "LABELS": "outputs",
    "make_law": "laws",
    "register_law": "laws",
    "BitRockLaw": "laws",
    "SolverOptions": "solver",
    "simulate": "solver",
    "simulate_point": "solver",
    "StationaryDrilling": "stationary",
    "stationary_drilling": "stationary",
    "feed_from_weight_on_bit": "stationary",
    "to_dimensional": "plane",
    "to_dimensionless": "plane",
    "rightmost_root": "linear_stability",
    "linear_stability_map": "linear_stability",
    "stability_boundary": "linear_stability",
    "open_map": "storage",
    "open_maps": "storage",
    "stationary_boundary": "maps",
    "plot_map": "plots",
    "summarize": "maps",
    "sweep_map": "sweep",
}

__all__ = sorted(_PUBLIC)

from . import accessor as _accessor  # noqa: E402,F401  (registers ``ds.drill`` on xarray)


def __getattr__(name: str):
    if name in _PUBLIC:
        module = importlib.import_module(f".{_PUBLIC[name]}", __name__)
        return getattr(module, name)
    raise AttributeError(f"module 'drillsweep' has no attribute {name!r}")


def __dir__():
    return sorted(list(globals()) + __all__)
