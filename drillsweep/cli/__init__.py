"""Every command line of drillsweep, and nothing else: the library never imports this.

* ``python -m drillsweep [overrides]`` (``cli/sweep.py``): one sweep configured by Hydra;
* ``python -m drillsweep.cli.plot OUT MAP.nc [MAP.nc ...]``: Fig. 5 from saved maps;
* ``python -m drillsweep.cli.linear``: the linear-stability map of the original model;
* ``python -m drillsweep.cli.paper``: the reproduction of the paper (``make paper``).
"""
