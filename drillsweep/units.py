"""The unit and long name of every setting of every config group, in one table.

``UNITS`` maps each configuration key ``section.name`` to ``(unit, long name)``: the
drill string's from its fields' metadata (``parameters.DrillString``), the plane's
bounds from its axes (``PLANE_AXES``), every other section's here. A map's parameter
axes (``axes.py``) and the dims ``open_maps`` stacks along take their units and long
names from it. Units are SI or the plane's own (kN, rpm); ``"1"`` is a dimensionless
number and ``""`` a word, a flag or a path, which has none. ``tests/test_defaults.py``
checks that every field of every config group has an entry.
"""

from dataclasses import fields

from .parameters import DrillString

# the plane's axes, (rows, columns) of each plane: (name, unit, long name)
PLANE_AXES = {
    "omega0_nu": (("nu", "1", "ν = V0/v_ref"), ("omega0", "1", "ω0 = Ω0/ω_t")),
    "wob_rpm": (
        ("weight_on_bit", "kN", "weight on bit W0 of stationary drilling"),
        ("rotary_speed", "rpm", "top-drive rotary speed Ω0"),
    ),
}

_MODEL = {
    "name": ("", "bit-rock law"),
    "n_rows": ("1", "number of cutter rows K"),
    "crushing_angle": ("deg", "rock crushing angle ψ"),
    "sawtooth_peak": ("1", "peak of the sawtooth S of eq. 17"),
    "sawtooth": ("", "shape of S: the sawtooth of eq. 17, or unity"),
    "stationary_state": ("", "stationary state: the mean cutting force's, or eq. 2's"),
    "chip_cutoff": ("Hz", "chip rate above which a cutter row acts by its mean force"),
    "resolved_chip_steps": ("1", "steps per chip from which a cutter row is not blended"),
}

_SOLVER = {
    "dt": ("s", "time step"),
    "duration": ("s", "length of a run"),
    "window": ("s", "evaluation window at the end of a run"),
    "integrator": ("", "integrator: linear_acceleration or rk4"),
    "depth_of_cut": ("", "depth-of-cut formulation: surface or delay"),
    "rest_torque": ("", "friction torque at axial rest: proportional or full"),
    "kick": ("1", "initial rotation speed Φ̇(0+)/Ω0"),
    "axial_kick": ("1", "initial axial velocity U̇(0+)/V0"),
    "stationary_tolerance": ("1", "relative deviation below which a run is stationary"),
    "bounce_tolerance": ("1", "clearance, relative to d0, that makes a bounce count"),
    "decay_rate": ("1/s", "decay rate of the deviation that counts as stationary"),
    "decay_ceiling": ("1", "relative deviation below which a resolved decay is stationary"),
    "early_stop": ("", "stop a run once the perturbation has died out"),
    "early_stop_tolerance": ("1", "relative deviation that counts as died out"),
    "check_interval": ("s", "interval of the early-stop test"),
    "settle_stop": ("", "stop a run once its motion has settled"),
    "settle_tolerance": ("1", "drift of the extremes / range that counts as settled"),
    "settle_fraction_tolerance": ("1", "change of means and fractions when settled"),
    "settle_checks": ("1", "settled checks in a row that stop a run"),
    "coarse_steps": ("1", "steps of dt one step spans in smooth phases"),
    "coarse_method": ("", "method of coarse steps: linear_acceleration or rk4"),
    "coarse_after_events": ("", "coarse steps after the first contact event too"),
    "min_steps_per_delay": ("1", "steps per delay t_n0 at least"),
    "surface_nodes_per_step": ("1", "bottom-hole surface nodes per step's turn"),
    "iteration_tolerance": ("1", "relative velocity tolerance of the implicit step"),
    "max_iterations": ("1", "iterations of the implicit step at most"),
    "statistics_stop": ("", "stop a long run once its statistics' intervals are narrow"),
    "statistics_batch": ("s", "length of a batch of the long-run statistics"),
    "statistics_transient": ("s", "start of a long run left out of its statistics"),
    "statistics_min_batches": ("1", "batches a long run's statistics stop needs at least"),
    "statistics_fraction_tolerance": ("1", "half-width a time fraction's interval must reach"),
    "statistics_relative_tolerance": ("1", "relative half-width a mean's interval must reach"),
    "statistics_event_threshold": (
        "1",
        "stick and loss-of-contact fractions' intervals must clear it (0: need not)",
    ),
}

_STATISTICS = {
    "enabled": ("", "run the stick band's stage with the label check"),
    "cap": ("s", "longest long run of an irregular cell"),
    "require_convergence": ("", "an irregular cell stopped at the cap is undetermined"),
    "horizon": ("s", "length of the twin run of the Lyapunov exponent"),
    "twin_perturbation": ("1", "relative change of the kick of the twin run"),
    "irregular_exponent": ("1/s", "Lyapunov exponent above which a motion is irregular"),
    "event_threshold": ("1", "stick or off-bottom fraction above which the event counts"),
    "decide_labels": ("", "long runs go on until the events' intervals clear the threshold"),
    "replicas": ("1", "replicas of the first run per stick-band cell"),
    "replica_spread": ("1", "relative spread of the replicas' kicks"),
}

_GRID = {
    "plane": ("", "plane of the map: omega0_nu or wob_rpm"),
    "refine": ("1", "levels of adaptive refinement"),
    **{
        key: entry
        for rows_columns in PLANE_AXES.values()
        for name, unit, long_name in rows_columns
        for key, entry in (
            (f"{name}_min", (unit, f"lowest {long_name}")),
            (f"{name}_max", (unit, f"highest {long_name}")),
            (f"n_{name}", ("1", f"points of {long_name}")),
        )
    },
}

_PARALLEL = {
    "backend": ("", "where the tiles run: loky or dask"),
    "n_jobs": ("1", "worker processes"),
    "tile_size": ("1", "points per task"),
    "address": ("", "Dask scheduler address"),
    "progress": ("", "show a progress bar"),
}

_CHECK = {
    "labels": ("", "labels checked: candidates, all or off"),
    "kick_perturbation": ("1", "relative change of the kick in the label check's rerun"),
    "amplitude_tolerance": ("1", "relative change of a rerun's amplitudes that keeps its motion"),
    "fraction_tolerance": ("1", "change of a rerun's time fractions that keeps its motion"),
}

_OUTPUT = {
    "path": ("", "the NetCDF map written at the end"),
    "run_dir": ("", "directory of the finished tiles"),
    "overwrite": ("", "replace an existing file that is not a drillsweep map"),
}

UNITS: dict[str, tuple[str, str]] = {
    **{
        f"drillstring.{spec.name}": (spec.metadata["unit"], spec.metadata["doc"])
        for spec in fields(DrillString)
    },
    **{
        f"{section}.{name}": entry
        for section, table in (
            ("model", _MODEL),
            ("solver", _SOLVER),
            ("grid", _GRID),
            ("parallel", _PARALLEL),
            ("check", _CHECK),
            ("statistics", _STATISTICS),
            ("output", _OUTPUT),
        )
        for name, entry in table.items()
    },
}


def unit_and_name(key: str, law_class=None) -> tuple[str, str]:
    """(unit, long name) of the configuration key ``section.name``.

    A law defined outside the package may declare its options' in a class attribute
    ``option_units = {name: (unit, long name)}``; a key the table does not hold is a
    dimensionless number named by its key.
    """
    section, _, name = key.partition(".")
    if section == "model" and name in getattr(law_class, "option_units", {}):
        return law_class.option_units[name]
    return UNITS.get(key, ("1", key))
