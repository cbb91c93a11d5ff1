"""The sweep scheduler, one module a stage along the data path.

A sweep's points are the plane of ``grid`` (ω0–ν, or the driller's weight on bit × rpm)
for every combination of the values of its parameter axes (``axes``), each such slice
with a physics of its own. The data flow through these modules, each importing only
those above it in this list (``tests/test_architecture.py`` holds them to it):

- ``physics``: drill string, law and solver of a slice, and their fingerprint;
- ``spec``: ``SweepSpec``, the validated sweep;
- ``plan``: the points dealt into tiles, and the memory the grid needs;
- ``configure``: configuration → ``SweepSpec``, every setting and the whole sweep
  (its points, its buffers, its results and map) checked before any work;
- ``tasks``: what a worker runs on a tile, handed back as a ``storage.TileResult``;
- ``executors``: where tiles run (loky's process pools, or Dask through joblib), and
  SIGTERM as an interrupt;
- ``summary``: ``SweepSummary``, what a sweep did;
- ``labelling``: labels of ``storage.SweepResults``, slice by slice;
- ``rundir``: the run directory of a sweep's tiles;
- ``runner``: the run of the tiles, each saved as it returns, resumed from saved ones
  (``execute``);
- ``refinement``: adaptive refinement's rounds of runs (``execute_refined``);
- ``stick_band``: the stick band's statistical stage and its map variables;
- ``check``: the label check, reruns and stage, to a ``determined`` code per cell;
- ``theory``: the linear theory's growth rate over the sweep's points;
- ``assemble``: the map as an ``xarray.Dataset``;
- ``pipeline``: all of it from a configuration to a written map (``run``,
  ``sweep_map``).
"""

from .assemble import build_map
from .check import check_labels, check_specs
from .configure import check_output_path, sweep_spec
from .executors import terminate_as_interrupt
from .labelling import label_points
from .physics import NUMERICS_DIGEST, Physics
from .pipeline import run, sweep_map
from .plan import plan_slice_tiles, plan_tiles
from .refinement import execute_refined
from .runner import SweepError, execute
from .spec import SweepSpec
from .stick_band import StageResult, stick_band_stage
from .summary import SweepSummary, label_counts
from .tasks import compute_host, prepare_kernel, run_tile

STAGES = (
    "physics",
    "spec",
    "plan",
    "configure",
    "tasks",
    "executors",
    "summary",
    "labelling",
    "rundir",
    "runner",
    "refinement",
    "stick_band",
    "check",
    "theory",
    "assemble",
    "pipeline",
)

__all__ = [
    "NUMERICS_DIGEST",
    "STAGES",
    "Physics",
    "StageResult",
    "SweepError",
    "SweepSpec",
    "SweepSummary",
    "build_map",
    "check_labels",
    "check_output_path",
    "check_specs",
    "compute_host",
    "execute",
    "execute_refined",
    "label_counts",
    "label_points",
    "plan_slice_tiles",
    "plan_tiles",
    "prepare_kernel",
    "run",
    "run_tile",
    "stick_band_stage",
    "sweep_map",
    "sweep_spec",
    "terminate_as_interrupt",
]
