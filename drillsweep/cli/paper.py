"""``python -m drillsweep.cli.paper``: reproduce the paper into ``results/paper/``."""

from ..paper import reproduce


def main() -> None:
    reproduce()


if __name__ == "__main__":
    main()
