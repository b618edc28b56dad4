"""examples/quickstart.ipynb runs from top to bottom, and shows what it says it shows."""

from __future__ import annotations

import time
from pathlib import Path

import pytest

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")
pytest.importorskip("ipykernel")

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOK = ROOT / "examples" / "quickstart.ipynb"


def test_the_quickstart_notebook_runs(monkeypatch):
    import passwmr

    monkeypatch.setenv("PYTHONPATH", str(Path(passwmr.__file__).parents[1]))  # the kernel: this package
    nb = nbformat.read(NOTEBOOK, as_version=4)
    start = time.perf_counter()
    nbclient.NotebookClient(nb, timeout=120, kernel_name="python3",
                            resources={"metadata": {"path": str(NOTEBOOK.parent)}}).execute()  # fmt: skip
    seconds = time.perf_counter() - start
    assert seconds < 60, f"the notebook took {seconds:.0f} s"
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs]
    assert not [o for o in outputs if o.output_type == "error"]
    kinds = [sorted(o.get("data", {})) for o in outputs]
    assert sum("image/png" in k for k in kinds) == 4  # path, series, quantiles, the rerun's series
    assert sum("text/html" in k for k in kinds) >= 3  # two Results and the polars table
    text = "".join(o.get("text", "") for o in outputs if o.output_type == "stream")
    assert "128 robots, complete: True" in text and "sweep quick: 128 of 128 robots" in text
