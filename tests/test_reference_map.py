"""The kernel's speed-ups leave the labels of a reference map unchanged.

``tests/data/reference_labels.csv`` holds 180 cells of the Fig. 5 maps of both models,
labelled by the kernel as it was before any speed-up (early stop of settled
oscillations, fewer divisions in the step): every label that occurs, inside its region
and on its boundary. A faster kernel has to give the same label at every one of them
with the default solver options.
"""

import csv
from pathlib import Path

import pytest

from drillsweep.bitrock import BitRockLaw
from drillsweep.labels import LABEL_NAMES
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


def test_reference_covers_every_outcome_of_both_models():
    # stationary, oscillating, stick-slip and stick-slip with bounce in both models,
    # bit-bounce alone where it occurs (the improved model)
    for model in ("original", "improved"):
        labels = {label for m, *_, label in CELLS if m == model}
        assert {0, 1, 2, 4} <= labels
    assert len(CELLS) == 180


@pytest.mark.parametrize("model", ["original", "improved"])
def test_labels_of_the_reference_map_are_unchanged(model):
    simulator = Simulator(law=BitRockLaw(model=model))
    changed = []
    for m, omega0, nu, expected in CELLS:
        if m != model:
            continue
        got = simulator.run(omega0, nu).label
        if got != expected:
            changed.append((omega0, nu, LABEL_NAMES[expected], LABEL_NAMES[got]))
    assert changed == []
