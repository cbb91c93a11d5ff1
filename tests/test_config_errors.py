"""A configuration that does not compose is one line naming the key, and exit status 2.

Misspelt keys (with the nearest setting named), values of the wrong type, unknown
presets and unknown sections, from the command line (single runs and multiruns, with
Hydra's flags too) and from Python. None of these runs a simulation: each fails at
composition, in seconds.
"""

import subprocess
import sys
import time

import pytest
from hydra.errors import ConfigCompositionException
from omegaconf import OmegaConf

from drillsweep import ParameterError
from drillsweep.config import ConfigurationError, compose_config
from drillsweep.sweep import sweep_map, sweep_spec


def _cli(tmp_path, *arguments):
    start = time.perf_counter()
    done = subprocess.run(
        [sys.executable, "-m", "drillsweep", *arguments, f"output.run_dir={tmp_path}/runs"],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=tmp_path,
    )
    return done, time.perf_counter() - start


NOT_A_SETTING = [
    (["solver.dtt=1e-3"], "solver.dtt is not a setting; did you mean solver.dt?"),
    (["+solver.dtt=1e-3"], "solver.dtt is not a setting; did you mean solver.dt?"),
    (["grid.n_omega=3"], "grid.n_omega is not a setting; did you mean grid.n_omega0?"),
    (["check.label=all"], "check.label is not a setting; did you mean check.labels?"),
    (["solver.bounce=0.1"], "did you mean solver.bounce_tolerance?"),
    (["dt=1e-3"], "dt is not a setting; did you mean solver.dt?"),
    (["solver.n_rows=3"], "solver.n_rows is not a setting; did you mean model.n_rows?"),
    (["+model.n_row=3"], "model.n_row is not a setting; did you mean model.n_rows?"),
    (["model=original", "model.n_rows=3"], "model.n_rows is not a setting of model=original"),
    (["foo=1"], "foo is not a setting; the sections: axes, check, drillstring, grid,"),
]
OTHER_ERRORS = [
    (["solver.dt=abc"], "solver.dt = 'abc' is invalid: allowed a real number"),
    (["drillstring.n_blades=2.5"], "drillstring.n_blades = 2.5 is invalid: allowed an integer"),
    (["solver.early_stop=maybe"], "solver.early_stop = 'maybe' is invalid: allowed true or"),
    (["model=foo"], "model = 'foo' is invalid: allowed a preset: improved, original"),
    (["model=imprved"], "allowed a preset: improved, original; did you mean model=improved?"),
    (["grid=big"], "grid = 'big' is invalid: allowed a preset: default, fig5, quick, wob_rpm"),
    (["solver.dt"], "Error parsing override 'solver.dt'"),
]


@pytest.mark.parametrize(("arguments", "message"), NOT_A_SETTING + OTHER_ERRORS)
def test_a_configuration_that_does_not_compose_is_one_line_and_status_2(
    tmp_path, arguments, message
):
    done, seconds = _cli(tmp_path, *arguments)
    assert done.returncode == 2, done.stderr
    lines = [line for line in done.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("drillsweep: invalid configuration: ")
    assert message in lines[0]
    assert "HYDRA_FULL_ERROR" not in done.stderr and "Traceback" not in done.stderr
    assert seconds < 30
    assert not list(tmp_path.glob("runs/*"))  # nothing was started


@pytest.mark.parametrize(
    ("arguments", "message"),
    [
        (["-m", "solver.dtt=1e-3,5e-4"], "solver.dtt is not a setting; did you mean solver.dt?"),
        (["--multirun", "model=original,foo"], "model = 'foo' is invalid: allowed a preset"),
        (["-m", "model=original,improved", "solver.dt=1e-3,abc"], "solver.dt = 'abc'"),
        (["-m", "model=improved,original", "model.n_rows=3"], "model.n_rows is not a setting"),
        # a larger multirun is checked on jobs that take every swept key's values in turn
        (["-m", "solver.kick=range(1,100)", "grid.n_nu=5,x"], "grid.n_nu = 'x' is invalid"),
        (["--cfg", "job", "solver.dtt=1"], "solver.dtt is not a setting; did you mean solver.dt?"),
        (["solver.dtt=1", "hydra.job.chdir=false"], "did you mean solver.dt?"),
    ],
)
def test_multiruns_and_hydras_flags_are_checked_before_any_job(tmp_path, arguments, message):
    done, seconds = _cli(tmp_path, *arguments)
    assert done.returncode == 2, done.stderr
    lines = [line for line in done.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("drillsweep: invalid configuration: ")
    assert message in lines[0]
    assert seconds < 30
    assert not list(tmp_path.glob("runs/*"))


def test_a_configuration_error_is_a_parameter_error_and_hydras_composition_error():
    with pytest.raises(ConfigurationError) as caught:
        compose_config("solver.dtt=1e-3")
    assert isinstance(caught.value, ParameterError)
    assert isinstance(caught.value, ConfigCompositionException)
    assert str(caught.value) == "solver.dtt is not a setting; did you mean solver.dt?"
    assert caught.value.field == "solver.dtt"


def test_a_key_added_with_plus_is_refused_from_python_too():
    with pytest.raises(ConfigurationError, match="did you mean solver.dt"):
        sweep_map("grid=quick", "+solver.dtt=1e-3")
    # a config composed elsewhere (Hydra's own main) is checked by sweep_spec
    cfg = compose_config("grid=quick")
    OmegaConf.update(cfg, "solver.dtt", 1e-3, force_add=True)  # as Hydra adds +solver.dtt
    with pytest.raises(ConfigurationError, match="did you mean solver.dt"):
        sweep_spec(cfg)


def test_the_convergence_command_refuses_a_misspelt_override_before_any_sweep(tmp_path):
    done = subprocess.run(
        [
            sys.executable,
            "-m",
            "drillsweep",
            "convergence",
            "--maps",
            str(tmp_path),
            "solver.dtt=1",
        ],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=tmp_path,
    )
    assert done.returncode == 2
    assert done.stderr.strip() == (
        "drillsweep: invalid input: solver.dtt is not a setting; did you mean solver.dt?"
    )
    assert "sweeping" not in done.stdout and not list(tmp_path.iterdir())
