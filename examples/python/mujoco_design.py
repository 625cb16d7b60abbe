"""A controller designed by ``ppsmc`` driving MuJoCo: the UR5 of ``robots/ur5.urdf``.

``Scenario.design()`` derives the funnel law from ``scenarios/design_ur5.toml`` (no gain is set
by hand); MuJoCo (which loads the same URDF) is the plant; the controller samples at the
file's ``Ts``, holds its torque in between and reads only joint positions and velocities. The
script prints the bound kept and the RMSE next to the crate's own simulation of the same file.

    python examples/python/mujoco_design.py [--scenario scenarios/design_ur5.toml]
"""

from __future__ import annotations

import argparse
import re
import tempfile
from pathlib import Path

import numpy as np

import ppsmc

ROOT = Path(__file__).resolve().parents[2]


def mujoco_model(urdf: Path, timestep: float):
    """The URDF without meshes (visuals and collisions dropped), in MuJoCo, RK4 at ``timestep``."""
    import mujoco

    text = urdf.read_text()
    text = re.sub(r"<visual>.*?</visual>|<collision>.*?</collision>", "", text, flags=re.S)
    text = text.replace(
        "</robot>",
        '<mujoco><compiler discardvisual="true" fusestatic="false" balanceinertia="false"/></mujoco></robot>',
    )
    with tempfile.TemporaryDirectory() as d:
        p = Path(d) / urdf.name
        p.write_text(text)
        m = mujoco.MjModel.from_xml_path(str(p))
    m.opt.timestep = timestep
    m.opt.integrator = mujoco.mjtIntegrator.mjINT_RK4
    m.dof_damping[:] = 0.0
    m.dof_frictionloss[:] = 0.0
    m.dof_armature[:] = 0.0
    m.jnt_limited[:] = 0
    return m


def run_mujoco(s: "ppsmc.Scenario", substeps: int = 10):
    """The scenario's controller on MuJoCo: (t, e, bound) at the control samples."""
    import mujoco

    d0 = s.to_dict()
    urdf = Path(d0["plant"]["urdf"])
    if not urdf.is_absolute():
        urdf = Path(s.base_dir) / urdf
    ts = d0.get("sim", {}).get("ts", 1e-3)
    duration = d0.get("sim", {}).get("duration", 20.0)
    m = mujoco_model(urdf, ts / substeps)
    data = mujoco.MjData(m)
    names = s.joint_names
    qadr = [m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n)] for n in names]
    vadr = [m.jnt_dofadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n)] for n in names]
    # The file's initial state: `[initial]`, else q_d(0) at rest (docs/scenarios.md).
    init = d0.get("initial", {})
    data.qpos[qadr] = init.get("q", s.reference(0.0)[0])
    data.qvel[vadr] = init.get("dq", np.zeros(len(names)))
    mujoco.mj_forward(m, data)
    c = s.controller()
    steps = int(round(duration / ts))
    ts_, es, bs = [], [], []
    for k in range(steps):
        t = k * ts
        q, dq = data.qpos[qadr].copy(), data.qvel[vadr].copy()
        ref = np.array(s.reference(t))
        if k == 0:
            c.start(t, ref, q, dq)
        tau = c.update(t, ref, q, dq)
        b = c.telemetry()["bound"]
        ts_.append(t)
        es.append(q - ref[0])
        bs.append(b)
        data.qfrc_applied[:] = 0.0
        data.qfrc_applied[vadr] = tau
        for _ in range(substeps):
            mujoco.mj_step(m, data)
    return np.array(ts_), np.array(es), np.array(bs)


def compare(scenario: Path):
    s = ppsmc.Scenario.load(scenario)
    d = s.design(verify_runs=0)
    designed = d["scenario"]
    own = designed.run()
    t, e, bound = run_mujoco(designed)
    ratio = np.max(np.abs(e) / bound)
    rmse_mj = np.sqrt(np.mean(e**2, axis=0))
    rmse_own = np.asarray(own.metrics["rmse"])
    ratio_own = float(np.max(own.metrics["max_bound_ratio"]))
    return {
        "mujoco_max_bound_ratio": float(ratio),
        "own_max_bound_ratio": ratio_own,
        "mujoco_rmse": rmse_mj,
        "own_rmse": rmse_own,
        "keeps": d["keeps"],
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default=str(ROOT / "scenarios" / "design_ur5.toml"))
    a = ap.parse_args()
    r = compare(Path(a.scenario))
    print(f"max |e|/(ε ρ): MuJoCo {r['mujoco_max_bound_ratio']:.3f}, ppsmc {r['own_max_bound_ratio']:.3f}")
    print("RMSE per joint (rad):")
    print("  MuJoCo", " ".join(f"{x:.4f}" for x in r["mujoco_rmse"]))
    print("  ppsmc ", " ".join(f"{x:.4f}" for x in r["own_rmse"]))


if __name__ == "__main__":
    main()
