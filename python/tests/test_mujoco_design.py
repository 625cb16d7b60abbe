"""examples/python/mujoco_design.py: a designed controller keeps the bound on MuJoCo as in the
crate's own simulation of the same file (run when ``mujoco`` is installed; CI installs it)."""

from __future__ import annotations

import runpy

import numpy as np
import pytest

from conftest import ROOT, SCENARIOS


def test_the_designed_ur5_keeps_the_bound_on_mujoco_as_in_its_own_simulation():
    pytest.importorskip("mujoco")
    ex = runpy.run_path(str(ROOT / "examples" / "python" / "mujoco_design.py"))
    r = ex["compare"](SCENARIOS / "design_ur5.toml")
    # The bound is kept on both simulators, and the two agree on how well.
    assert r["own_max_bound_ratio"] < 1.0
    assert r["mujoco_max_bound_ratio"] < 1.0, r
    np.testing.assert_allclose(r["mujoco_rmse"], r["own_rmse"], rtol=0.05)
    assert abs(r["mujoco_max_bound_ratio"] - r["own_max_bound_ratio"]) < 0.05
