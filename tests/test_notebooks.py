"""Every notebook in notebooks/ runs top to bottom (shortened), each in its own kernel."""

import shutil
from pathlib import Path

import nbclient
import nbformat
import pytest

NOTEBOOKS = sorted((Path(__file__).resolve().parent.parent / "notebooks").glob("*.ipynb"))


def test_there_are_notebooks():
    """The notebooks the README links exist."""
    names = {p.name for p in NOTEBOOKS}
    assert {"01_build_and_simulate.ipynb", "02_linearized_stability.ipynb",
            "03_paper_experiments.ipynb", "04_robustness_envelopes.ipynb",
            "05_bring_your_own_stabilizer.ipynb"} <= names


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_notebook_executes(path, tmp_path, monkeypatch):
    """The notebook executes without error in a fresh kernel with shortened runs, and its
    committed copy carries no outputs.
    """
    nb = nbformat.read(path, as_version=4)
    for cell in nb.cells:
        if cell.cell_type == "code":
            assert not cell.get("outputs") and cell.get("execution_count") is None
    monkeypatch.setenv("COMAN_DRAKE_NOTEBOOK_TEST", "1")
    for module in path.parent.glob("*.py"):  # the modules beside the notebooks (their cwd here)
        shutil.copy(module, tmp_path / module.name)
    client = nbclient.NotebookClient(nb, timeout=600, kernel_name="python3",
                                     resources={"metadata": {"path": str(tmp_path)}})
    client.execute()
    produced = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])]
    assert not [o for o in produced if o.get("output_type") == "error"]
    assert any("image/png" in o.get("data", {}) for o in produced)  # a figure was shown
