# drillsweep: every target that needs the environment depends on `install`,
# so each of them works as the first command typed on a fresh machine.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed
BENCH_STAMP := $(VENV)/.installed-bench

.DEFAULT_GOAL := help
.PHONY: help install test test-slow test-all lint sweep linear convergence paper bench examples clean

help: ## list the targets
	@grep -E '^[a-zA-Z_-]+:.*## ' $(MAKEFILE_LIST) | \
	  awk 'BEGIN {FS = ":.*## "}; {printf "  \033[36m%-10s\033[0m %s\n", $$1, $$2}'

install: $(STAMP) ## create .venv with drillsweep and its dev tools (only when missing or stale)

$(STAMP): pyproject.toml
	@test -x $(PY) || $(PYTHON) -c 'import sys; sys.exit(sys.version_info < (3, 10))' || \
	  { echo "drillsweep needs Python >= 3.10 as $(PYTHON) (make PYTHON=/path/to/python3.x ...)"; exit 1; }
	@test -x $(PY) || $(PYTHON) -c 'import ensurepip' 2>/dev/null || \
	  { echo "$(PYTHON) cannot create a virtual environment (no ensurepip): install your"; \
	    echo "distribution's venv package for it (Debian/Ubuntu: python3-venv) and run make again"; exit 1; }
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet --quiet -e '.[dev]'
	touch $(STAMP)

# the tests on both cores (pytest-xdist), a test file to a worker: a file's tests share
# its fixtures and kernels. The fast tier compiles four kernels (each law's default, and
# the original law's delay formulation and RK4 coarse steps); a test that compiles another
# one, or runs for minutes, is marked slow
PYTEST := $(PY) -m pytest -q -n 2 --dist loadfile

test: install ## the fast tests, those not marked slow (2-4 min)
	$(PYTEST) -m "not slow"

test-slow: install ## the tests marked slow: other kernels, long runs and searches
	$(PYTEST) -m slow

test-all: install ## every test, both tiers in one run
	$(PYTEST)

lint: install ## check style with ruff
	$(VENV)/bin/ruff check drillsweep tests benchmarks
	$(VENV)/bin/ruff format --check drillsweep tests benchmarks

sweep: install ## default maps of both models, in the ω0–ν and the driller's plane, into results/sweep/ (untracked), and their figure
	$(PY) -m drillsweep compile original improved
	$(PY) -m drillsweep -m model=original,improved
	$(PY) -m drillsweep -m model=original,improved grid=wob_rpm 'output.path=results/sweep/wob_rpm_$${model.name}.nc'
	$(PY) -m drillsweep plot results/sweep/fig5_default results/sweep/map_original.nc results/sweep/map_improved.nc results/sweep/wob_rpm_original.nc results/sweep/wob_rpm_improved.nc

linear: install ## linear-stability map of the original model (200 x 200, seconds)
	$(PY) -m drillsweep linear

examples: install ## run examples/quickstart.md, its figures into docs/figures/
	DRILLSWEEP_FIGURES=docs/figures $(PY) -c "import jupytext, nbclient; nb = jupytext.read('examples/quickstart.md'); nbclient.NotebookClient(nb, timeout=600, kernel_name='python3').execute()"

convergence: install ## maps of both models at dt .. dt/8 (60 x 60), compared per band: results/convergence.json (about 4 min)
	$(PY) -m drillsweep convergence
	$(PY) -m drillsweep convergence --statistics --output results/convergence_statistics.json

paper: install ## reproduce the paper into results/paper/ (Fig. 5 at 200 x 200, then with the stick band's stage: about 40 min)
	$(PY) -m drillsweep -m +experiment=fig5 model=original,improved check.labels=all
	$(PY) -m drillsweep -m +experiment=fig5_half_step model=original,improved check.labels=off output.run_dir=results/sweep/runs/check-half-step
	$(PY) -m drillsweep -m +experiment=fig5_stick_band model=original,improved
	$(PY) -m drillsweep.cli.paper

# the peer solver of the benchmarks (jitcdde, compiles C with the system's compiler)
$(BENCH_STAMP): $(STAMP)
	$(PY) -m pip install --quiet --quiet -e '.[dev,bench]'
	touch $(BENCH_STAMP)

# BASELINE=DIR: a checkout of other code (git worktree add DIR REV) whose kernels the
# compile section times in the same run
bench: $(BENCH_STAMP) ## run the benchmarks (about 15 min), write results/bench.json and results/peer_work_precision.png
	$(PY) benchmarks/kernel_floor.py results/bench.json --fresh
	$(PY) benchmarks/compile_time.py results/bench.json $(if $(BASELINE),--baseline $(BASELINE) --rounds 3)
	$(PY) benchmarks/peer_jitcdde.py results/bench.json
	$(PY) benchmarks/coarse_steps.py results/bench.json
	$(PY) benchmarks/sweep_scaling.py results/bench.json
	$(PY) benchmarks/sweep_growth.py results/bench.json
	$(PY) benchmarks/headline.py results/bench.json
	$(PY) benchmarks/stick_band.py results/bench.json
	$(PY) benchmarks/refinement.py results/bench.json
	$(PY) benchmarks/early_stop.py results/bench.json

clean: ## remove the environment and caches
	rm -rf $(VENV) .pytest_cache
