"""Nanoseconds per step of the kernel against a floor measured in the same run.

The floor is a jitted loop of the kernel's shape with no physics: the same four-number
state, the same stored histories and the same delayed look-up (search from the previous
lag, cubic Hermite interpolation) once per step, compiled with the same flags. Its
acceleration is a tiny multiple of the depth-of-cut change, so that, as in the kernel,
each step's look-up waits for the previous step's result: a delay equation is a chain
of dependent steps, and a loop whose look-ups did not feed back would let the processor
overlap them, which no solver of the equation can do. That independent loop is timed
too and reported as ``floor_independent_ns_per_step``. The improved law's state is
larger, by one sawtooth phase per cutter row; a second floor also moves those phases on
by the angle turned each step (``floor_with_row_phases_ns_per_step``), and the improved
law is reported against both. (The kernel itself now keeps that advance pending and
moves the phases on only where they are read, so the second floor does more per step
than the kernel's state asks; ``ratio_to_floor``, against the first, is unaffected.)
The ratio kernel / floor is what the benchmark reports;
absolute times vary with the machine.

Every regime. The kernel is timed for both laws and both depth-of-cut formulations at
one point of each label of the Fig. 5 maps (``REGIMES``: the stable point of Table 2,
and for the other labels the cell of that label nearest the centroid of its cells,
determined ones where the map has any), with early stop off, so that each case times
the same number of steps. The label each case reaches is recorded beside it (the delay
formulation can reach another). Each case is timed a second time as the maps run it,
with the default options, early stops on (``*_as_in_the_maps``: the kernel then
accumulates each check interval's statistics as it steps, and the run ends where an
early stop ends it; its ns per step are its time inside the kernel over its own
steps). ``time_share_by_label`` then estimates which share of the committed Fig. 5
maps' kernel time each label takes: its cells' steps (the maps' ``steps``) times the ns
per step of its regime as the maps run it, surface formulation.

Protocol. A round runs every loop once, one after the other (about 0.2 s in all), and
the benchmark takes the best of 301 rounds, about a minute. The best of repeated timings is
the estimate the Python documentation recommends for ``timeit``: slower runs are the
machine's doing, not the code's. On these hosts it matters: their speed for the kernel
(not for the floor) changes within seconds and over minutes, and the best of 15 to 31
rounds gave the improved law ratios from 1.9 to 2.9 for the same code in consecutive
runs; the best of 301 rounds varies less between runs, but still with the host's state
(docs/performance.md gives the spread over recorded runs). The median of the
per-round ratios is reported beside it as a measure of how busy the host was, and the
best ratio within each fifth of the rounds (about 12 s each) as a measure of how the
host moved during the run; the smallest of those is never above the best ratio of the
whole run, whose kernel minimum lies in one of the fifths. ``compute_host`` names the
processor and compiler.
"""

import sys
from pathlib import Path

import numpy as np
from numba import njit
from report import best_of, write_section

from drillsweep.laws import make_law
from drillsweep.numerics.delay import delayed_position
from drillsweep.numerics.jit import CONTRACT
from drillsweep.numerics.layout import M_STEPS
from drillsweep.outputs import LABEL_NAMES
from drillsweep.solver import Simulator, SolverOptions
from drillsweep.sweep import compute_host

POINT = (7.336, 0.6416)  # Table 2, parameter 1 (stable)
# (ω0, ν) of one point per label of results/paper/fig5_<model>.nc (module docstring)
REGIMES = {
    "original": {
        "stationary": POINT,
        "oscillating": (3.1583, 1.1704),
        "stick_slip": (0.5578, 1.2319),
        "bit_bounce": (1.5402, 2.0691),
        "stick_slip_and_bit_bounce": (0.9623, 1.909),
    },
    "improved": {
        "stationary": POINT,
        "oscillating": (2.2337, 1.2196),
        "stick_slip": (0.6156, 1.4166),
        "bit_bounce": (0.7312, 1.7982),
        "stick_slip_and_bit_bounce": (0.7312, 2.0445),
    },
}
MAP_SUFFIX = "@maps"  # the timed loop of a case run with the maps' early stops
NO_ROWS = np.empty(0)  # the original law: no row phases
ROOT = Path(__file__).resolve().parent.parent


@njit(cache=True, error_model="numpy", _nrt=False, fastmath=CONTRACT)  # as the kernel is
def _floor(n_steps, dt, omega0, v0, phi0, feedback, chips, phases, pos, vel, ang, spd, dep):
    pos[0], vel[0], ang[0], spd[0] = 0.0, v0, phi0, omega0
    j = -int(round(2.0 * np.pi / (4 * omega0 * dt)))
    acc_u, acc_phi = 1e-6, 0.0
    d_start = 2.0 * np.pi * v0 / omega0
    for i in range(n_steps):
        u1 = pos[i] + dt * vel[i] + 0.5 * dt * dt * acc_u
        v1 = vel[i] + dt * acc_u
        p1 = ang[i] + dt * spd[i] + 0.5 * dt * dt * acc_phi
        w1 = spd[i] + dt * acc_phi
        back, j, _, _, _, _ = delayed_position(
            p1 - 0.5 * np.pi, i, p1, w1, u1, v1, dt, j, ang, spd, pos, vel, dt, omega0, phi0, v0
        )
        # the improved law's extra state: one sawtooth phase per cutter row, moved on by
        # the angle turned (none for the original law)
        turned = p1 - ang[i]
        phase_sum = 0.0
        for k in range(chips.shape[0]):
            x = phases[k] + turned * chips[k]
            phases[k] = x - np.floor(x)
            phase_sum += phases[k]
        pos[i + 1], vel[i + 1], ang[i + 1], spd[i + 1] = u1, v1, p1, w1
        dep[i + 1] = 4.0 * (u1 - back)
        if feedback:
            acc_phi = 1e-9 * (dep[i + 1] - d_start) + 1e-12 * phase_sum
    return dep[n_steps]


def floor_ns_per_step(model: str = "original", repeats: int = 51, duration: float = 60.0):
    """The floor loop alone (with feedback; with the row phases for the improved law),
    best of ``repeats`` runs [ns per step]."""
    options = SolverOptions(duration=duration, window=10.0, early_stop=False)
    steps = options.n_steps
    buffers = [np.empty(steps + 1) for _ in range(5)]
    sim = Simulator(options=options)
    steady = sim._pack(*POINT)[3]
    chips = NO_ROWS
    if model == "improved":
        chips = make_law("improved").row_tables(sim.drillstring)[3] / steady.depth_of_cut
    args = (steps, options.dt, steady.rotation_speed, steady.feed_velocity,
            steady.twist_offset, True, chips, np.zeros(chips.shape[0]), *buffers)  # fmt: skip
    _floor(*args)
    return best_of(lambda: _floor(*args), repeats) / steps * 1e9


def _kernel_time(simulator, point) -> float:
    """Seconds inside the compiled kernel of one run at ``point`` (without the checks and
    the label of ``Simulator.run``, which a sweep's tiles do not take per point)."""
    before = simulator.kernel_seconds
    simulator.run(*point)
    return simulator.kernel_seconds - before


def run(repeats: int = 301, duration: float = 60.0) -> dict:
    if repeats < 5:
        raise ValueError(f"repeats = {repeats}: at least 5 rounds (one per fifth)")
    options = SolverOptions(duration=duration, window=10.0, early_stop=False)
    steps = options.n_steps
    buffers = [np.empty(steps + 1) for _ in range(5)]
    sim = Simulator(options=options)
    steady = sim._pack(*POINT)[3]

    # chips per radian of each cutter row at the stationary depth of cut, 1/Δα_k
    improved = make_law("improved")
    row_chips = improved.row_tables(sim.drillstring)[3] / steady.depth_of_cut

    def floor(feedback=True, chips=NO_ROWS):
        _floor(
            steps,
            options.dt,
            steady.rotation_speed,
            steady.feed_velocity,
            steady.twist_offset,
            feedback,
            chips,
            np.zeros(chips.shape[0]),
            *buffers,
        )

    timed = {
        "floor": floor,
        "floor_independent": lambda: floor(feedback=False),
        "floor_with_row_phases": lambda: floor(chips=row_chips),
    }
    reached = {}
    map_steps = {}  # the steps of each case as the maps run it
    for model, points in REGIMES.items():
        for depth in ("delay", "surface"):
            opts = SolverOptions(
                duration=duration, window=10.0, early_stop=False, depth_of_cut=depth
            )
            simulator = Simulator(law=make_law(model), options=opts)
            # the kernel as the maps run it: the default options (the 20 s window, which
            # sets how soon the settled-motion stop may end a run), early stops on (each
            # check interval's statistics are accumulated as the run steps)
            as_in_map = Simulator(
                law=make_law(model), options=SolverOptions(duration=duration, depth_of_cut=depth)
            )
            for label, point in points.items():
                # the stationary case keeps the name it had before the other regimes
                name = f"{model}/{depth}" + ("" if label == "stationary" else f"/{label}")
                timed[name] = lambda s=simulator, p=point: s.run(*p)
                reached[name] = (label, point, LABEL_NAMES[simulator.run(*point).label])
                timed[name + MAP_SUFFIX] = lambda s=as_in_map, p=point: _kernel_time(s, p)
                map_steps[name] = int(as_in_map.run(*point).metrics[M_STEPS])
    for function in timed.values():
        function()  # compile and warm
    # rounds in which every loop runs once, one after the other, so that each ratio
    # compares runs taken seconds apart; best of the rounds, and the median of the
    # per-round ratios as a measure of how much the machine moved them
    seconds = {name: [] for name in timed}
    for _ in range(repeats):
        for name, function in timed.items():
            if name.endswith(MAP_SUFFIX):  # the time inside the kernel, as a sweep's tiles
                seconds[name].append(function())
            else:
                seconds[name].append(best_of(function, 1))
    ns = {name: min(values) / steps * 1e9 for name, values in seconds.items()}  # early stop off
    results = {
        "steps": steps,
        "dt_s": options.dt,
        "point": POINT,
        "rounds": repeats,
        "compute_host": compute_host(),
        "floor_ns_per_step": ns["floor"],
        "floor_independent_ns_per_step": ns["floor_independent"],
        "floor_with_row_phases_ns_per_step": ns["floor_with_row_phases"],
        "cutter_rows": improved.n_rows,
        "cases": {},
    }
    for name in timed:
        if name.startswith("floor") or name.endswith(MAP_SUFFIX):
            continue
        same_state = "floor_with_row_phases" if name.startswith("improved") else "floor"
        per_round = np.array(seconds[name]) / np.array(seconds["floor"])
        fifths = [
            min(case_part) / min(floor_part)
            for case_part, floor_part in zip(
                np.array_split(seconds[name], 5), np.array_split(seconds["floor"], 5), strict=True
            )
        ]
        label, point, got = reached[name]
        # as the maps run it, the case ends where an early stop ends it: per step of its own
        ns_map = min(seconds[name + MAP_SUFFIX]) / map_steps[name] * 1e9
        results["cases"][name] = {
            "regime": label,
            "point": point,
            "label_reached": got,
            "ns_per_step": ns[name],
            "ratio_to_floor": ns[name] / ns["floor"],
            "ratio_to_floor_median_of_rounds": float(np.median(per_round)),
            "ratio_to_floor_best_of_each_fifth": [float(r) for r in fifths],
            "ratio_to_floor_of_the_same_state": ns[name] / ns[same_state],
            "steps_as_in_the_maps": map_steps[name],
            "ns_per_step_as_in_the_maps": ns_map,
            "ratio_to_floor_as_in_the_maps": ns_map / ns["floor"],
        }
    cases = results["cases"].values()
    results["worst_ratio_to_floor"] = max(c["ratio_to_floor"] for c in cases)
    results["worst_ratio_to_floor_as_in_the_maps"] = max(
        c["ratio_to_floor_as_in_the_maps"] for c in cases
    )
    results["time_share_by_label"] = _time_shares(results["cases"])
    return results


def _time_shares(cases: dict) -> dict:
    """Per model: the share of the Fig. 5 map's kernel time each label takes (estimated)."""
    import xarray as xr

    shares = {}
    for model in REGIMES:
        path = ROOT / "results" / "paper" / f"fig5_{model}.nc"
        if not path.exists():
            continue
        with xr.open_dataset(path) as ds:
            labels, steps = ds.label.values.ravel(), ds.steps.values.ravel()
        cost = {}
        for code, label in enumerate(LABEL_NAMES):
            name = f"{model}/surface" + ("" if label == "stationary" else f"/{label}")
            if name in cases:
                per_step = cases[name]["ns_per_step_as_in_the_maps"]
                cost[label] = float(steps[labels == code].sum()) * per_step
        total = sum(cost.values())
        shares[model] = {label: c / total for label, c in cost.items()} if total else {}
    return shares


def main() -> None:
    results = run()
    print(
        f"floor: {results['floor_ns_per_step']:.0f} ns/step, without feedback "
        f"{results['floor_independent_ns_per_step']:.0f} ns/step ({results['steps']} steps)"
    )
    print(
        f"floor with the improved law's {results['cutter_rows']} row phases: "
        f"{results['floor_with_row_phases_ns_per_step']:.0f} ns/step"
    )
    header = f"{'law/formulation':44s} {'ns/step':>8s} {'× floor':>8s} {'median':>7s}"
    print(header + f" {'× same-state floor':>19s}  best of each fifth of the rounds")
    for name, case in results["cases"].items():
        fifths = " ".join(f"{r:.2f}" for r in case["ratio_to_floor_best_of_each_fifth"])
        print(
            f"{name:44s} {case['ns_per_step']:8.0f} {case['ratio_to_floor']:8.2f} "
            f"{case['ratio_to_floor_median_of_rounds']:7.2f} "
            f"{case['ratio_to_floor_of_the_same_state']:19.2f}  {fifths}"
        )
    print(f"largest ratio to the floor over every regime: {results['worst_ratio_to_floor']:.2f}")
    print("as the maps run each case (early stops on): ns/step and × floor")
    for name, case in results["cases"].items():
        print(
            f"{name:44s} {case['ns_per_step_as_in_the_maps']:8.0f} "
            f"{case['ratio_to_floor_as_in_the_maps']:8.2f}  ({case['steps_as_in_the_maps']} steps)"
        )
    worst = results["worst_ratio_to_floor_as_in_the_maps"]
    print(f"largest ratio to the floor as the maps run the kernel: {worst:.2f}")
    for model, shares in results["time_share_by_label"].items():
        text = ", ".join(f"{label} {share:.0%}" for label, share in shares.items())
        print(f"{model}: estimated share of the Fig. 5 map's kernel time by label: {text}")
    if len(sys.argv) > 1:
        # ``--fresh`` (make bench, whose first step this is) starts the file anew
        write_section(sys.argv[1], "kernel", results, fresh="--fresh" in sys.argv[2:])


if __name__ == "__main__":
    main()
