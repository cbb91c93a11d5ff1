# drillsweep: top-level configuration. Each group is a folder of conf/; override any key
# on the command line, e.g. `python -m drillsweep grid.n_omega0=200 model=original`.
# The defaults of every setting are the schemas' (drillsweep/config.py, which mirrors
# DrillString, SolverOptions and the laws): no file of conf/ restates one, a preset sets
# only what differs. `python -m drillsweep --cfg job [OVERRIDES]` prints them all.
defaults:
  - config_schema
  - model: improved
  - drillstring: table1
  - grid: default
  - solver: default
  - parallel: local
  - _self_
  # Hydra writes no log files and no outputs/ folders of its own: the sweep writes its
  # log beside its map (output.path with the suffix .log)
  - override hydra/job_logging: none
  - override hydra/hydra_logging: none

# check (CheckConfig): the determined flag of every cell: the same label at dt/2 and with
# the kick changed by check.kick_perturbation (relative)? check.labels=all: check every
# cell; candidates: only the cells whose label could change (drillsweep/checks.py); off:
# no flag. A cell that does not settle must also keep its amplitudes (relative) and
# stick, rest and bounce fractions (of the window) within check.amplitude_tolerance and
# check.fraction_tolerance.
#
# output (OutputConfig): output.path, the NetCDF map written at the end; output.run_dir,
# the finished tiles, kept for resuming; output.overwrite, replace an existing file that
# is not a drillsweep map.

hydra:
  output_subdir: null
  job:
    chdir: false
  run:
    dir: .
  sweep:
    dir: ${output.run_dir}   # where a multirun's multirun.yaml goes, beside the tiles
    subdir: .
