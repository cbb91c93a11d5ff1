# The same tiles through joblib's Dask backend: a LocalCluster of parallel.n_jobs
# workers, or an existing scheduler with parallel.address=tcp://HOST:PORT (n_jobs is
# then ignored). The other settings are ParallelConfig's defaults (drillsweep/config.py).
defaults:
  - parallel_schema

backend: dask
