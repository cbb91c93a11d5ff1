"""``python -m drillsweep``: the sweep command (``drillsweep/cli/sweep.py``)."""

from .cli.sweep import main

if __name__ == "__main__":
    main()
