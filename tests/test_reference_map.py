"""The kernel's speed-ups leave the labels of a reference map unchanged.

``tests/data/reference_labels.csv`` holds 133 cells of the Fig. 5 maps of both models,
labelled by the kernel as it was before any speed-up (no reference counting in the
step loop, fewer divisions), and drawn again by the kernel of the day where the physics
changed (the file's header says when): every label that occurs, inside its region and on its
boundary, at cells whose label the numerics determine (unchanged at half the step and
under a 1e-9 change of the kick; the file's header says how they were drawn). A faster
kernel has to give the same label at every one of them with the default solver options.
Cells whose label flips under a perturbation of round-off size cannot be asked to keep
it under a change of round-off, so they are not in the reference.
"""

import csv
from pathlib import Path

import pytest
import xarray as xr

from drillsweep.checks import UNDETERMINED
from drillsweep.laws import make_law
from drillsweep.outputs import LABEL_NAMES
from drillsweep.solver import Simulator

REFERENCE = Path(__file__).resolve().parent / "data" / "reference_labels.csv"
PAPER = Path(__file__).resolve().parent.parent / "results" / "paper"


def _cells():
    with REFERENCE.open() as f:
        lines = [line for line in f if not line.startswith("#")]
    return [
        (row["model"], float(row["omega0"]), float(row["nu"]), int(row["label"]))
        for row in csv.DictReader(lines)
    ]


CELLS = _cells()
MODELS = ("original", "improved")
STATIONARY, FAILED = LABEL_NAMES.index("stationary"), LABEL_NAMES.index("failed")


def test_reference_covers_the_outcomes_and_agrees_with_the_committed_maps():
    # original: every label (one of the map's 10 cells of stick-slip alone keeps its
    # label at dt/2 and under both kicks); improved (outside its chaotic band ω0 < 2):
    # stationary and oscillating. A guard on the data: a reference pruned to the easy
    # cells would let every speed-up through
    labels = {model: {label for m, *_, label in CELLS if m == model} for model in MODELS}
    assert labels == {"original": {0, 1, 2, 3, 4}, "improved": {0, 1}}
    assert len(CELLS) == 133
    # a sync check: the reference was drawn from the committed Fig. 5 maps
    # (tests/data/draw_reference_cells.py); after a `make paper` that moves one of its
    # labels, the reference must be drawn again before it can stand for those maps
    differing = []
    for model in MODELS:
        with xr.open_dataset(PAPER / f"fig5_{model}.nc") as ds:
            for m, omega0, nu, expected in CELLS:
                if m != model:
                    continue
                cell = ds.sel(omega0=omega0, nu=nu, method="nearest")
                assert float(cell.omega0) == pytest.approx(omega0, abs=1e-12)
                assert float(cell.nu) == pytest.approx(nu, abs=1e-12)
                if int(cell.label) != expected:
                    differing.append((model, omega0, nu, expected, int(cell.label)))
    assert differing == []


@pytest.mark.parametrize("model", MODELS)
def test_labels_of_the_reference_map_are_unchanged(model):
    """A regression test: the kernel of the day against the labels the reference run
    gave (drawn again whenever the physics changed; the file's header says when), exactly
    where the committed map's label check calls the cell determined; 42 of the original
    model's cells, in the stick band, were drawn by the weaker test of the file's header
    and are undetermined there, and keep only a motion of their kind (not stationary)."""
    simulator = Simulator(law=make_law(model))
    changed, exact = [], 0
    with xr.open_dataset(PAPER / f"fig5_{model}.nc") as ds:
        for m, omega0, nu, expected in CELLS:
            if m != model:
                continue
            got = simulator.run(omega0, nu).label
            cell = ds.sel(omega0=omega0, nu=nu, method="nearest")
            if int(cell.determined) != UNDETERMINED:
                exact += 1
                if got != expected:
                    changed.append((omega0, nu, LABEL_NAMES[expected], LABEL_NAMES[got]))
            elif got in (STATIONARY, FAILED):
                # a cell the committed map's label check calls undetermined (the stick
                # band's chaotic motions): which of its motions the window shows changes
                # with rounding, so only that it is one of them is asked of it
                changed.append((omega0, nu, LABEL_NAMES[expected], LABEL_NAMES[got]))
    assert changed == []
    # the cells the committed maps call determined: compared exactly
    assert exact == {"original": 43, "improved": 48}[model]
