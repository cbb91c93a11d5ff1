"""``python -m drillsweep``: the command line of ``drillsweep/cli/main.py``."""

from .cli.main import main

if __name__ == "__main__":
    main()
