"""Reproduction of the paper: Figs. 3-7, Table 3, Fig. 5 and the step convergence.

``make paper`` first computes the Fig. 5 maps of both models (``conf/experiment/fig5``
and ``fig5_half_step``), then runs ``python -m drillsweep.cli.paper`` (``reproduce``),
which simulates the paper's drilling points, draws the figures (PNG and PDF), writes the
tables (CSV and Markdown) and collects every number that ``docs/reproduction.md`` quotes in
``results/paper/numbers.json``.

Amplitude, as used in Table 3: half the peak-to-peak range of the bit rotation speed
(or of the depth of cut per revolution) over the evaluation window, the last 20 s of a
60 s run.
"""

import csv
import json
import math
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from .laws.base import eq2_cutting
from .outputs import LABEL_CODES, LABEL_NAMES
from .solver import simulate

RESULTS = Path("results/paper")

# Table 2 of the paper (ν, ω0), and the experiment point of its section 5
POINTS = {
    "parameter 1": (7.336, 0.6416),
    "parameter 2": (9.17, 1.401),
    "parameter 3": (2.934, 1.099),
    "experiment": (6.0, 1.0),
}
# Table 3 of the paper, in its units (rad/min, mm): (reference [15], current paper)
PAPER_TABLE3 = {
    "parameter 1": {"speed": (0.50, 0.78), "depth": (0.0036, 0.012)},
    "parameter 2": {"speed": (58.0, 78.0), "depth": (7.0, 49.0)},
    "parameter 3": {"speed": (33.0, 19.0), "depth": (75.0, 4.1)},
}
# What the paper says about each point, original and improved model
PAPER_STATES = {
    "parameter 1": ("stationary", "stationary"),
    "parameter 2": ("stick_slip", "stick_slip_and_bit_bounce"),
    "parameter 3": ("stick_slip", "stick_slip"),
    "experiment": ("no stick-slip, no bit-bounce", "stick_slip_and_bit_bounce"),
}
MODELS = ("original", "improved")
# Readings of the paper that the configuration offers, and their options
ALTERNATIVES = {
    "as configured": {},
    "mean-preserving sawtooth (peak 2)": {"sawtooth_peak": 2.0},
    "depth of cut of eq. 6 on the bit's own history": {"depth_of_cut": "delay"},
    "full T_f while at axial rest": {"rest_torque": "full"},
    "3 cutter rows": {"n_rows": 3},
    "12 cutter rows": {"n_rows": 12},
}
RUN = {"duration": 60.0, "window": 20.0, "early_stop": False}


def _amplitudes(run) -> dict:
    a = run.attrs
    return {
        "label": a["label"],
        "speed_amplitude_rad_s": 0.5 * (a["rotation_speed_max"] - a["rotation_speed_min"]),
        "depth_amplitude_m": 0.5 * (a["depth_of_cut_max"] - a["depth_of_cut_min"]),
        "speed_mean_rad_s": a["rotation_speed_mean"],
        "depth_mean_m": a["depth_of_cut_mean"],
        "depth_min_m": a["depth_of_cut_min"],
        "depth_max_m": a["depth_of_cut_max"],
        "stick_fraction": a["stick_fraction"],
        "bounce_fraction": a["loose_fraction"],
    }


def simulate_points() -> dict:
    """Time series of every paper point in both models (sampled every 10 ms)."""
    return {
        (name, model): simulate(*point, model, every=10, **RUN)
        for name, point in POINTS.items()
        for model in MODELS
    }


def _time_series_figure(runs, names, variable, ylabel, scale, title, path):
    fig, axes = plt.subplots(len(names), 1, figsize=(8, 2.6 * len(names)), squeeze=False)
    for ax, name in zip(axes[:, 0], names, strict=True):
        for model, colour in zip(MODELS, ("tab:blue", "tab:red"), strict=True):
            run = runs[(name, model)]
            ax.plot(
                run.time,
                run[variable] * scale,
                color=colour,
                lw=0.8,
                label=f"{model} model ({run.attrs['label'].replace('_', ' ')})",
            )
        w, v = POINTS[name]
        ax.set_title(f"{name}: ω0 = {w}, ν = {v}", fontsize=9)
        ax.set_ylabel(ylabel)
        ax.legend(fontsize=7, loc="upper right")
    axes[-1, 0].set_xlabel("time [s]")
    fig.suptitle(title)
    fig.tight_layout()
    _save(fig, path)


def _save(fig, path: Path) -> None:
    fig.savefig(path.with_suffix(".png"), dpi=120, metadata={"Software": None})
    fig.savefig(path.with_suffix(".pdf"), metadata={"CreationDate": None, "Producer": None})
    plt.close(fig)


def table3(runs) -> list[dict]:
    """Amplitudes of the three parameters in both models, SI and paper units."""
    rows = []
    for name, paper in PAPER_TABLE3.items():
        row = {"set": name}
        for model, column in zip(MODELS, (0, 1), strict=True):
            amp = _amplitudes(runs[(name, model)])
            row[f"{model}_label"] = amp["label"]
            row[f"{model}_speed_rad_s"] = amp["speed_amplitude_rad_s"]
            row[f"{model}_speed_rad_min"] = amp["speed_amplitude_rad_s"] * 60.0
            row[f"paper_{model}_speed_rad_min"] = paper["speed"][column]
            row[f"{model}_depth_m"] = amp["depth_amplitude_m"]
            row[f"{model}_depth_mm"] = amp["depth_amplitude_m"] * 1e3
            row[f"paper_{model}_depth_mm"] = paper["depth"][column]
        rows.append(row)
    return rows


def _write_table(rows: list[dict], path: Path, title: str) -> None:
    with path.with_suffix(".csv").open("w", newline="") as stream:
        writer = csv.DictWriter(stream, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    header = list(rows[0])
    lines = [f"# {title}", "", "| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for row in rows:
        cells = [f"{v:.4g}" if isinstance(v, float) else str(v) for v in row.values()]
        lines.append("| " + " | ".join(cells) + " |")
    path.with_suffix(".md").write_text("\n".join(lines) + "\n")


def alternatives() -> list[dict]:
    """Labels and amplitudes at the paper's points under the alternative readings."""
    rows = []
    for reading, options in ALTERNATIVES.items():
        for name, point in POINTS.items():
            for model in MODELS:
                if model == "original" and any(k in options for k in ("sawtooth_peak", "n_rows")):
                    continue  # these readings concern the improved law only
                amp = _amplitudes(simulate(*point, model, **RUN, **options))
                rows.append({"reading": reading, "set": name, "model": model, **amp})
    return rows


def convergence(maps: dict, half: dict) -> dict:
    """Share of cells whose label changes when the step is halved, per model."""
    out = {}
    for model in maps:
        changed = maps[model].label.values != half[model].label.values
        out[model] = {
            "cells": int(changed.size),
            "changed": int(changed.sum()),
            "share": float(changed.mean()),
            "changed_by_omega0_below_2": int(changed[:, maps[model].omega0.values < 2].sum()),
        }
    return out


def _convergence_figure(maps: dict, half: dict, path: Path) -> None:
    from .plots import plot_map

    fig, axes = plt.subplots(1, len(maps), figsize=(6 * len(maps), 4.4), squeeze=False)
    for ax, model in zip(axes[0], maps, strict=True):
        plot_map(maps[model], ax, title=f"{model}: cells that change with dt/2 (black x)")
        changed = maps[model].label.values != half[model].label.values
        nu, w = np.meshgrid(maps[model].nu.values, maps[model].omega0.values, indexing="ij")
        ax.plot(w[changed], nu[changed], "kx", ms=3)
    fig.tight_layout()
    _save(fig, path)


def region_summary(stability_map) -> dict:
    """Where the stationary region lies: its extent in ω0 at each ν, and near ν = 0."""
    stationary = stability_map.label.values == LABEL_CODES["stationary"]
    omega0 = stability_map.omega0.values
    edges = [float(omega0[row].min()) if row.any() else math.nan for row in stationary]
    low_nu = stability_map.nu.values <= 0.2
    return {
        "stationary_share": float(stationary.mean()),
        "lowest_stationary_omega0_min": float(np.nanmin(edges)),
        "lowest_stationary_omega0_max": float(np.nanmax(edges)),
        "stationary_share_nu_below_0.2": float(stationary[low_nu].mean()),
        "label_counts": {
            name: int((stability_map.label.values == code).sum())
            for code, name in enumerate(LABEL_NAMES)
        },
    }


def determined_by_band(stability_map, half_step) -> dict:
    """Per band of the plane: cells, undetermined cells, and the share of the determined
    ones whose label changes at dt/2 (zero by construction when every cell is checked:
    the check's dt/2 run is the half-step map)."""
    from .checks import UNDETERMINED
    from .convergence import bands

    flags = stability_map.determined.transpose("nu", "omega0").values
    label = stability_map.label.transpose("nu", "omega0").values
    half = half_step.label.transpose("nu", "omega0").values
    out = {}
    for name, mask in bands(stability_map).items():
        undetermined = mask & (flags == UNDETERMINED)
        determined = mask & ~undetermined
        out[name] = {
            "cells": int(mask.sum()),
            "undetermined": int(undetermined.sum()),
            "undetermined_share": float(undetermined.sum() / max(mask.sum(), 1)),
            "determined_changed_at_half_step": int((label != half)[determined].sum()),
        }
    return out


def against_linear_theory(stability_map) -> dict:
    """Cells where the simulated label (stationary or not) and the law's linear theory
    disagree, and the non-stationary cells isolated inside the linearly stable region
    (all four neighbours stationary)."""
    stationary = stability_map.label.values == LABEL_CODES["stationary"]
    stable = stability_map.linear_growth_rate.values < 0
    padded = np.pad(stationary, 1, constant_values=True)
    neighbours = padded[:-2, 1:-1] & padded[2:, 1:-1] & padded[1:-1, :-2] & padded[1:-1, 2:]
    isolated = stable & ~stationary & neighbours
    return {
        "cells": int(stationary.size),
        "disagree": int((stationary != stable).sum()),
        "isolated_non_stationary_in_stable_region": int(isolated.sum()),
        "linear_boundary_omega0": float(
            np.min(stability_map.omega0.values[np.flatnonzero(stable.any(axis=0))])
        ),
    }


def linear_theory_numbers(original_map) -> dict:
    """Rightmost roots at the paper's points, the linear boundary, the cutting stiffness."""
    from .linear_stability import rightmost_root
    from .parameters import DrillString

    ds = DrillString()
    rate = original_map.linear_growth_rate.values
    stable_columns = np.flatnonzero((rate < 0).all(axis=0))
    unstable_columns = np.flatnonzero((rate > 0).any(axis=0))
    cutting_stiffness = ds.n_blades * eq2_cutting(ds).weight
    return {
        "rightmost_roots_per_s": {
            name: [rightmost_root(*point).real, rightmost_root(*point).imag]
            for name, point in POINTS.items()
        },
        "boundary_omega0_between": [
            float(original_map.omega0.values[unstable_columns.max()]),
            float(original_map.omega0.values[stable_columns.min()]),
        ],
        "cutting_stiffness_N_per_m": cutting_stiffness,
        "cutting_over_axial_stiffness": cutting_stiffness / ds.axial_stiffness,
    }


def stick_band_numbers(stability_map) -> dict:
    """A map with the stick band's stage: per band of the plane (``convergence.bands``),
    the stick-slip and bit-bounce cells and how many are determined; the cells of each
    motion; why the undetermined irregular cells are, with one example each; the cells
    whose replicas coexist in two states."""
    from .checks import DETERMINED, REASONS, UNDETERMINED
    from .convergence import bands
    from .irregular import IRREGULAR, MOTION_NAMES

    ds = stability_map.transpose("nu", "omega0")
    label, flags, motion = ds.label.values, ds.determined.values, ds.motion.values
    reasons = ds.undetermined_reason.values
    moving = (label >= LABEL_CODES["stick_slip"]) & (label != LABEL_CODES["failed"])
    out = {}
    for name, mask in bands(stability_map).items():
        events = mask & moving
        undetermined = mask & (flags == UNDETERMINED) & (motion == IRREGULAR)
        examples = {}
        for code, reason in enumerate(REASONS):
            where = np.argwhere(undetermined & (reasons == code))
            if where.size:
                i, j = where[len(where) // 2]
                cell = ds.isel(nu=i, omega0=j)
                examples[reason] = {
                    "cells": int(len(where)),
                    "example": {
                        "omega0": float(cell.omega0),
                        "nu": float(cell.nu),
                        **{
                            f"{q}{suffix}": [
                                float(cell[f"long_run_{q}{suffix}"]),
                                float(cell[f"long_run_{q}_interval{suffix}"]),
                            ]
                            for q in ("stick_fraction", "off_bottom_fraction")
                            for suffix in ("", "_half_step")
                        },
                        "stick_batch_share": float(cell.stick_batch_share),
                        "long_run_time": float(cell.long_run_time),
                    },
                }
        out[name] = {
            "cells": int(mask.sum()),
            "stick_slip_and_bit_bounce_cells": int(events.sum()),
            "of_them_determined": int((events & (flags == DETERMINED)).sum()),
            "determined_share": float(
                (events & (flags == DETERMINED)).sum() / max(events.sum(), 1)
            ),
            "motion": {m: int((mask & (motion == k)).sum()) for k, m in enumerate(MOTION_NAMES)},
            "undetermined_irregular_by_reason": examples,
            "coexisting_cells": int((mask & (ds.coexistence.values == 1)).sum()),
        }
    return out


def long_run_check(stability_map, cells: int = 20, duration: float = 2000.0, seed: int = 5):
    """The map's long-run fractions against runs of ``duration`` seconds, at ``cells``
    determined irregular cells drawn at random (named in no issue: a fixed seed): the same
    settings (the map's run is the start of that one), and the kick changed by 1e-6
    relatively (a trajectory of its own after some 20 s). The settings are the map's own
    (its ``config_yaml``). Returns, per comparison, the largest difference of each
    fraction and the share of cells within 0.05."""
    import dataclasses

    from omegaconf import OmegaConf

    from .checks import DETERMINED
    from .irregular import IRREGULAR, long_run, long_run_options
    from .solver import Simulator
    from .sweep import sweep_spec

    ds = stability_map.transpose("nu", "omega0")
    picked = (ds.motion.values == IRREGULAR) & (ds.determined.values == DETERMINED)
    where = np.argwhere(picked)
    rng = np.random.default_rng(seed)
    where = where[rng.choice(len(where), min(cells, len(where)), replace=False)]
    spec = sweep_spec(OmegaConf.create(stability_map.attrs["config_yaml"]))
    physics = spec.physics
    statistics = dataclasses.replace(spec.statistics, cap=duration)
    base = dataclasses.replace(long_run_options(physics.solver, statistics), statistics_stop=False)
    names = ("stick_fraction", "rest_fraction", "off_bottom_fraction")
    out = {}
    for tag, kick in (("same_settings", base.kick), ("kick_changed_1e-6", base.kick * (1 + 1e-6))):
        options = dataclasses.replace(base, kick=kick)
        simulator = Simulator(physics.drillstring, physics.law, options)
        differences = []
        for i, j in where:
            cell = ds.isel(nu=i, omega0=j)
            stats = long_run(simulator, float(cell.omega0), float(cell.nu))
            differences.append([abs(float(cell[f"long_run_{n}"]) - stats[n]) for n in names])
        differences = np.array(differences)
        out[tag] = {
            "cells": int(len(where)),
            "largest_difference": dict(zip(names, differences.max(axis=0).tolist(), strict=True)),
            "share_within_0.05": float((differences <= 0.05).all(axis=1).mean()),
        }
    return out


def stick_band() -> dict | None:
    """The stick band of the Fig. 5 maps with the stage (``fig5_<model>_stick_band.nc``,
    ``make paper``): ``stick_band.json`` and the figure ``fig5_stick_band.png``."""
    from .plots import plot_stick_band
    from .storage import open_map

    paths = {m: RESULTS / f"fig5_{m}_stick_band.nc" for m in MODELS}
    if not all(path.exists() for path in paths.values()):
        return None
    maps = {m: open_map(path) for m, path in paths.items()}
    numbers = {m: stick_band_numbers(maps[m]) for m in MODELS}
    numbers["against_2000_s_runs"] = {m: long_run_check(maps[m]) for m in MODELS}
    numbers["compute_hosts"] = {m: maps[m].attrs.get("compute_hosts") for m in MODELS}
    (RESULTS / "stick_band.json").write_text(json.dumps(numbers, indent=2))
    plot_stick_band(maps, RESULTS / "fig5_stick_band")
    return numbers


def reproduce() -> None:
    """Simulate, draw and tabulate everything of the paper into ``results/paper/``."""
    from .plots import plot_fig5, plot_map
    from .storage import open_map

    RESULTS.mkdir(parents=True, exist_ok=True)
    runs = simulate_points()
    params = ["parameter 1", "parameter 2", "parameter 3"]
    _time_series_figure(
        runs,
        params,
        "rotation_speed",
        "Φ̇ [rad/s]",
        1.0,
        "Fig. 3: bit rotation speed",
        RESULTS / "fig3_rotation_speed",
    )
    _time_series_figure(
        runs,
        params,
        "depth_of_cut",
        "d [mm]",
        1e3,
        "Fig. 4: depth of cut per revolution",
        RESULTS / "fig4_depth_of_cut",
    )
    _time_series_figure(
        runs,
        ["experiment"],
        "rotation_speed",
        "Φ̇ [rad/s]",
        1.0,
        "Fig. 6: bit rotation speed at the experiment point",
        RESULTS / "fig6_rotation_speed",
    )
    _time_series_figure(
        runs,
        ["experiment"],
        "depth_of_cut",
        "d [mm]",
        1e3,
        "Fig. 7: depth of cut at the experiment point",
        RESULTS / "fig7_depth_of_cut",
    )
    rows = table3(runs)
    _write_table(rows, RESULTS / "table3", "Table 3: amplitudes (half peak-to-peak, last 20 s)")
    alt = alternatives()
    _write_table(alt, RESULTS / "alternatives", "Paper points under alternative readings")
    numbers = {
        "points": {
            f"{name} / {model}": _amplitudes(runs[(name, model)])
            for name in POINTS
            for model in MODELS
        },
        "paper_states": PAPER_STATES,
    }
    maps = {m: open_map(RESULTS / f"fig5_{m}.nc") for m in MODELS}
    half = {m: open_map(RESULTS / f"fig5_{m}_half_step.nc") for m in MODELS}
    plot_fig5(maps, RESULTS / "fig5")
    for model, stability_map in maps.items():
        ax = plot_map(stability_map, title=f"Fig. 5, {model} model (200 × 200)")
        _save(ax.figure, RESULTS / f"fig5_{model}")
    numbers["convergence"] = convergence(maps, half)
    _convergence_figure(maps, half, RESULTS / "fig5_convergence")
    numbers["regions"] = {m: region_summary(maps[m]) for m in MODELS}
    numbers["determined"] = {m: determined_by_band(maps[m], half[m]) for m in MODELS}
    linear = maps["original"]
    numbers["original_vs_linear"] = against_linear_theory(linear)
    numbers["vs_linear"] = {m: against_linear_theory(maps[m]) for m in MODELS}
    numbers["linear_theory"] = linear_theory_numbers(linear)
    (RESULTS / "numbers.json").write_text(json.dumps(numbers, indent=2, default=str))
    stick_band()
    print(f"figures, tables and numbers written to {RESULTS}/")
