"""``ds.drill``: the verbs of a drillsweep map, where the map already is.

After ``import drillsweep``, every Dataset has the accessor::

    ds = xr.open_dataset("results/sweep/map_original.nc")
    ds.drill.plot()          # one colour per label, legend outside, stationary boundary
    ds.drill.boundary()      # the stationary boundary: a list of (k, 2) arrays of (ω0, ν)
    ds.drill.summary()       # model, grid, counts per label, boundary, provenance
    ds.drill.label_names()   # the labels as names (strings), same dims

``ds.label.plot()`` is xarray's own, which draws the integer codes on a continuous
scale; the codes' names are in ``ds.label.attrs["flag_meanings"]``.
"""

import numpy as np
import xarray as xr


@xr.register_dataset_accessor("drill")
class DrillAccessor:
    """Plots and summaries of a drillsweep map (see the module docstring)."""

    def __init__(self, dataset: xr.Dataset):
        self._ds = dataset

    def plot(self, ax=None, **options):
        """``plots.plot_map`` of this map; returns the axes."""
        from .plots import plot_map

        return plot_map(self._ds, ax, **options)

    def boundary(self) -> list:
        """``maps.stationary_boundary`` of this map."""
        from .maps import stationary_boundary

        return stationary_boundary(self._ds)

    def summary(self) -> str:
        """``maps.summarize`` of this map."""
        from .maps import summarize

        return summarize(self._ds)

    def label_names(self) -> xr.DataArray:
        """The label of every cell as its name."""
        names = np.array(self._ds["label"].attrs["flag_meanings"].split())
        return xr.apply_ufunc(lambda codes: names[codes.astype(int)], self._ds["label"])
