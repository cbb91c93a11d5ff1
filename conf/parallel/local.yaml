# joblib's process workers on this machine: the defaults of ParallelConfig
# (drillsweep/config.py; parallel.n_jobs workers, parallel.tile_size points per task,
# tiles that interleave the plane so that costs even out), not restated here.
defaults:
  - parallel_schema
