"""The one table of outputs, and every reader of it, agree.

Metrics: each has a unit and a long name, the kernel writes each one (its layout has an
index for every metric, and a run fills every entry), ``simulate()`` reports each with
its unit, and every map variable carries the unit of its metric. Labels: each has a
colour, the plots use those colours, and the map's flag attributes list every label.
"""

import numpy as np
from matplotlib.colors import to_hex

from drillsweep import simulate
from drillsweep.labels import cf_attributes
from drillsweep.numerics import layout
from drillsweep.outputs import (
    HALF_RANGES,
    LABEL_COLOURS,
    LABEL_NAMES,
    LABELS,
    METRIC_INDEX,
    METRICS,
    N_METRICS,
    RENAMED,
    STATUS_NAMES,
)
from drillsweep.plots import plot_map
from drillsweep.solver import Simulator


def test_every_metric_has_a_unit_a_long_name_and_a_unique_name():
    assert len({m.name for m in METRICS}) == N_METRICS
    for metric in METRICS:
        assert metric.unit and metric.long_name, metric.name


def test_the_kernel_layout_has_an_index_for_every_metric():
    indices = {getattr(layout, name) for name in dir(layout) if name.startswith("M_")}
    assert indices == set(range(N_METRICS))


def test_a_run_writes_every_metric_and_simulate_names_each_with_its_unit():
    # the kernel itself, on metrics that start as NaN: every entry must be written
    simulator = Simulator()
    simulator.compile()
    par, opt, nodes, _ = simulator._pack(6.0, 1.0)
    simulator._surface = np.empty(nodes)
    metrics = np.full(N_METRICS, np.nan)
    assert simulator._kernel(*simulator._arguments(par, opt, metrics)) == layout.OK
    assert np.all(np.isfinite(metrics)), [
        m.name for m, v in zip(METRICS, metrics, strict=True) if not np.isfinite(v)
    ]
    run = simulate(6.0, 1.0, duration=12.0, window=5.0)
    for metric in METRICS:
        assert metric.name in run.attrs
        assert f"{metric.name} [{metric.unit}]" in run.attrs["metric_units"]


def test_every_label_has_a_colour_and_the_flags_list_every_label():
    assert len({to_hex(label.colour) for label in LABELS}) == len(LABELS)  # distinct colours
    for label in LABELS:
        assert label.definition
    attrs = cf_attributes()
    assert attrs["flag_meanings"].split() == list(LABEL_NAMES)
    assert list(attrs["flag_values"]) == list(range(len(LABEL_NAMES)))
    assert STATUS_NAMES[layout.OK] == "ok"


def test_map_variables_come_from_metrics_and_carry_their_units(serial_map):
    serial_map, _ = serial_map
    for metric in METRICS:
        if metric.map_variable:
            assert serial_map[metric.name].attrs["units"] == metric.unit
    for name, (metric_name, _) in RENAMED.items():
        assert serial_map[name].attrs["units"] == METRICS[METRIC_INDEX[metric_name]].unit
    for name, top, bottom, unit, _ in HALF_RANGES:
        assert serial_map[name].attrs["units"] == unit
        assert METRICS[METRIC_INDEX[top]].unit == METRICS[METRIC_INDEX[bottom]].unit == unit
    for name in serial_map.data_vars:
        assert "long_name" in serial_map[name].attrs, name


def test_plot_map_draws_each_label_in_the_colour_of_the_table(serial_map):
    serial_map, _ = serial_map
    ax = plot_map(serial_map)
    mesh = ax.collections[0]
    colours = [to_hex(c) for c in mesh.cmap(np.arange(len(LABEL_NAMES)))]
    assert colours == [to_hex(LABEL_COLOURS[name]) for name in LABEL_NAMES]
    legend = {t.get_text() for t in ax.get_legend().get_texts()}
    present = {LABEL_NAMES[c].replace("_", " ") for c in np.unique(serial_map.label.values)}
    assert present <= legend
