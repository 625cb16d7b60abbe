//! Scenario files and Monte Carlo sweeps.

mod design;
mod erased;
mod hardened;
mod kinds;
mod scenario_files;
mod sweep;
