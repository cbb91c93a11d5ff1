"""Draw the reference cells of one model for ``tests/test_reference_map.py`` (on purpose only).

    python tests/data/draw_reference_cells.py improved 2.0
    python tests/data/draw_reference_cells.py original 0.0

Reads ``results/paper/fig5_<model>.nc`` and ``fig5_<model>_half_step.nc`` (``make paper``)
and rewrites that model's rows of ``reference_labels.csv``: per label, up to 12 cells
inside its region and 12 on its boundary (a neighbour has another label), drawn at random
(seed 0) from the cells at ω0 >= the given bound whose label the numerics determine:
the same at dt/2 and under a relative change of the kick by +1e-9 and by -1e-9.
"""

import csv
import sys
from pathlib import Path

import numpy as np
import xarray as xr

from drillsweep.checks import has_other_neighbour
from drillsweep.laws import make_law
from drillsweep.solver import Simulator, SolverOptions

HERE = Path(__file__).resolve().parent
PER_GROUP = 12


def draw(model: str, omega0_min: float) -> list[dict]:
    full = xr.open_dataset(f"results/paper/fig5_{model}.nc")
    half = xr.open_dataset(f"results/paper/fig5_{model}_half_step.nc")
    label = full.label.values
    settled = (label == half.label.values) & (full.omega0.values[None, :] >= omega0_min)
    edge = has_other_neighbour(label)
    law = make_law(model)
    runs = {
        kick: Simulator(law=law, options=SolverOptions(kick=kick))
        for kick in (1.1 * (1 + 1e-9), 1.1 * (1 - 1e-9))
    }
    rng = np.random.default_rng(0)
    rows = []
    for code in np.unique(label[settled]):
        for on_edge in (False, True):
            candidates = np.argwhere(settled & (label == code) & (edge == on_edge))
            rng.shuffle(candidates)
            chosen = 0
            for i, j in candidates:
                if chosen == PER_GROUP:
                    break
                w, v = float(full.omega0[j]), float(full.nu[i])
                if all(sim.run(w, v).label == code for sim in runs.values()):
                    rows.append(
                        {"model": model, "omega0": w, "nu": v, "label": int(code),
                         "boundary": int(on_edge)}
                    )  # fmt: skip
                    chosen += 1
    return rows


def main() -> None:
    model, omega0_min = sys.argv[1], float(sys.argv[2])
    path = HERE / "reference_labels.csv"
    lines = path.read_text().splitlines()
    header = [line for line in lines if line.startswith("#")]
    kept = [row for row in csv.DictReader(line for line in lines if not line.startswith("#"))
            if row["model"] != model]  # fmt: skip
    rows = kept + draw(model, omega0_min)
    with path.open("w", newline="") as f:
        f.write("\n".join(header) + "\n")
        writer = csv.DictWriter(
            f, fieldnames=["model", "omega0", "nu", "label", "boundary"], lineterminator="\n"
        )
        writer.writeheader()
        writer.writerows(rows)
    print(f"{len(rows)} cells, {sum(r['model'] == model for r in rows)} of the {model} model")


if __name__ == "__main__":
    main()
