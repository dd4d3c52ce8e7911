//! `cranetwin reproduce`: runs the thesis scenarios named in the
//! manifest (`scenarios/reproduction.json`), measures each claim on its
//! run, redraws the thesis figures, and writes `docs/reproduction.md` with
//! one SVG per figure in `docs/reproduction/` — or, with `--check`,
//! compares all of that with the files on disk.
//!
//! The order of work is: parse and validate the manifest (cheap, and
//! every error names its manifest path), load and run each scenario once
//! (in parallel: the runs are independent and deterministic), evaluate,
//! render, then write or compare. Nothing is written unless everything
//! before succeeded.

mod manifest;
mod markdown;
mod output;
mod plot;
mod query;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use anyhow::{anyhow, bail, Context};
use cranetwin_twin::metrics::metrics;
use cranetwin_twin::{run_scenario, RunOutput, Scenario};
use serde_json::Value;

use manifest::{Claim, Figure, Manifest, Section};
use markdown::{ClaimRow, FigureEntry, Report, ScenarioEntry, SectionReport};
use output::File;
pub use output::Problem;
use query::Window;

pub struct Options {
    /// Folder of the scenario files.
    pub scenarios: PathBuf,
    /// The manifest; `None` is `SCENARIOS/reproduction.json`.
    pub manifest: Option<PathBuf>,
    /// The report; its figures go to the folder of the same stem beside it.
    pub out: PathBuf,
    pub check: bool,
}

pub enum Outcome {
    Written(output::Written),
    /// `--check` found every file as generated.
    UpToDate {
        files: usize,
    },
    /// `--check` found these.
    Stale(Vec<Problem>),
}

/// One scenario file, run.
struct Run {
    scenario: Scenario,
    output: RunOutput,
    metrics: Value,
}

pub fn reproduce(opts: &Options) -> anyhow::Result<Outcome> {
    let manifest_path = opts
        .manifest
        .clone()
        .unwrap_or_else(|| opts.scenarios.join("reproduction.json"));
    let in_manifest = || format!("manifest {}", manifest_path.display());
    let text = std::fs::read_to_string(&manifest_path)
        .with_context(|| format!("reading {}", manifest_path.display()))?;
    let m = manifest::parse(&text).with_context(in_manifest)?;
    m.validate().with_context(in_manifest)?;
    let runs = run_all(&m, &opts.scenarios).with_context(in_manifest)?;

    let out_dir = opts.out.parent().unwrap_or(Path::new("")).to_path_buf();
    let stem = opts
        .out
        .file_stem()
        .ok_or_else(|| anyhow!("--out {}: not a file name", opts.out.display()))?
        .to_string_lossy()
        .into_owned();
    let figures_dir = out_dir.join(&stem);
    let cwd = std::env::current_dir().context("reading the current directory")?;
    let link = |to: &Path| output::relative_link(&cwd, &out_dir, to);

    let mut files = Vec::new();
    let mut sections = Vec::new();
    for (i, section) in m.sections.iter().enumerate() {
        let at = format!("sections[{i}]");
        let mut figures = Vec::new();
        for (k, f) in section.figures.iter().enumerate() {
            let svg = figure(f, &runs, &format!("{at}.figures[{k}]")).with_context(in_manifest)?;
            files.push(File {
                path: figures_dir.join(format!("{}.svg", f.id)),
                text: svg,
            });
            figures.push(FigureEntry {
                thesis_figure: f.thesis_figure.clone(),
                caption: f.caption.clone(),
                link: format!("{stem}/{}.svg", f.id),
            });
        }
        let claims = section
            .claims
            .iter()
            .enumerate()
            .map(|(j, c)| claim(c, &runs, &format!("{at}.claims[{j}]")))
            .collect::<anyhow::Result<Vec<_>>>()
            .with_context(in_manifest)?;
        sections.push(section_report(section, &runs, claims, figures, &|f| {
            link(&opts.scenarios.join(f))
        }));
    }
    let report = Report {
        manifest_link: link(&manifest_path),
        figures_link: format!("{stem}/"),
        sections,
    };
    files.insert(
        0,
        File {
            path: opts.out.clone(),
            text: markdown::render(&report),
        },
    );

    if opts.check {
        let problems = output::check(&files, &figures_dir)?;
        Ok(if problems.is_empty() {
            Outcome::UpToDate { files: files.len() }
        } else {
            Outcome::Stale(problems)
        })
    } else {
        Ok(Outcome::Written(output::write(&files, &figures_dir)?))
    }
}

/// Loads every scenario file the manifest lists and runs each once.
fn run_all(m: &Manifest, dir: &Path) -> anyhow::Result<BTreeMap<String, Run>> {
    let mut loaded: Vec<(String, Scenario)> = Vec::new();
    for (i, section) in m.sections.iter().enumerate() {
        for (j, file) in section.scenarios.iter().enumerate() {
            if loaded.iter().any(|(f, _)| f == file) {
                continue;
            }
            let path = dir.join(file);
            let at = format!("sections[{i}].scenarios[{j}]");
            let text = std::fs::read_to_string(&path)
                .with_context(|| format!("{at}: reading {}", path.display()))?;
            let scenario: Scenario = serde_json::from_str(&text)
                .with_context(|| format!("{at}: {} is not a valid scenario", path.display()))?;
            loaded.push((file.clone(), scenario));
        }
    }
    let outputs = parallel_map(&loaded, |(_, s)| run_scenario(s));
    let mut runs = BTreeMap::new();
    for ((file, scenario), output) in loaded.into_iter().zip(outputs) {
        let output = output.with_context(|| format!("running {file}"))?;
        let metrics = serde_json::to_value(metrics(&output))?;
        runs.insert(
            file,
            Run {
                scenario,
                output,
                metrics,
            },
        );
    }
    Ok(runs)
}

/// `f` over `items` on as many threads as the machine has cores, results
/// in input order.
fn parallel_map<T: Sync, R: Send>(items: &[T], f: impl Fn(&T) -> R + Sync) -> Vec<R> {
    let workers = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .min(items.len())
        .max(1);
    let next = AtomicUsize::new(0);
    let mut results: Vec<Option<R>> = (0..items.len()).map(|_| None).collect();
    std::thread::scope(|scope| {
        let handles: Vec<_> = (0..workers)
            .map(|_| {
                scope.spawn(|| {
                    let mut mine = Vec::new();
                    loop {
                        let k = next.fetch_add(1, Ordering::Relaxed);
                        if k >= items.len() {
                            break mine;
                        }
                        mine.push((k, f(&items[k])));
                    }
                })
            })
            .collect();
        for h in handles {
            match h.join() {
                Ok(done) => done.into_iter().for_each(|(k, r)| results[k] = Some(r)),
                Err(panic) => std::panic::resume_unwind(panic),
            }
        }
    });
    results
        .into_iter()
        .map(|r| r.expect("every item is taken by one worker"))
        .collect()
}

/// `v` with `decimals` decimals; a value that rounds to zero prints
/// without a sign.
fn format_number(v: f64, decimals: usize) -> String {
    let s = format!("{v:.decimals$}");
    match s.strip_prefix('-') {
        Some(rest) if rest.chars().all(|c| c == '0' || c == '.') => rest.to_string(),
        _ => s,
    }
}

fn claim(c: &Claim, runs: &BTreeMap<String, Run>, at: &str) -> anyhow::Result<ClaimRow> {
    let (ours, measured) = match &c.ours {
        None => (None, None),
        Some(spec) => {
            let under = format!("{at}.ours");
            let fail = |e: query::FieldError| anyhow!("{}: {e}", e.path_under(&under));
            let q = spec.parse().map_err(fail)?;
            let run = &runs[&spec.scenario];
            let value = q.evaluate(&run.output, &run.metrics).map_err(fail)?;
            let decimals = c.format.unwrap_or(3);
            let unit = if c.unit.is_empty() {
                String::new()
            } else {
                format!(" {}", c.unit)
            };
            if let Some(e) = c.expect {
                let inside = value.is_some_and(|v| {
                    e.min.is_none_or(|lo| v >= lo) && e.max.is_none_or(|hi| v <= hi)
                });
                if !inside {
                    bail!(
                        "{at}.expect: ours is {} but the note assumes [{}, {}]; \
                         review the note, then the bounds",
                        value.map_or("not reached in the run".into(), |v| format!("{v}")),
                        e.min.map_or("−∞".into(), |v| v.to_string()),
                        e.max.map_or("∞".into(), |v| v.to_string()),
                    );
                }
            }
            let text = match value {
                Some(v) => format!("{}{unit}", format_number(v, decimals)),
                None => "not reached in the run".to_string(),
            };
            (
                Some(text),
                Some(format!(
                    "{}; run `{}`",
                    q.describe(&run.output),
                    run.scenario.name
                )),
            )
        }
    };
    Ok(ClaimRow {
        thesis: c.thesis.clone(),
        thesis_value: c.thesis_value.clone(),
        ours,
        measured,
        note: c.note.clone(),
    })
}

fn figure(f: &Figure, runs: &BTreeMap<String, Run>, at: &str) -> anyhow::Result<String> {
    let mut panels = Vec::new();
    for (p, panel) in f.panels.iter().enumerate() {
        let at = format!("{at}.panels[{p}]");
        let window = Window {
            from_s: panel.from_s,
            to_s: panel.to_s,
        };
        let scale = panel.scale.unwrap_or(1.0);
        let mut series = Vec::new();
        for (l, line) in panel.lines.iter().enumerate() {
            let at_line = format!("{at}.lines[{l}]");
            let fail = |e: query::FieldError| anyhow!("{}: {e}", e.path_under(&at_line));
            let run = &runs[&line.scenario].output;
            let t = query::column(run, "t_s", "").map_err(fail)?;
            let y = query::column(run, &line.column, "column").map_err(fail)?;
            let minus = match &line.minus {
                Some(c) => Some(query::column(run, c, "minus").map_err(fail)?),
                None => None,
            };
            let x = match &line.against {
                Some(c) => query::column(run, c, "against").map_err(fail)?,
                None => t.clone(),
            };
            let range = query::window_indices(&t, window)
                .map_err(|e| anyhow!("{}: {e} (run {})", e.path_under(&at), run.scenario))?;
            let points: Vec<(f64, f64)> = range
                .map(|k| {
                    let v = y[k] - minus.as_ref().map_or(0.0, |m| m[k]);
                    (x[k], v * scale)
                })
                .filter(|(a, b)| a.is_finite() && b.is_finite())
                .collect();
            series.push(plot::Series {
                label: line.label.clone(),
                points: plot::decimate(&points, plot::MAX_POINTS),
            });
        }
        let time = panel.lines.iter().all(|l| l.against.is_none());
        panels.push(plot::PanelData {
            title: panel.title.clone(),
            x_label: panel.x_label.clone().unwrap_or_else(|| "t (s)".into()),
            y_label: panel.y_label.clone(),
            x_is_time: time,
            series,
        });
    }
    plot::figure_svg(
        &format!("{} (ours): {}", f.thesis_figure, f.caption),
        &panels,
    )
    .with_context(|| at.to_string())
}

fn section_report(
    s: &Section,
    runs: &BTreeMap<String, Run>,
    claims: Vec<ClaimRow>,
    figures: Vec<FigureEntry>,
    link: &dyn Fn(&str) -> String,
) -> SectionReport {
    SectionReport {
        id: s.id.clone(),
        title: s.title.clone(),
        thesis_lines: s.thesis_lines.clone(),
        scenarios: s
            .scenarios
            .iter()
            .map(|f| {
                let run = &runs[f];
                ScenarioEntry {
                    file: f.clone(),
                    link: link(f),
                    name: run.scenario.name.clone(),
                    description: run.scenario.description.clone(),
                    fault: run
                        .output
                        .fault
                        .as_ref()
                        .map(|f| format!("at t = {} s, {}", f.t_s, f.reason)),
                }
            })
            .collect(),
        claims,
        not_reproduced: s
            .not_reproduced
            .iter()
            .map(|n| (n.thesis.clone(), n.reason.clone()))
            .collect(),
        figures,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_have_fixed_decimals_and_no_negative_zero() {
        assert_eq!(format_number(0.012345, 3), "0.012");
        assert_eq!(format_number(-0.0001, 3), "0.000");
        assert_eq!(format_number(-0.002, 3), "-0.002");
        assert_eq!(format_number(2570.0, 0), "2570");
        assert_eq!(format_number(-0.4, 0), "0");
    }

    #[test]
    fn parallel_map_keeps_order() {
        let items: Vec<u64> = (0..37).collect();
        assert_eq!(
            parallel_map(&items, |x| x * x),
            items.iter().map(|x| x * x).collect::<Vec<_>>()
        );
        assert!(parallel_map(&Vec::<u64>::new(), |x| *x).is_empty());
    }
}
