//! `ppsmc`: run, check and sweep scenario files of any robot (`docs/scenarios.md`), merge sweep
//! shards, reproduce the paper. Errors are printed as `file:line:col: field `path`: message`.
//!
//! Exit statuses (also in `ppsmc --help` and `docs/scenarios.md`): 0 success; 1 an error (a
//! bad file, field or value, an output folder refused, an I/O error naming its path, a merge
//! refused), nothing written; 2 a bad command line; 3 `ppsmc run`: the run diverged (the plant
//! state became non-finite or an error exceeded the divergence limit); 4 `ppsmc run`: the
//! controller refused a step. With 3 and 4 the outputs are written and the summary says the
//! cause and the time. 5 `ppsmc design`: designed, but the verification saw more than 1 % of
//! its runs leave the funnel, or one diverge (files written).
//!
//! Install with `cargo install --path crates/ppsmc-cli`.

use clap::{Parser, Subcommand};
use ppsmc_sim::output::{OutputDir, Summary, rmse_table_markdown, sanitize};
use ppsmc_sim::scenario::{RunOptions, Scenario, TraceMode};
use ppsmc_sim::sweep::{Sweep, merge_into};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// The exit statuses (see the crate documentation).
const EXIT_HELP: &str = "Exit status: 0 success; 1 an error (bad file, field or value, output folder refused, \
                         I/O error, merge refused), nothing written; 2 a bad command line; 3 `run`: the run \
                         diverged; 4 `run`: the controller refused a step (3 and 4: outputs written, the cause \
                         and time in the summary); 5 `design`: designed, but its verification saw the funnel \
                         left in more than 1 % of the runs or a divergence (files written).";

#[derive(Parser)]
#[command(
    name = "ppsmc",
    version,
    about = "Prescribed-performance motion control of robot manipulators: scenarios, sweeps, the paper",
    after_help = EXIT_HELP
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Runs a scenario file: summary.json, rmse_table.md, the CSV trace and SVG figures.
    #[command(after_help = "Example:\n  ppsmc run scenarios/panda.toml --out target/panda\n  \
                            (relative paths in the file, e.g. its URDF, are relative to the file)\n\n\
                            Exit status: 0 completed; 1 an error, nothing written; 3 the run diverged; \
                            4 the controller refused a step (3, 4: outputs written, cause and time printed).")]
    Run {
        /// The scenario file (TOML).
        file: PathBuf,
        /// Output directory (default: target/scenarios/<name>); refused if it holds other results.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Replace the outputs in a --out that holds other results (only ppsmc's files are removed).
        #[arg(long)]
        force: bool,
    },
    /// Checks a scenario (or sweep) file completely without running it, reporting every error (up
    /// to 20: each found with the fields before it set aside); with --feasibility, also
    /// says whether the bound can be guaranteed and which assumption binds (docs/funnel_control.md §4).
    #[command(after_help = "Example:\n  ppsmc check scenarios/seven_dof.toml\n  \
                            ppsmc check --feasibility scenarios/paper_rmse_match.toml\n  \
                            (the report is derived for two-link-arm scenarios; exit status 0 whatever it says)")]
    Check {
        /// The scenario file (TOML).
        file: PathBuf,
        /// Prints the feasibility report (F0–F6): of the file's controller on the two-link arm, of the
        /// designed law on any other plant (URDF chains, dual-motor joints).
        #[arg(long)]
        feasibility: bool,
        /// The bound on |q̇| the loads are evaluated at (rad/s).
        #[arg(long, default_value_t = 4.0, requires = "feasibility")]
        velocity_max: f64,
        /// The bound |Φ − Φ̂| the funnel laws are evaluated with (rad/s²).
        #[arg(long, default_value_t = 20.0, requires = "feasibility")]
        observer_error: f64,
    },
    /// Designs the controller of a scenario file from what its [design] section states about the
    /// robot (docs/design.md): every gain from the robot's bounds, the certificate (which rows of
    /// the feasibility report hold, which binds), what would buy a guarantee, and a verifying
    /// Monte Carlo over the stated family and faults next to the LADRC designed from the same
    /// statement.
    #[command(after_help = "Example:\n  ppsmc design scenarios/paper_printed.toml --out target/design/paper\n  \
                            ppsmc run target/design/paper/designed.toml\n\n\
                            Writes OUT/designed.toml (the file with the designed [controller]), OUT/hardened.toml (the \
                            hardened paper law with its bounds from the same statement), OUT/verify.toml \
                            (the verification sweep), OUT/design.md (statement, bounds, choices, certificate, \
                            verification; the hardened paper law becomes the designed file's controller when only it \
                            passes the verification). Exit status: 0 designed and verified (violation rate <= 1 %, no \
                            divergence); 1 an error, nothing written; 5 designed, but the verification saw more than \
                            1 % of the runs leave the funnel, or one diverge (files written).")]
    Design {
        /// The scenario file (TOML), with an optional [design] section.
        file: PathBuf,
        /// Output directory (default: target/design/<name>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Overrides design.runs (0: no verification).
        #[arg(long)]
        runs: Option<usize>,
    },
    /// Runs the sweep of a file with a [sweep] table (or one shard of it).
    #[command(
        after_help = "Example:\n  ppsmc sweep scenarios/robustness_faults.toml --runs 500 --out target/faults\n  \
                            ppsmc sweep scenarios/robustness_faults.toml --shard 0/3 --out target/faults/0   \
                            # then: ppsmc merge target/faults/0 target/faults/1 target/faults/2 --out target/faults\n  \
                            (a Slurm array: --shard $SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT)\n\n\
                            Records are appended to OUT/.partial/records.jsonl as runs finish; run the same \
                            command again after a kill and it continues where it stopped (the same bytes as \
                            an uninterrupted run). Exit status 0 whatever the runs did (diverged runs are \
                            recorded); 1 an error."
    )]
    Sweep {
        /// The sweep file (a scenario with a [sweep] table).
        file: PathBuf,
        /// Output directory (default: target/sweeps/<name>); an interrupted run of the same sweep
        /// there is resumed, other results are refused.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Replace the outputs in a --out that holds other results (only ppsmc's files are removed).
        #[arg(long)]
        force: bool,
        /// Runs shard k of n (k = 0..n-1): a contiguous, deterministic slice of the runs.
        #[arg(long, value_parser = parse_shard)]
        shard: Option<(usize, usize)>,
        /// Overrides sweep.runs.
        #[arg(long)]
        runs: Option<usize>,
        /// Overrides sweep.seed.
        #[arg(long)]
        seed: Option<u64>,
    },
    /// Merges shard outputs into the result of the whole sweep (identical to an unsharded run),
    /// verified: every run once, one sweep, every shard complete.
    #[command(
        after_help = "Example:\n  ppsmc merge target/faults/0 target/faults/1 target/faults/2 --out target/faults\n\n\
                      Exit status 1, nothing written, naming the missing or duplicated runs and their shard, \
                      if a shard is missing, given twice, incomplete, of another sweep or holds another sweep's records."
    )]
    Merge {
        /// The shards' output directories.
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Output directory.
        #[arg(long)]
        out: PathBuf,
        /// Replace the outputs in an --out that holds other results.
        #[arg(long)]
        force: bool,
    },
    /// Lists every kind a scenario file accepts, section by section, with its keys, defaults and
    /// ranges (the same registry the parser uses; docs/scenarios.md's tables are this, --markdown).
    #[command(after_help = "Example:\n  ppsmc kinds\n  ppsmc kinds controller.observer\n  ppsmc kinds --markdown")]
    Kinds {
        /// One section only (e.g. controller, controller.velocity, plant).
        section: Option<String>,
        /// Markdown tables (what docs/scenarios.md holds).
        #[arg(long, conflicts_with = "section")]
        markdown: bool,
    },
    /// Reproduces the paper's Section 4.1 study (the same as `cargo run --release --bin reproduce_paper`).
    #[command(after_help = "Example:\n  ppsmc paper --out target/paper")]
    Paper {
        /// Output directory.
        #[arg(long, default_value = "target/paper")]
        out: PathBuf,
        /// Keep every K-th sample in the CSV traces.
        #[arg(long, default_value_t = 10)]
        trace_every: usize,
        /// Skip the fair-tuning sweeps.
        #[arg(long)]
        no_tuning: bool,
    },
    /// Fair tuning of the baselines on the paper's study (docs/baselines.md §4).
    #[command(after_help = "Example:\n  ppsmc tune --wide")]
    Tune {
        /// The upward grid {1, 2, 4, 8, 16}².
        #[arg(long)]
        wide: bool,
        /// The −sin 2t variant of the reference.
        #[arg(long)]
        rmse_match: bool,
    },
}

/// The most errors `ppsmc check` reports of one file.
const CHECK_LIMIT: usize = 20;

fn parse_shard(s: &str) -> Result<(usize, usize), String> {
    let (k, n) = s.split_once('/').ok_or("expected k/n, e.g. 0/3")?;
    let (k, n): (usize, usize) = (k.parse().map_err(|_| "k: not a number")?, n.parse().map_err(|_| "n: not a number")?);
    if n == 0 || k >= n {
        return Err(format!("shard {k}/{n}: expected 0 <= k < n"));
    }
    Ok((k, n))
}

/// Status 5: `ppsmc design`'s verification saw the funnel left (more than 1 % of runs) or a divergence.
const EXIT_UNVERIFIED: u8 = 5;

fn design(file: &Path, out: Option<PathBuf>, runs: Option<usize>) -> Result<u8, String> {
    let s = Scenario::load(file).map_err(|e| e.to_string())?;
    let mut d = ppsmc_sim::design::design(&s, &Default::default()).map_err(|e| e.to_string())?;
    let out = out.unwrap_or_else(|| PathBuf::from("target/design").join(sanitize(s.name())));
    let sweep = d.sweep_toml().map_err(|e| e.to_string())?;
    let hardened = d.hardened_toml().map_err(|e| e.to_string())?;
    let mut code = 0;
    let mut verification = String::new();
    if runs != Some(0) {
        let v = d.verify(runs).map_err(|e| e.to_string())?;
        verification = format!("\n## Verification ({} runs per controller, seeded)\n\n{v}", v.runs);
        // The law the verification confirms becomes the designed file's controller.
        let adopted = d.adopt(&v);
        if v.kept(adopted) != Some(true) {
            code = EXIT_UNVERIFIED;
        }
    }
    let designed = d.scenario_toml().map_err(|e| e.to_string())?;
    let text = format!("# Design of `{}` ({})\n\n{d}{verification}", s.name(), file.display());
    println!("{d}{verification}");
    std::fs::create_dir_all(&out).map_err(|e| format!("{}: {e}", out.display()))?;
    for (name, body) in
        [("designed.toml", designed), ("hardened.toml", hardened), ("verify.toml", sweep), ("design.md", text)]
    {
        let p = out.join(name);
        std::fs::write(&p, body).map_err(|e| format!("{}: {e}", p.display()))?;
    }
    println!("written: {}/designed.toml, hardened.toml, verify.toml, design.md", out.display());
    Ok(code)
}

/// Status 3: `ppsmc run`'s run diverged.
const EXIT_DIVERGED: u8 = 3;
/// Status 4: `ppsmc run`'s controller refused a step.
const EXIT_REFUSED: u8 = 4;

fn main() -> ExitCode {
    let cli = Cli::parse();
    match dispatch(cli.command) {
        Ok(code) => ExitCode::from(code),
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn dispatch(c: Command) -> Result<u8, String> {
    match c {
        Command::Run { file, out, force } => run(&file, out, force),
        Command::Check { file, feasibility, velocity_max, observer_error } => {
            let errors = ppsmc_sim::scenario::check_file(&file, &Default::default(), CHECK_LIMIT);
            if !errors.is_empty() {
                let all: Vec<String> = errors.iter().map(|e| e.to_string()).collect();
                let more = if errors.len() == CHECK_LIMIT {
                    format!("\n(stopped at {CHECK_LIMIT} errors)")
                } else {
                    String::new()
                };
                return Err(format!("{}{more}", all.join("\nerror: ")));
            }
            let s = Scenario::load(&file).map_err(|e| e.to_string())?;
            // A URDF robot or dual-motor joints: the bounds over its [design] statement, as the
            // design reads them; what its file leaves out (placeholder limits, no rotor inertia)
            // as warnings. The paper's rigid arm has its own report.
            let paper_arm = s.two_link_arm().is_some() && s.coordinates() == s.joints();
            let design = if !paper_arm {
                Some(ppsmc_sim::design::design(&s, &ppsmc_sim::design::DesignOptions { search: false }))
            } else {
                None
            };
            if let Some(Ok(d)) = &design {
                for w in &d.warnings {
                    eprintln!("warning: {w}");
                }
            }
            // One nominal run of the file as written: do its gains keep the funnel, with a margin?
            for w in ppsmc_sim::scenario::nominal_run_warnings(&s).map_err(|e| e.to_string())? {
                eprintln!("warning: {w}");
            }
            if feasibility {
                match design {
                    None => {
                        let r = ppsmc_sim::scenario::feasibility_report(&s, velocity_max, observer_error)
                            .map_err(|e| e.to_string())?;
                        println!("{r}");
                    }
                    // Any other plant: the designed law's rows.
                    Some(d) => {
                        let d = d.map_err(|e| e.to_string())?;
                        for l in &d.how {
                            println!("- {l}");
                        }
                        println!("\n{}", d.certificate);
                    }
                }
            }
            let text = ppsmc_sim::files::read_text(&file).map_err(|e| e.to_string())?;
            let sweep =
                if text.contains("[sweep") { Some(Sweep::load(&file).map_err(|e| e.to_string())?) } else { None };
            println!(
                "{}: ok: `{}`, {} joints ({} coordinates), controller `{}`{}",
                file.display(),
                s.name(),
                s.joints(),
                s.coordinates(),
                s.label(),
                sweep
                    .map(|w| format!(
                        ", sweep of {} runs x {} contenders: {}",
                        w.spec.runs,
                        w.contenders().len(),
                        w.needs()
                    ))
                    .unwrap_or_default()
            );
            Ok(0)
        }
        Command::Design { file, out, runs } => design(&file, out, runs),
        Command::Sweep { file, out, force, shard, runs, seed } => {
            let mut w = Sweep::load(&file).map_err(|e| e.to_string())?;
            if runs.is_some() || seed.is_some() {
                w.spec.runs = runs.unwrap_or(w.spec.runs);
                w.spec.seed = seed.unwrap_or(w.spec.seed);
                if w.spec.runs == 0 {
                    return Err("--runs: expected an integer >= 1".into());
                }
                w.check_size().map_err(|e| format!("--runs: {}", e.message()))?;
            }
            let out = out.unwrap_or_else(|| PathBuf::from("target/sweeps").join(sanitize(w.scenario.name())));
            let t0 = std::time::Instant::now();
            let r = w.run_to_dir(shard, &out, force, true).map_err(|e| e.to_string())?;
            if r.complete {
                eprintln!("{} holds the complete result of this sweep already: nothing to run", out.display());
            } else {
                eprintln!(
                    "{} records ({} run now{}) in {:.1} s on {} threads; outputs in {}",
                    r.records,
                    r.records - r.resumed,
                    if r.resumed > 0 {
                        format!(", {} kept from the interrupted run", r.resumed)
                    } else {
                        String::new()
                    },
                    t0.elapsed().as_secs_f64(),
                    rayon::current_num_threads(),
                    out.display()
                );
            }
            Ok(0)
        }
        Command::Merge { dirs, out, force } => {
            let r = merge_into(&dirs, &out, force).map_err(|e| e.to_string())?;
            eprintln!("merged {} shards ({} records, verified) into {}", dirs.len(), r.records, out.display());
            Ok(0)
        }
        Command::Kinds { section, markdown } => {
            let text = if markdown {
                ppsmc_sim::scenario::schema_markdown()
            } else {
                ppsmc_sim::scenario::schema_text(section.as_deref())?
            };
            print!("{text}");
            Ok(0)
        }
        Command::Paper { out, trace_every, no_tuning } => {
            if trace_every == 0 {
                return Err("--trace-every: expected an integer >= 1".into());
            }
            ppsmc_studies::reproduce::reproduce(&ppsmc_studies::reproduce::PaperArgs {
                out,
                trace_every,
                tuning: !no_tuning,
            })
            .map(|()| 0)
        }
        Command::Tune { wide, rmse_match } => {
            ppsmc_studies::tune::tune_baselines(wide, rmse_match).map(|()| 0).map_err(|e| e.to_string())
        }
    }
}

/// The folder `out` for the results of scenario `name`: created and checked writable before
/// any computation; refused if it holds anything but an earlier run of the same scenario,
/// unless `force`. The temporary folder of a killed run (`.ppsmc-run-<pid>`, its process gone)
/// is removed, one of a live process ignored; `force` removes every other process's.
fn prepare_run_dir(out: &Path, name: &str, force: bool) -> Result<(), String> {
    use ppsmc_sim::files::{OUTPUT_NAMES, ensure_writable_dir, entries_kept, remove_stale_temps};
    ensure_writable_dir(out).map_err(|e| e.to_string())?;
    remove_stale_temps(out, force).map_err(|e| e.to_string())?;
    let held = entries_kept(out).map_err(|e| e.to_string())?;
    if held.is_empty() || force {
        return Ok(());
    }
    let same = ppsmc_sim::files::read_text(&out.join("summary.json"))
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        .is_some_and(|s| s["runs"].as_array().is_some_and(|r| r.len() == 1 && r[0]["scenario"] == name));
    if same && held.iter().all(|n| OUTPUT_NAMES.contains(&n.as_str())) {
        return Ok(());
    }
    let shown: Vec<&str> = held.iter().take(5).map(|s| s.as_str()).collect();
    Err(format!(
        "{}: holds other results ({}{}), not an earlier run of `{name}`: give an empty or new --out, or --force \
         to replace ppsmc's outputs there",
        out.display(),
        shown.join(", "),
        if held.len() > 5 { ", …" } else { "" }
    ))
}

/// Runs one file; the output folder is checked first, the results are written into a
/// temporary folder inside it and renamed into place at the end (a failed or killed run leaves
/// the previous results as they were). The status: 0, or 3 / 4 for a diverged / refused run.
fn run(file: &Path, out: Option<PathBuf>, force: bool) -> Result<u8, String> {
    let s = Scenario::load(file).map_err(|e| e.to_string())?;
    let out = out.unwrap_or_else(|| PathBuf::from("target/scenarios").join(sanitize(s.name())));
    let existed = out.exists();
    prepare_run_dir(&out, s.name(), force)?;
    let tmp = out.join(format!(".ppsmc-run-{}", std::process::id()));
    let result = run_into(&s, &tmp);
    let status = result.and_then(|status| {
        ppsmc_sim::files::clear_outputs(&out).map_err(|e| e.to_string())?;
        ppsmc_sim::files::move_into(&tmp, &out).map_err(|e| e.to_string())?;
        Ok(status)
    });
    if status.is_err() {
        // Nothing written: the temporary folder goes, and the output folder if this run made it.
        let _ = std::fs::remove_dir_all(&tmp);
        if !existed {
            let _ = std::fs::remove_dir(&out);
        }
    }
    let status = status?;
    eprintln!("outputs in {}", out.display());
    Ok(status)
}

/// Runs `s` and writes its outputs into the fresh folder `dir`.
fn run_into(s: &Scenario, dir: &Path) -> Result<u8, String> {
    let streamed = s.spec_output().trace == TraceMode::Csv;
    let dir = OutputDir::create(dir).map_err(|e| e.to_string())?;
    let bar = spinner(s.name());
    let mut run = if streamed {
        // The trace's file name depends only on the scenario and its controller label.
        let name = format!("{}__{}.csv", sanitize(s.name()), sanitize(s.label()));
        let path = dir.traces().join(name);
        let f = std::fs::File::create(&path).map_err(|e| ppsmc_sim::files::at(&path, e).to_string())?;
        let mut f = std::io::BufWriter::new(f);
        let r = s.run_with(RunOptions { csv: Some(&mut f), ..Default::default() });
        std::io::Write::flush(&mut f).map_err(|e| ppsmc_sim::files::at(&path, e).to_string())?;
        r
    } else {
        s.run()
    }
    .map_err(|e| e.to_string())?;
    bar.finish_and_clear();
    let (status, ending) = if let ppsmc_sim::Outcome::Diverged { t, cause } = &run.outcome {
        let code = if matches!(cause, ppsmc_sim::Divergence::Refused(_)) { EXIT_REFUSED } else { EXIT_DIVERGED };
        run.record = run.record.clone().with("diverged_at", *t).with("divergence", cause.to_string());
        (code, format!(" DIVERGED at t = {t} s: {cause}"))
    } else {
        (0, String::new())
    };
    let m = &run.metrics;
    eprintln!(
        "{} {}: rmse {:.4?} violations {:?} over {} samples, max|τ| {:.1?}{ending}",
        run.record.scenario, run.record.controller, m.rmse, m.bound_violations, m.samples, m.max_abs_torque,
    );
    if !streamed && let Some(t) = &run.trace {
        let trace_path = dir.traces().join(run.record.trace_file_name());
        let mut buf = Vec::new();
        t.write_csv(1, &mut buf).map_err(|e| e.to_string())?;
        ppsmc_sim::files::write_atomic(&trace_path, &buf).map_err(|e| e.to_string())?;
        t.figures(&dir.figures(), &sanitize(s.name()), &run.record.controller).map_err(|e| e.to_string())?;
    }
    let summary = Summary { runs: vec![run.record.clone()], ..Summary::default() };
    let table = rmse_table_markdown(&summary.runs);
    dir.write_text("rmse_table.md", &table).map_err(|e| e.to_string())?;
    dir.write_summary(&summary).map_err(|e| e.to_string())?;
    println!("{table}");
    Ok(status)
}

fn spinner(name: &str) -> indicatif::ProgressBar {
    if std::io::IsTerminal::is_terminal(&std::io::stderr()) {
        let b = indicatif::ProgressBar::new_spinner();
        b.set_message(format!("running {name}"));
        b.enable_steady_tick(std::time::Duration::from_millis(120));
        b
    } else {
        indicatif::ProgressBar::hidden()
    }
}
