"""``Scenario.design()``: the same design as ``ppsmc design``, from Python."""

from __future__ import annotations

import pytest

import ppsmc
from conftest import SCENARIOS


def test_design_from_python_is_the_command_line_tools(tmp_path, cli):
    s = ppsmc.Scenario.load(SCENARIOS / "design_qb_twodof.toml")
    d = s.design(verify_runs=4)
    assert d["controller"]["kind"] == "funnel_rd2"
    gains = d["controller"]["funnel_rd2"]
    assert len(gains["gamma"]) == 2 and all(g > 0 for g in gains["gamma"])
    assert any(not r["holds"] for r in d["rows"]) == (not d["keeps"])
    v = {c["controller"]: c for c in d["verification"]}
    assert v["designed"]["runs"] == 4 and v["designed"]["diverged"] == 0
    assert set(v) == {"designed", "ladrc", "hardened"}
    # The hardened paper law's bounds come from the statement, and the CLI writes the same table.
    bounds = d["hardened"]["ppsmc_hardened"]["bounds"]
    assert d["hardened"]["kind"] == "ppsmc_hardened" and len(bounds["lumped_torque"]) == 2
    # The designed scenario runs and keeps the bound of the file.
    r = d["scenario"].run()
    assert max(r.metrics["max_bound_ratio"]) < 1.0
    # The command line writes the same controller table.
    out = tmp_path / "d"
    cli("design", SCENARIOS / "design_qb_twodof.toml", "--out", out, "--runs", "0")
    cli = ppsmc.Scenario.load(out / "designed.toml").to_dict()["controller"]
    assert cli == d["controller"]
    assert ppsmc.Scenario.load(out / "hardened.toml").to_dict()["controller"] == d["hardened"]


def test_a_bad_statement_is_a_scenario_error_naming_the_key():
    s = ppsmc.Scenario.load(SCENARIOS / "design_qb_twodof.toml").with_field("design.payload_mass", [1.0, 0.5])
    with pytest.raises(ppsmc.ScenarioError, match="design.payload_mass"):
        s.design(verify_runs=0)


def test_dual_motor_joints_are_designed_from_python():
    s = ppsmc.Scenario.load(SCENARIOS / "dual_motor_twin.toml")
    d = s.design(verify_runs=2)
    c = d["controller"]
    assert c["kind"] == "dual_motor" and c["primary"] == c["auxiliary"]
    assert c["primary"]["kind"] == "funnel_rd2" and c["anti_backlash"]["kind"] == "apdmab"
    assert d["adopted"] == "designed"
    v = {x["controller"]: x for x in d["verification"]}
    assert v["designed"]["violation_rate"] == 0.0 and v["designed"]["diverged"] == 0
    # The nominal run of each law reports the anti-backlash strategy's flank contact and preload.
    assert sum("flank contact" in w for w in d["why"]) == 3
