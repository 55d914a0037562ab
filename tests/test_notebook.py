"""docs/examples/quickstart.ipynb runs from top to bottom (nbclient, a fresh kernel of this
interpreter, working directory a temporary folder) so the example cannot rot."""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

NOTEBOOK = Path(__file__).resolve().parent.parent / "docs" / "examples" / "quickstart.ipynb"


def _kernel_for_this_interpreter(tmp: Path, monkeypatch: pytest.MonkeyPatch) -> str:
    """A kernel spec that runs sys.executable (not whatever 'python3' kernel the machine has),
    with the test's sys.path entries absolute so that the kernel imports the same rustdrops."""
    name = "rustdrops-test"
    spec = tmp / "jupyter" / "kernels" / name
    spec.mkdir(parents=True)
    (spec / "kernel.json").write_text(json.dumps({
        "argv": [sys.executable, "-m", "ipykernel_launcher", "-f", "{connection_file}"],
        "display_name": name, "language": "python"}))
    monkeypatch.setenv("JUPYTER_PATH", str(tmp / "jupyter"))
    path = [str(Path(p).resolve()) for p in os.environ.get("PYTHONPATH", "").split(os.pathsep)
            if p]
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join(path))
    # figures come back as image/png outputs (even where MPLBACKEND is set to Agg)
    monkeypatch.setenv("MPLBACKEND", "module://matplotlib_inline.backend_inline")
    return name


def test_quickstart_notebook_runs(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    nb = nbformat.read(NOTEBOOK, as_version=4)
    kernel = _kernel_for_this_interpreter(tmp_path, monkeypatch)
    work = tmp_path / "work"
    work.mkdir()
    NotebookClient(nb, timeout=120, kernel_name=kernel,
                   resources={"metadata": {"path": str(work)}}).execute()
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs]
    assert not [o for o in outputs if o.output_type == "error"]
    images = [o for o in outputs if o.output_type == "display_data" and "image/png" in o.data]
    assert len(images) == 3  # V_par(t), the snapshot, the profiles
    text = "".join(o.get("text", "") for o in outputs if o.output_type == "stream")
    assert "8 droplets" in text and "yielded = True" in text
    assert (work / "runs" / "quickstart" / "observables.parquet").is_file()


def test_quickstart_notebook_is_committed_without_outputs() -> None:
    """Outputs are made by running it (as above), not kept in git: no stale figures."""
    nb = nbformat.read(NOTEBOOK, as_version=4)
    nbformat.validate(nb)
    code = [c for c in nb.cells if c.cell_type == "code"]
    assert code and all(not c.outputs and c.execution_count is None for c in code)
