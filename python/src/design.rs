//! `Scenario.design()`: the controller designed from the file's `[design]` statement
//! (`docs/design.md`), its certificate and, optionally, its verifying Monte Carlo.

use crate::convert;
use crate::errors::scenario_err;
use ppsmc_sim::design::{DesignOptions, design};
use ppsmc_sim::scenario::Scenario;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use toml::Table;

/// The design as a dict (without the designed scenario), and the designed document.
pub(crate) fn design_dict<'py>(
    py: Python<'py>,
    s: &Scenario,
    verify_runs: Option<usize>,
) -> PyResult<(Bound<'py, PyDict>, Table)> {
    let (d, v) = py
        .detach(|| {
            let mut d = design(s, &DesignOptions::default())?;
            let v = match verify_runs {
                Some(0) => None,
                r => {
                    let v = d.verify(r)?;
                    d.adopt(&v); // as `ppsmc design`: the law the verification confirms
                    Some(v)
                }
            };
            Ok::<_, ppsmc_sim::scenario::ScenarioError>((d, v))
        })
        .map_err(scenario_err)?;
    let out = PyDict::new(py);
    out.set_item("controller", convert::table_to_dict(py, &d.controller)?)?;
    out.set_item("adopted", d.adopted)?;
    out.set_item("ladrc", convert::table_to_dict(py, &d.ladrc)?)?;
    out.set_item("hardened", convert::table_to_dict(py, &d.hardened)?)?;
    out.set_item("funnel", convert::table_to_dict(py, &d.funnel)?)?;
    out.set_item("enforced_funnel", convert::table_to_dict(py, &d.enforced)?)?;
    out.set_item("keeps", d.keeps)?;
    out.set_item("certificate", &d.certificate)?;
    let rows = PyList::empty(py);
    for r in &d.rows {
        let x = PyDict::new(py);
        x.set_item("check", &r.check)?;
        x.set_item("what", &r.what)?;
        x.set_item("joint", r.joint)?;
        x.set_item("needed", r.lhs)?;
        x.set_item("available", r.rhs)?;
        x.set_item("holds", r.pass)?;
        x.set_item("assumption", &r.assumption)?;
        rows.append(x)?;
    }
    out.set_item("rows", rows)?;
    let buy = PyList::empty(py);
    for p in &d.purchases {
        let x = PyDict::new(py);
        x.set_item("knob", p.knob)?;
        x.set_item("factor", p.factor)?;
        x.set_item("value", &p.value)?;
        buy.append(x)?;
    }
    out.set_item("purchases", buy)?;
    out.set_item("tightest", d.tightest)?;
    out.set_item("why", d.why.clone())?;
    out.set_item("how", d.how.clone())?;
    out.set_item("warnings", d.warnings.clone())?;
    out.set_item("text", d.to_string())?;
    if let Some(v) = v {
        let list = PyList::empty(py);
        for c in &v.controllers {
            let x = PyDict::new(py);
            x.set_item("controller", &c.controller)?;
            x.set_item("runs", c.runs)?;
            x.set_item("violation_rate", c.violation_rate)?;
            x.set_item("diverged", c.diverged)?;
            x.set_item("refused", c.refused)?;
            x.set_item("rmse_p50", c.rmse.iter().map(|p| p.p50).collect::<Vec<_>>())?; // None: no completed run
            x.set_item("torque_rms_delta_p50", c.torque_rms_delta_p50.clone())?;
            list.append(x)?;
        }
        out.set_item("verification", list)?;
    } else {
        out.set_item("verification", py.None())?;
    }
    Ok((out, d.document))
}
