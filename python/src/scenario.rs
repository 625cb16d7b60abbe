//! `ppsmc.Scenario` and `ppsmc.RunResult`.

use crate::controller::PyController;
use crate::convert::{self, rows};
use crate::errors::{field_err, scenario_err};
use crate::source::{Source, dict_to_table, source_of};
use numpy::{PyArray1, PyArray2};
use ppsmc_sim::output::Summary;
use ppsmc_sim::scenario::{
    Count, Counted, RunOptions, RunTrace, Scenario, ScenarioRun, ScoringFunnel, TraceRefs, Visitor,
};
use ppsmc_sim::trace::Trace;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};
use std::path::{Path, PathBuf};
use toml::Table;

/// A validated scenario: one closed-loop run of any robot, read from a TOML file, TOML text or
/// a dict of the same schema (``docs/scenarios.md``).
///
/// Every field is optional except what a plant kind needs; an empty document is the paper's
/// Section 4.1 scenario with the proposed controller. Invalid documents raise
/// ``ScenarioError`` naming the field by its TOML path (and its line and column in text).
#[pyclass(module = "ppsmc._native", name = "Scenario", frozen)]
#[derive(Clone)]
pub struct PyScenario {
    pub(crate) inner: Scenario,
    /// The base directory relative paths were resolved against (for pickling).
    pub(crate) base_dir: PathBuf,
}

impl PyScenario {
    pub(crate) fn from_source(source: Source) -> PyResult<Self> {
        match source {
            Source::Path(p) => {
                let inner = Scenario::load_with(&p, &crate::registry::registry()).map_err(scenario_err)?;
                let base_dir = p
                    .parent()
                    .filter(|b| !b.as_os_str().is_empty())
                    .map(Path::to_path_buf)
                    .unwrap_or_else(|| ".".into());
                Ok(Self { inner, base_dir })
            }
            Source::Text(t) => Ok(Self {
                inner: Scenario::from_toml_str_with(&t, &crate::registry::registry()).map_err(scenario_err)?,
                base_dir: ".".into(),
            }),
        }
    }

    pub(crate) fn from_table(t: &Table, base_dir: Option<PathBuf>) -> PyResult<Self> {
        let base_dir = base_dir.unwrap_or_else(|| ".".into());
        let inner = Scenario::from_value(t, &base_dir, &crate::registry::registry()).map_err(scenario_err)?;
        Ok(Self { inner, base_dir })
    }
}

#[pymethods]
impl PyScenario {
    /// A scenario from TOML: ``source`` is TOML text, or a path (an ``os.PathLike``, or a ``str``
    /// without a newline that ends in ``.toml`` or names an existing file). Relative paths in a
    /// file (a URDF) are relative to the file's directory, in text to the working directory.
    ///
    /// Raises ``ScenarioError`` (a ``ValueError``) naming the field, its line and column.
    #[staticmethod]
    fn from_toml(source: &Bound<'_, PyAny>) -> PyResult<Self> {
        Self::from_source(source_of(source)?)
    }

    /// A scenario from a file (relative paths in it are relative to the file's directory).
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<Self> {
        Self::from_source(Source::Path(path))
    }

    /// A scenario from a dict of the same schema as the files (nested dicts for tables, lists
    /// for arrays; NumPy arrays and scalars are accepted). Relative paths are resolved against
    /// ``base_dir`` (default: the working directory). A ``"sweep"`` entry is ignored.
    ///
    /// Raises ``ScenarioError`` naming the field by its TOML path (``line`` is None).
    #[staticmethod]
    #[pyo3(signature = (doc, base_dir = None))]
    fn from_dict(doc: &Bound<'_, PyAny>, base_dir: Option<PathBuf>) -> PyResult<Self> {
        Self::from_table(&dict_to_table(doc)?, base_dir)
    }

    /// Name in summaries and file names (``name``, default ``"scenario"``).
    #[getter]
    fn name(&self) -> &str {
        self.inner.name()
    }

    /// The controller's name in summaries (``controller.label``, else its kind).
    #[getter]
    fn label(&self) -> &str {
        self.inner.label()
    }

    /// Joints of the plant.
    #[getter]
    fn joints(&self) -> usize {
        self.inner.joints()
    }

    /// Coordinates the controller sees (twice the joints for dual-motor joints).
    #[getter]
    fn coordinates(&self) -> usize {
        self.inner.coordinates()
    }

    /// The file it was read from, or None.
    #[getter]
    fn file(&self) -> Option<String> {
        self.inner.file().map(|p| p.display().to_string())
    }

    /// The directory relative paths are resolved against.
    #[getter]
    fn base_dir(&self) -> String {
        self.base_dir.display().to_string()
    }

    /// The document as given (without any ``[sweep]`` table), as a dict.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        convert::table_to_dict(py, self.inner.document())
    }

    /// The document as TOML text.
    fn to_toml(&self) -> PyResult<String> {
        toml::to_string(self.inner.document()).map_err(|e| PyValueError::new_err(e.to_string()))
    }

    /// The same scenario with the value at a TOML path set (e.g. ``"sim.duration"``,
    /// ``"plant.friction[0].coulomb"``), checked again. Raises ``ScenarioError``.
    ///
    /// A dict is merged into the table already there, key by key and recursively: other keys
    /// stay (``with_field("controller", {"kind": "ladrc"})`` keeps ``[controller.model]``, as
    /// ``with_field("controller.kind", "ladrc")`` does). ``replace=True`` replaces the table as
    /// a whole (keys the dict does not have are dropped).
    #[pyo3(signature = (path, value, *, replace = false))]
    fn with_field(&self, path: &str, value: &Bound<'_, PyAny>, replace: bool) -> PyResult<Self> {
        let v = convert::to_toml(value, path).map_err(|(p, m)| field_err(&p, &m))?;
        let inner = if replace { self.inner.replacing(path, v) } else { self.inner.with(path, v) };
        Ok(Self { inner: inner.map_err(scenario_err)?, base_dir: self.base_dir.clone() })
    }

    /// The joints' names in the controller's order (a URDF's moving joints from base to tip,
    /// else ``joint1``, ``joint2``, …; a dual-motor controller's coordinates are these joints'
    /// primary motors, then their auxiliary motors).
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.inner.joint_names()
    }

    /// The torque limit (N·m) per coordinate, in the controller's order: its commands are
    /// saturated at it. A float64 array of ``coordinates`` entries.
    #[getter]
    fn torque_limits<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.inner.torque_limits())
    }

    /// The funnel runs are scored against (``[score] funnel``, else the controller's own, else
    /// Table 2; for a baseline too): a dict of ``a``, ``mu0``, ``mu``, ``epsilon`` (per joint) and
    /// ``start`` (the controller's first sample, s).
    #[getter]
    fn scoring_funnel<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        funnel_dict(py, &self.inner.scoring_funnel().map_err(scenario_err)?)
    }

    /// The scoring bound ``epsilon_i * rho(t - start)`` at the times ``t`` (s): shape
    /// ``(len(t), joints)``; a sample counts as a bound violation where ``|e_i| >=`` it.
    fn scoring_bound<'py>(&self, py: Python<'py>, t: Vec<f64>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let f = self.inner.scoring_funnel().map_err(scenario_err)?;
        bound_rows(py, &f, &t)
    }

    /// A fresh controller of this scenario (``[controller]``, its period ``sim.ts``), to step
    /// from Python.
    fn controller(&self) -> PyResult<PyController> {
        PyController::of(&self.inner)
    }

    /// The reference at time ``t``: ``(q_d, dq_d, ddq_d)``, one entry per joint (exact
    /// derivatives of the ``[[reference]]`` signals).
    fn reference<'py>(&self, py: Python<'py>, t: f64) -> PyResult<Bound<'py, PyTuple>> {
        let [a, b, c] = self.inner.reference(t);
        PyTuple::new(py, [PyArray1::from_vec(py, a), PyArray1::from_vec(py, b), PyArray1::from_vec(py, c)])
    }

    /// Runs the scenario in memory and scores it (the GIL is released while it runs).
    ///
    /// ``csv``: where a streamed trace goes (``[output] trace = "csv"``). Returns a
    /// ``RunResult`` whose ``metrics`` are the ``summary.json`` entry of ``ppsmc run``.
    #[pyo3(signature = (*, csv = None))]
    fn run(&self, py: Python<'_>, csv: Option<PathBuf>) -> PyResult<PyRunResult> {
        let s = &self.inner;
        enum Failed {
            Scenario(ppsmc_sim::scenario::ScenarioError),
            Io(String),
        }
        let run = py
            .detach(|| -> Result<ScenarioRun, Failed> {
                match &csv {
                    Some(p) => {
                        let f = std::fs::File::create(p).map_err(|e| Failed::Io(format!("{}: {e}", p.display())))?;
                        let mut w = std::io::BufWriter::new(f);
                        let r = s.run_with(RunOptions { csv: Some(&mut w), ..Default::default() });
                        std::io::Write::flush(&mut w).map_err(|e| Failed::Io(e.to_string()))?;
                        r.map_err(Failed::Scenario)
                    }
                    None => s.run().map_err(Failed::Scenario),
                }
            })
            .map_err(|f| match f {
                Failed::Scenario(e) => scenario_err(e),
                Failed::Io(m) => pyo3::exceptions::PyOSError::new_err(m),
            })?;
        PyRunResult::new(py, run)
    }

    /// The controller designed from the file's ``[design]`` statement (``docs/design.md``): a
    /// dict with ``controller`` (the ``[controller]`` table), ``ladrc`` (the LADRC designed from
    /// the same statement), ``funnel`` and ``enforced_funnel``, ``keeps`` (every certificate row
    /// holds), ``certificate`` (Markdown), ``rows``, ``purchases`` (what would make the binding
    /// row hold), ``why``, ``how``, ``warnings``, ``text``, ``scenario`` (this scenario with the
    /// designed controller) and ``verification`` (per controller: violation rate, divergences,
    /// median RMSE and rms Δτ per joint; ``None`` with ``verify_runs=0``; default: the
    /// statement's ``runs``). Raises ``ScenarioError``.
    #[pyo3(signature = (*, verify_runs = None))]
    fn design<'py>(&self, py: Python<'py>, verify_runs: Option<usize>) -> PyResult<Bound<'py, PyDict>> {
        let (d, doc) = crate::design::design_dict(py, &self.inner, verify_runs)?;
        d.set_item("scenario", Self::from_table(&doc, Some(self.base_dir.clone()))?)?;
        Ok(d)
    }

    fn __repr__(&self) -> String {
        format!(
            "Scenario(name={:?}, joints={}, coordinates={}, controller={:?}{})",
            self.inner.name(),
            self.inner.joints(),
            self.inner.coordinates(),
            self.inner.label(),
            self.inner.file().map(|f| format!(", file={:?}", f.display().to_string())).unwrap_or_default()
        )
    }

    /// Pickling: the document as TOML text and the base directory.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, (String, String))> {
        let me = slf.get();
        let text = toml::to_string(me.inner.document()).map_err(|e| PyValueError::new_err(e.to_string()))?;
        let f = slf.get_type().getattr("_restore")?;
        Ok((f, (text, me.base_dir.display().to_string())))
    }

    /// Rebuilds a pickled scenario.
    #[staticmethod]
    fn _restore(text: &str, base_dir: PathBuf) -> PyResult<Self> {
        let t: Table = toml::from_str(text).map_err(|e| PyValueError::new_err(e.to_string()))?;
        Self::from_table(&t, Some(base_dir))
    }
}

/// One finished run: the recorded signals as NumPy arrays (one row per recorded sample, one
/// column per coordinate) and the scores.
///
/// ``metrics`` is the run's entry of ``summary.json`` (as ``ppsmc run`` writes it: ``rmse``,
/// ``bound_violations``, ``max_bound_ratio``, ``max_abs_torque``, …; NaN as None), and
/// ``summary_json()`` that file's text.
#[pyclass(module = "ppsmc._native", name = "RunResult", frozen)]
pub struct PyRunResult {
    record: serde_json::Value,
    summary: String,
    diverged_at: Option<f64>,
    lost_samples: usize,
    joints: usize,
    coordinates: usize,
    arrays: Option<Py<PyDict>>,
    signals: Option<Py<PyDict>>,
    trace: Option<RunTrace>,
    scoring: ScoringFunnel,
}

/// A funnel as a dict.
fn funnel_dict<'py>(py: Python<'py>, f: &ScoringFunnel) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("a", f.params.a)?;
    d.set_item("mu0", f.params.mu0)?;
    d.set_item("mu", f.params.mu)?;
    d.set_item("epsilon", PyArray1::from_slice(py, &f.params.epsilon))?;
    d.set_item("start", f.start)?;
    Ok(d)
}

/// The bound at each time, one row per time.
fn bound_rows<'py>(py: Python<'py>, f: &ScoringFunnel, t: &[f64]) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let rows: Vec<Vec<f64>> = t.iter().map(|&t| f.bound(t)).collect();
    PyArray2::from_vec2(py, &rows).map_err(|e| PyValueError::new_err(e.to_string()))
}

/// The trace's arrays and named signals as dicts.
struct TraceArrays<'py>(Python<'py>);

impl<'py, 'a> Visitor<TraceRefs<'a>> for TraceArrays<'py> {
    type Output = PyResult<(Bound<'py, PyDict>, Bound<'py, PyDict>)>;
    fn visit<const N: usize>(self, t: &'a Trace<N>) -> Self::Output
    where
        Count<N>: Counted<N>,
    {
        let py = self.0;
        let d = PyDict::new(py);
        d.set_item("t", PyArray1::from_slice(py, &t.t))?;
        d.set_item("q", rows(py, &t.q)?)?;
        d.set_item("dq", rows(py, &t.dq)?)?;
        d.set_item("q_d", rows(py, &t.q_d)?)?;
        let e: Vec<[f64; N]> = (0..t.len()).map(|k| t.error(k)).collect();
        d.set_item("e", rows(py, &e)?)?;
        d.set_item("tau", rows(py, &t.tau)?)?;
        d.set_item("estimate", rows(py, &t.estimate)?)?;
        d.set_item("bound", rows(py, &t.bound)?)?;
        d.set_item("controlled", PyArray1::from_slice(py, &t.controlled))?;
        let s = PyDict::new(py);
        for (name, v) in &t.signals {
            s.set_item(*name, rows(py, v)?)?;
        }
        Ok((d, s))
    }
}

impl PyRunResult {
    fn new(py: Python<'_>, run: ScenarioRun) -> PyResult<Self> {
        let record = serde_json::to_value(&run.record).map_err(|e| PyValueError::new_err(e.to_string()))?;
        let summary = Summary { runs: vec![run.record.clone()], ..Summary::default() }.to_json();
        let (arrays, signals, coordinates) = match &run.trace {
            Some(tr) => {
                let (a, s) = tr.typed().visit(TraceArrays(py))?;
                (Some(a.unbind()), Some(s.unbind()), tr.coordinates())
            }
            None => (None, None, run.joints),
        };
        Ok(Self {
            record,
            summary,
            diverged_at: run.outcome.diverged_at(),
            lost_samples: run.lost_samples,
            joints: run.joints,
            coordinates,
            arrays,
            signals,
            trace: run.trace,
            scoring: run.scoring,
        })
    }

    fn array<'py>(&self, py: Python<'py>, key: &str) -> PyResult<Bound<'py, PyAny>> {
        let a = self.arrays.as_ref().ok_or_else(|| {
            PyValueError::new_err("no trace was recorded (the scenario has [output] trace = \"none\" or \"csv\")")
        })?;
        a.bind(py).get_item(key)?.ok_or_else(|| PyValueError::new_err(format!("no `{key}` in the trace")))
    }
}

#[pymethods]
impl PyRunResult {
    /// Sample times ``t_k`` (s), shape ``(samples,)``.
    #[getter]
    fn t<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.array(py, "t")
    }
    /// True positions ``q`` (rad), shape ``(samples, coordinates)``.
    #[getter]
    fn q<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.array(py, "q")
    }
    /// True velocities (rad/s).
    #[getter]
    fn dq<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.array(py, "dq")
    }
    /// Desired positions ``q_d``.
    #[getter]
    fn q_d<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.array(py, "q_d")
    }
    /// Tracking error ``e = q - q_d``.
    #[getter]
    fn e<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.array(py, "e")
    }
    /// Applied (held) torque over ``[t_k, t_{k+1})`` (N·m).
    #[getter]
    fn tau<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.array(py, "tau")
    }
    /// The controller's estimate of the lumped disturbance Φ (NaN without an estimator).
    #[getter]
    fn estimate<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.array(py, "estimate")
    }
    /// The same as ``estimate``.
    #[getter]
    fn estimates<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.array(py, "estimate")
    }
    /// The funnel the controller reports, ``epsilon_i * rho(t_k)`` (inf without a funnel).
    #[getter]
    fn bound<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.array(py, "bound")
    }
    /// The bound the run was scored against at each recorded sample, ``epsilon_i *
    /// rho(t_k - start)`` (``Scenario.scoring_funnel``), shape ``(samples, joints)``:
    /// ``metrics["bound_violations"]`` counts the samples where ``|e_i| >=`` it, also for a
    /// baseline whose own ``bound`` is inf. (Dual-motor joints: the primary motors' columns.)
    #[getter]
    fn scoring_bound<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let t: Vec<f64> = self.array(py, "t")?.extract()?;
        bound_rows(py, &self.scoring, &t)
    }
    /// The funnel the run was scored against (see ``Scenario.scoring_funnel``).
    #[getter]
    fn scoring_funnel<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        funnel_dict(py, &self.scoring)
    }
    /// Whether the controller ran at each sample (False for a lost sample), bool array.
    #[getter]
    fn controlled<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.array(py, "controlled")
    }
    /// Further recorded signals by name (the paper's law: ``s1``, ``s2``, ``gain``; ``phi``,
    /// the true Φ against the controller's model, with ``[output] phi = true``), each
    /// ``(samples, coordinates)``.
    #[getter]
    fn signals<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        match &self.signals {
            Some(s) => Ok(s.bind(py).copy()?),
            None => Ok(PyDict::new(py)),
        }
    }
    /// All signals as one dict (``t``, ``q``, ``dq``, ``q_d``, ``e``, ``tau``, ``estimate``,
    /// ``bound``, ``controlled`` and the named signals).
    fn arrays<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        if let Some(a) = &self.arrays {
            d.update(a.bind(py).as_mapping())?;
        }
        if let Some(s) = &self.signals {
            d.update(s.bind(py).as_mapping())?;
        }
        Ok(d)
    }
    /// The run's ``summary.json`` entry: ``scenario``, ``controller``, ``duration_s``,
    /// ``samples``, ``rmse``, ``rmse_by_horizon``, ``steady_rmse``, ``bound_violations``,
    /// ``max_bound_ratio``, ``max_abs_error``, ``max_abs_torque``, ``torque_rms_delta``,
    /// ``saturated_fraction``, ``diverged`` (and the dual-motor fields).
    #[getter]
    fn metrics<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        convert::from_json(py, &self.record)
    }
    /// The text of ``summary.json`` for this run, byte for byte as ``ppsmc run`` writes it.
    fn summary_json(&self) -> &str {
        &self.summary
    }
    /// The CSV trace (``traces/*.csv`` of ``ppsmc run``), every ``every``-th sample.
    #[pyo3(signature = (every = 1))]
    fn trace_csv(&self, every: usize) -> PyResult<String> {
        let tr = self.trace.as_ref().ok_or_else(|| PyValueError::new_err("no trace was recorded"))?;
        let mut buf = Vec::new();
        tr.write_csv(every.max(1), &mut buf).map_err(|e| PyValueError::new_err(e.to_string()))?;
        String::from_utf8(buf).map_err(|e| PyValueError::new_err(e.to_string()))
    }
    /// Writes the standard SVG figures of the run into ``directory``; returns their paths.
    fn write_figures(&self, directory: PathBuf) -> PyResult<Vec<String>> {
        let tr = self.trace.as_ref().ok_or_else(|| PyValueError::new_err("no trace was recorded"))?;
        std::fs::create_dir_all(&directory).map_err(|e| PyValueError::new_err(e.to_string()))?;
        let scen = self.record.get("scenario").and_then(|v| v.as_str()).unwrap_or("scenario");
        let ctl = self.record.get("controller").and_then(|v| v.as_str()).unwrap_or("controller");
        let paths = tr
            .figures(&directory, &ppsmc_sim::output::sanitize(scen), ctl)
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        Ok(paths.into_iter().map(|p| p.display().to_string()).collect())
    }
    /// The run stopped early (state non-finite, error beyond ``sim.divergence_error``, or a
    /// refused step).
    #[getter]
    fn diverged(&self) -> bool {
        self.diverged_at.is_some()
    }
    /// Time at which the run stopped early, or None.
    #[getter]
    fn diverged_at(&self) -> Option<f64> {
        self.diverged_at
    }
    /// Samples the faulty fieldbus lost.
    #[getter]
    fn lost_samples(&self) -> usize {
        self.lost_samples
    }
    /// Joints of the plant.
    #[getter]
    fn joints(&self) -> usize {
        self.joints
    }
    /// Coordinates per sample (twice the joints for dual-motor joints).
    #[getter]
    fn coordinates(&self) -> usize {
        self.coordinates
    }
    fn __repr__(&self) -> String {
        let g = |k: &str| self.record.get(k).map(|v| v.to_string()).unwrap_or_default();
        format!(
            "RunResult(scenario={}, controller={}, rmse={}, bound_violations={}, diverged={})",
            g("scenario"),
            g("controller"),
            g("rmse"),
            g("bound_violations"),
            self.diverged_at.is_some()
        )
    }
}
