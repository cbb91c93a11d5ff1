"""The numerics: the parts a kernel is assembled from, and the assembly.

``layout.py`` (the arrays the kernel reads and writes), ``delay.py`` and ``surface.py``
(the two depth-of-cut formulations), ``linear_acceleration.py`` and ``rk4.py`` (the two
integrators), ``contacts.py`` (torsional stick and axial rest), ``statistics.py`` (window
statistics and early stop), and ``kernel.py``, which assembles a kernel from a bit-rock
law (``drillsweep/laws/``), an integrator and a formulation, compiles and caches it.
"""
