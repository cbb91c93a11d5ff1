"""The kernel's speed-ups leave the labels of a reference map unchanged.

``tests/data/reference_labels.csv`` holds 132 cells of the Fig. 5 maps of both models,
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

from drillsweep.laws import make_law
from drillsweep.outputs import LABEL_NAMES
from drillsweep.solver import Simulator

REFERENCE = Path(__file__).resolve().parent / "data" / "reference_labels.csv"


def _cells():
    with REFERENCE.open() as f:
        lines = [line for line in f if not line.startswith("#")]
    return [
        (row["model"], float(row["omega0"]), float(row["nu"]), int(row["label"]))
        for row in csv.DictReader(lines)
    ]


CELLS = _cells()
MODELS = ("original", "improved")


def test_reference_covers_the_outcomes_the_numerics_determine():
    # original: stationary, oscillating, bit-bounce, stick-slip with bounce (none of the
    # map's 13 cells of stick-slip alone keeps its label at dt/2); improved (outside its
    # chaotic band ω0 < 2): stationary and oscillating
    labels = {model: {label for m, *_, label in CELLS if m == model} for model in MODELS}
    assert labels == {"original": {0, 1, 3, 4}, "improved": {0, 1}}
    assert len(CELLS) == 132


@pytest.mark.parametrize("model", MODELS)
def test_labels_of_the_reference_map_are_unchanged(model):
    simulator = Simulator(law=make_law(model))
    changed = []
    for m, omega0, nu, expected in CELLS:
        if m != model:
            continue
        got = simulator.run(omega0, nu).label
        if got != expected:
            changed.append((omega0, nu, LABEL_NAMES[expected], LABEL_NAMES[got]))
    assert changed == []
