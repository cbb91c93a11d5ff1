"""``python -m drillsweep [overrides]``: one sweep configured by Hydra.

Examples::

    python -m drillsweep                                  # default grid, improved model
    python -m drillsweep grid.n_omega0=200 model=original
    python -m drillsweep -m model=original,improved       # both models (Hydra multirun)
    python -m drillsweep parallel=dask parallel.address=tcp://HOST:PORT
"""

import sys

import hydra
from omegaconf import DictConfig

from ..config import CONFIG_DIR
from ..validation import ParameterError


@hydra.main(config_path=str(CONFIG_DIR), config_name="config", version_base=None)
def main(cfg: DictConfig) -> None:
    from ..sweep import SweepError, run

    try:
        stability_map, summary, spec = run(cfg)
    except ParameterError as error:
        print(f"drillsweep: invalid configuration: {error}", file=sys.stderr)
        sys.exit(2)
    except SweepError as error:
        print(f"drillsweep: {error}", file=sys.stderr)
        sys.exit(1)
    except KeyboardInterrupt:
        print(
            "drillsweep: interrupted; every finished tile is saved, run the same command "
            "again to resume",
            file=sys.stderr,
        )
        sys.exit(130)
    print(summary)
    print(f"map written to {spec.output_path} (tiles in {spec.run_dir})")


if __name__ == "__main__":
    main()
