"""The version of drillsweep, in a module of its own.

Modules of the package import it from here, never from the package root: the root
imports the accessor of maps, which imports ``maps``, so a module that read the root's
``__version__`` would take part in an import cycle through ``drillsweep/__init__.py``.
"""

__version__ = "0.1.0"
