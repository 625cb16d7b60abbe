//! Every error of a file at once (`ppsmc check`): the file is checked, the field of the error
//! found is set aside (its default then applies), and the file is checked again, up to a limit.

use super::doc::{Seg, Spans, parse_path};
use super::{Registry, Scenario, ScenarioError};
use std::path::Path;
use toml::{Table, Value};

/// Removes the entry an error names so the rest of the file can be checked: the key itself; a
/// whole array where the path goes through one (its length may be what is wrong); the whole
/// table of a wrong `kind` (its other keys belong to that kind). `false` if nothing was removed.
fn set_aside(doc: &mut Table, field: &str) -> bool {
    let Some(segs) = parse_path(field) else { return false };
    let mut keys: Vec<&str> = Vec::new();
    for s in &segs {
        match s {
            Seg::Key(k) => keys.push(k),
            Seg::Index(_) | Seg::All => break,
        }
    }
    if keys.last() == Some(&"kind") && keys.len() > 1 {
        keys.pop();
    }
    let Some((last, parents)) = keys.split_last() else { return false };
    let mut t = doc;
    for k in parents {
        match t.get_mut(*k) {
            Some(Value::Table(x)) => t = x,
            _ => return false,
        }
    }
    t.remove(*last).is_some()
}

/// Every error of the scenario file at `path`, up to `limit` (at least the first): empty when
/// the file is valid. After an error, the field it names is set aside (its default applies) and
/// the rest is checked again; an error no field explains (the file unreadable, not TOML), or one
/// at a key already set aside (a required key: its absence only echoes the first error), ends the
/// list.
///
/// ```
/// # let dir = std::env::temp_dir().join(format!("ppsmc-check-doc-{}", std::process::id()));
/// # std::fs::create_dir_all(&dir).unwrap();
/// let file = dir.join("two_errors.toml");
/// std::fs::write(&file, "[sim]\nduration = -1.0\n[controller.observer]\nalpha = 2.0\n").unwrap();
/// let errors = ppsmc_sim::scenario::check_file(&file, &Default::default(), 20);
/// let fields: Vec<_> = errors.iter().map(|e| e.field.clone().unwrap_or_default()).collect();
/// assert_eq!(fields, ["sim.duration", "controller.observer.alpha"]);
/// assert_eq!(errors[1].line, Some((4, 9)));
/// # std::fs::remove_dir_all(&dir).unwrap();
/// ```
pub fn check_file(path: &Path, registry: &Registry, limit: usize) -> Vec<ScenarioError> {
    let first = match Scenario::load_with(path, registry) {
        Ok(_) => return Vec::new(),
        Err(e) => e,
    };
    // The same guarded read as `Scenario::load` (a regular file below the size limit): a FIFO or
    // a device must not block or flood the second reading either.
    let text = match crate::files::read_text(path) {
        Ok(t) => t,
        Err(_) => return vec![first],
    };
    let Ok(mut doc) = toml::from_str::<Table>(&text) else { return vec![first] };
    let spans = Spans::new(&text);
    let base = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let mut errors = vec![first];
    let mut aside: Vec<String> = Vec::new();
    while errors.len() < limit.max(1) {
        let Some(field) = errors.last().and_then(|e| e.field.clone()) else { break };
        if !set_aside(&mut doc, &field) {
            break;
        }
        aside.push(field);
        match Scenario::from_value(&doc, base, registry) {
            Ok(_) => break,
            Err(mut e) => {
                e.file = Some(path.to_path_buf());
                if e.line.is_none() {
                    e.line = e.field.as_deref().and_then(|f| spans.line_of(f));
                }
                // The same error again, or one at a key set aside (a required key has no
                // default to fall back on: "missing field" is only the echo of the first error).
                if errors.iter().any(|x| x.field == e.field && x.message() == e.message())
                    || e.field.as_ref().is_some_and(|f| aside.contains(f))
                {
                    break;
                }
                errors.push(e);
            }
        }
    }
    errors
}

/// The share of the funnel a nominal run may fill before [`nominal_run_warnings`] says the
/// controller rides its wall: its gains leave no margin for any plant but the nominal one.
pub const WALL: f64 = 0.99;

/// What one nominal run of the file as written says about its controller's gains on the stated
/// plant (`ppsmc check` prints it as warnings): that the run diverged (when and why), left the
/// funnel it is scored against (which joints, how many samples), or rode its wall (`max |e|/ερ ≥`
/// [`WALL`]). Empty when the run kept a margin. `ppsmc design` derives gains that keep one over
/// the stated family.
///
/// ```
/// use ppsmc_sim::scenario::{Scenario, nominal_run_warnings};
///
/// // The paper's arm and law: the bound is kept with a margin.
/// let s = Scenario::from_toml_str("[sim]\nduration = 1.0\n")?;
/// assert!(nominal_run_warnings(&s)?.is_empty());
/// // A period far too long for the same gains: the run leaves the funnel.
/// let slow = s.with("sim.ts", 0.02)?;
/// assert!(!nominal_run_warnings(&slow)?.is_empty());
/// # Ok::<(), ppsmc_sim::scenario::ScenarioError>(())
/// ```
pub fn nominal_run_warnings(s: &Scenario) -> Result<Vec<String>, ScenarioError> {
    let r = s.run()?;
    let mut out = Vec::new();
    let label = s.label();
    let hint =
        "the file as written (its plant, faults and gains); `ppsmc design` derives gains from a [design] statement";
    if let crate::Outcome::Diverged { t, cause } = &r.outcome {
        out.push(format!("the nominal run of controller `{label}` stopped at t = {t:.4} s: {cause}; {hint}"));
    }
    let left: Vec<String> = r
        .metrics
        .bound_violations
        .iter()
        .enumerate()
        .filter(|(_, n)| **n > 0)
        .map(|(i, n)| format!("joint {} ({n} samples)", i + 1))
        .collect();
    if !left.is_empty() {
        out.push(format!(
            "the nominal run of controller `{label}` leaves the funnel it is scored against on {}; {hint}",
            left.join(", ")
        ));
    } else if !r.outcome.diverged() {
        let wall: Vec<String> = r
            .metrics
            .max_bound_ratio
            .iter()
            .enumerate()
            .filter(|(_, x)| **x >= WALL)
            .map(|(i, x)| format!("joint {} ({x:.3})", i + 1))
            .collect();
        if !wall.is_empty() {
            out.push(format!(
                "the nominal run of controller `{label}` rides the funnel's wall (max |e|/ερ ≥ {WALL}) on {}: \
                 no margin for a plant other than the nominal one; `ppsmc design` derives gains that keep one",
                wall.join(", ")
            ));
        }
    }
    Ok(out)
}
