//! `cranetwin reproduce` through the real binary: the checked-in report
//! and figures are what the current code produces from the current
//! scenarios; every scenario file is in the manifest; a broken manifest
//! is refused with its path; writing and `--check` agree.

mod common;

use std::path::{Path, PathBuf};

use common::{cranetwin_in, repo_root};
use serde_json::Value;

const REGENERATE: &str = "cargo run --release -p cranetwin -- reproduce";

fn manifest() -> Value {
    let text = std::fs::read_to_string(repo_root().join("scenarios/reproduction.json"))
        .expect("read scenarios/reproduction.json");
    serde_json::from_str(&text).expect("the manifest is JSON")
}

/// A scratch folder for one test, empty.
fn scratch(name: &str) -> PathBuf {
    let dir =
        std::env::temp_dir().join(format!("cranetwin-reproduce-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn path_str(p: &Path) -> &str {
    p.to_str().expect("temporary paths are UTF-8")
}

#[test]
fn checked_in_reproduction_is_up_to_date() {
    let run = cranetwin_in(&repo_root(), &["reproduce", "--check"], "");
    assert_eq!(
        run.status, 0,
        "docs/reproduction.md or its figures are stale; run `{REGENERATE}` and commit the result.\n\
         stdout:\n{}\nstderr:\n{}",
        run.stdout, run.stderr
    );
    assert!(run.stdout.starts_with("up to date:"), "{}", run.stdout);
}

#[test]
fn every_scenario_file_is_in_the_manifest() {
    let listed: Vec<String> = manifest()["sections"]
        .as_array()
        .expect("sections")
        .iter()
        .flat_map(|s| s["scenarios"].as_array().expect("scenarios").iter())
        .map(|f| f.as_str().expect("a file name").to_string())
        .collect();
    let mut files: Vec<String> = std::fs::read_dir(repo_root().join("scenarios"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|f| f.ends_with(".json") && f != "reproduction.json")
        .collect();
    files.sort();
    assert!(!files.is_empty());
    let forgotten: Vec<&String> = files.iter().filter(|f| !listed.contains(f)).collect();
    assert!(
        forgotten.is_empty(),
        "scenario files no section of scenarios/reproduction.json runs: {forgotten:?}; \
         add them to the section of the thesis result they reproduce"
    );
}

/// Runs `reproduce --check` on a copy of the manifest changed by `edit`;
/// returns the exit status and standard error.
fn with_edited_manifest(name: &str, edit: impl FnOnce(&mut Value)) -> (i32, String) {
    let mut m = manifest();
    edit(&mut m);
    let dir = scratch(name);
    let path = dir.join("reproduction.json");
    std::fs::write(&path, serde_json::to_string_pretty(&m).unwrap()).unwrap();
    let run = cranetwin_in(
        &repo_root(),
        &["reproduce", "--manifest", path_str(&path), "--check"],
        "",
    );
    std::fs::remove_dir_all(&dir).unwrap();
    (run.status, run.stderr)
}

#[test]
fn a_bad_claim_column_is_named_by_its_manifest_path() {
    let (status, stderr) = with_edited_manifest("claim", |m| {
        let claim = &mut m["sections"][0]["claims"][0];
        let scenario = claim["ours"]["scenario"].clone();
        claim["ours"] = serde_json::json!({"scenario": scenario, "max_abs": "no_such_column"});
    });
    assert_eq!(status, 2, "{stderr}");
    assert!(
        stderr.contains("sections[0].claims[0].ours.max_abs: no column \"no_such_column\""),
        "{stderr}"
    );
    assert!(stderr.contains("its columns are t_s, x, phi"), "{stderr}");
}

#[test]
fn a_bad_figure_column_is_named_by_its_manifest_path() {
    let (status, stderr) = with_edited_manifest("figure", |m| {
        m["sections"][1]["figures"][0]["panels"][0]["lines"][0]["column"] = "thetax".into();
    });
    assert_eq!(status, 2, "{stderr}");
    assert!(
        stderr.contains("sections[1].figures[0].panels[0].lines[0].column: no column \"thetax\""),
        "{stderr}"
    );
}

#[test]
fn unknown_scenarios_and_keys_are_named_by_their_manifest_path() {
    let (status, stderr) = with_edited_manifest("scenario", |m| {
        m["sections"][0]["claims"][1]["ours"]["scenario"] =
            "4.5.4-observer-2smc-lab-gantry-3d.json".into();
    });
    assert_eq!(status, 2, "{stderr}");
    assert!(
        stderr.contains("sections[0].claims[1].ours.scenario: scenario \"4.5.4-observer-2smc-lab-gantry-3d.json\" is not in sections[0].scenarios"),
        "{stderr}"
    );
    let (status, stderr) = with_edited_manifest("key", |m| {
        m["sections"][1]["claims"][0]["ours"]["valueat"] = "y".into();
    });
    assert_eq!(status, 2, "{stderr}");
    assert!(
        stderr.contains("sections[1].claims[0].ours.valueat: unknown field `valueat`"),
        "{stderr}"
    );
}

#[test]
fn write_then_check_agree_and_check_lists_every_problem() {
    let dir = scratch("write");
    let report = dir.join("report.md");
    let args = ["reproduce", "--out", path_str(&report)];
    let first = cranetwin_in(&repo_root(), &args, "");
    assert_eq!(first.status, 0, "{}", first.stderr);
    let figures = dir.join("report");
    let n_figures: usize = manifest()["sections"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["figures"].as_array().map_or(0, Vec::len))
        .sum();
    let svgs: Vec<_> = std::fs::read_dir(&figures).unwrap().collect();
    assert_eq!(svgs.len(), n_figures, "one SVG per figure of the manifest");
    for svg in std::fs::read_dir(&figures).unwrap() {
        let len = svg.unwrap().metadata().unwrap().len();
        assert!(len < 200_000, "an SVG of {len} bytes");
    }
    let md = std::fs::read_to_string(&report).unwrap();
    assert!(
        md.contains("](report/fig-4.3.svg)"),
        "figure links are relative"
    );
    assert!(
        !md.contains(path_str(&dir)),
        "no absolute path in the report"
    );

    // The same inputs give the same bytes: a second run changes nothing.
    let second = cranetwin_in(&repo_root(), &args, "");
    let all = format!("0 file(s) written, {} unchanged, 0 removed", n_figures + 1);
    assert!(second.stdout.contains(&all), "{}", second.stdout);

    let check = ["reproduce", "--out", path_str(&report), "--check"];
    assert_eq!(cranetwin_in(&repo_root(), &check, "").status, 0);

    std::fs::write(&report, md.replace("Sec. 4.4.4", "Sec. 4.4.5")).unwrap();
    std::fs::remove_file(figures.join("fig-4.8.svg")).unwrap();
    std::fs::write(figures.join("fig-9.9.svg"), "<svg/>").unwrap();
    let stale = cranetwin_in(&repo_root(), &check, "");
    assert_eq!(stale.status, 1, "{}", stale.stderr);
    for line in [
        format!("stale: {}", report.display()),
        format!("missing: {}", figures.join("fig-4.8.svg").display()),
        format!("extra: {}", figures.join("fig-9.9.svg").display()),
    ] {
        assert!(
            stale.stderr.contains(&line),
            "{line} not in {}",
            stale.stderr
        );
    }
    // --check changed nothing.
    assert!(figures.join("fig-9.9.svg").exists());
    assert!(!figures.join("fig-4.8.svg").exists());

    // Writing repairs all three, removing the SVG no figure produces.
    let repaired = cranetwin_in(&repo_root(), &args, "");
    let fixed = format!("2 file(s) written, {} unchanged, 1 removed", n_figures - 1);
    assert!(repaired.stdout.contains(&fixed), "{}", repaired.stdout);
    assert_eq!(cranetwin_in(&repo_root(), &check, "").status, 0);
    std::fs::remove_dir_all(&dir).unwrap();
}
