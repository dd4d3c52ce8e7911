//! `cranetwin simulate FILE`: run a scenario, write its trajectory and
//! metrics.

use std::path::Path;

use anyhow::Context;
use cranetwin_twin::csv::trajectory_csv;
use cranetwin_twin::metrics::{metrics, Metrics};
use cranetwin_twin::{run_scenario, Scenario};

/// Runs the scenario in `text`; writes `DIR/NAME.csv` and
/// `DIR/NAME.metrics.json`. Returns the metrics and whether the run faulted.
pub fn simulate(text: &str, dir: &Path) -> anyhow::Result<(Metrics, bool)> {
    let scenario: Scenario = serde_json::from_str(text).context("invalid scenario")?;
    let safe = scenario
        .name
        .chars()
        .all(|c| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.'))
        && !scenario.name.is_empty()
        && !scenario.name.starts_with('.');
    if !safe {
        anyhow::bail!(
            "name: {:?} must be a file name of letters, digits, '-', '_' and '.'",
            scenario.name
        );
    }
    let run = run_scenario(&scenario)?;
    let m = metrics(&run);
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let csv_path = dir.join(format!("{}.csv", scenario.name));
    std::fs::write(&csv_path, trajectory_csv(&run))
        .with_context(|| format!("writing {}", csv_path.display()))?;
    let json_path = dir.join(format!("{}.metrics.json", scenario.name));
    std::fs::write(&json_path, serde_json::to_string_pretty(&m)? + "\n")
        .with_context(|| format!("writing {}", json_path.display()))?;
    let faulted = m.fault.is_some();
    Ok((m, faulted))
}
