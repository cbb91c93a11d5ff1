"""The example notebook runs from top to bottom and draws its figures."""

from pathlib import Path

import jupytext
import pytest
from nbclient import NotebookClient

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


@pytest.mark.parametrize("name", sorted(p.name for p in EXAMPLES.glob("*.md")))
def test_the_example_notebook_executes_and_draws_its_figures(name, tmp_path, monkeypatch):
    monkeypatch.setenv("DRILLSWEEP_FIGURES", str(tmp_path / "figures"))
    notebook = jupytext.read(EXAMPLES / name)
    NotebookClient(
        notebook, timeout=600, kernel_name="python3", resources={"metadata": {"path": tmp_path}}
    ).execute()
    errors = [
        output
        for cell in notebook.cells
        if cell.cell_type == "code"
        for output in cell.get("outputs", [])
        if output.get("output_type") == "error"
    ]
    assert errors == []
    figures = sorted(p.name for p in (tmp_path / "figures").glob("*.png"))
    assert figures == ["example_map.png", "example_models.png", "example_run.png"]
