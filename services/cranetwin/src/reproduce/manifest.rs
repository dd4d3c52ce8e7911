//! The reproduction manifest, `scenarios/reproduction.json`: the thesis's
//! results in thesis order, each section naming the scenario files it
//! runs, the figures it redraws and the claims it checks. Adding a
//! thesis result is an edit of this file, never of the code.
//!
//! Every struct denies unknown fields: a misspelt key in a hand-edited
//! file must fail loudly, not be ignored. [`Manifest::validate`] checks
//! what serde cannot (one query kind per claim, scenarios that a section
//! uses but does not list, file-safe figure ids) before anything runs.

use std::collections::BTreeSet;

use anyhow::bail;
use serde::Deserialize;

use super::query::QuerySpec;

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    pub sections: Vec<Section>,
}

/// One results section of the thesis (e.g. Sec. 4.4.4).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Section {
    /// The thesis's section number, e.g. "4.4.4".
    pub id: String,
    pub title: String,
    /// Where the section's results are in the thesis text, e.g. "1264-1339".
    #[serde(default)]
    pub thesis_lines: Option<String>,
    /// Scenario file names in the scenarios folder, run once each.
    pub scenarios: Vec<String>,
    #[serde(default)]
    pub claims: Vec<Claim>,
    #[serde(default)]
    pub figures: Vec<Figure>,
    /// Thesis statements this section does not check, and why: listed in
    /// the report so that its silence on them is not taken for agreement.
    #[serde(default)]
    pub not_reproduced: Vec<NotReproduced>,
}

/// A thesis result beside ours.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Claim {
    /// The thesis's statement, quoted or paraphrased, with its line.
    pub thesis: String,
    /// The thesis's number as printed ("≈ 7 s", "0.03 rad", or words
    /// where it gives none).
    pub thesis_value: String,
    /// How we measure it; absent only for a claim checked by other means,
    /// which the note then states.
    #[serde(default)]
    pub ours: Option<QuerySpec>,
    #[serde(default)]
    pub unit: String,
    /// Decimals of our value; required with `ours`.
    #[serde(default)]
    pub format: Option<usize>,
    /// Bounds our value must stay within for the note to hold. When a
    /// change to the physics or a controller moves the value outside,
    /// `reproduce` fails instead of printing a note that no longer fits.
    #[serde(default)]
    pub expect: Option<Expect>,
    /// Why ours differs (thesis typo, unstated detail, our choice), or
    /// "agrees".
    pub note: String,
}

#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Expect {
    #[serde(default)]
    pub min: Option<f64>,
    #[serde(default)]
    pub max: Option<f64>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NotReproduced {
    pub thesis: String,
    pub reason: String,
}

/// A thesis figure, redrawn from our runs: one SVG, panels stacked.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Figure {
    /// File stem of the SVG, e.g. "fig-4.3".
    pub id: String,
    /// "Fig. 4.3".
    pub thesis_figure: String,
    pub caption: String,
    pub panels: Vec<Panel>,
}

/// One plot: lines of one or more runs against time (or, for a path,
/// against another column).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Panel {
    /// E.g. "(a) Trolley position".
    pub title: String,
    /// With its unit, e.g. "x (m)"; SI, and naming `scale` if one is set.
    pub y_label: String,
    /// Defaults to "t (s)"; required when a line is drawn `against`
    /// another column.
    #[serde(default)]
    pub x_label: Option<String>,
    /// Factor applied to every y value.
    #[serde(default)]
    pub scale: Option<f64>,
    /// Time window, inclusive; defaults to the whole run.
    #[serde(default)]
    pub from_s: Option<f64>,
    #[serde(default)]
    pub to_s: Option<f64>,
    pub lines: Vec<Line>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Line {
    /// A file name from the section's `scenarios`.
    pub scenario: String,
    /// Trajectory column for y.
    pub column: String,
    /// Column subtracted from `column` (a tracking error, `x − x_ref`).
    #[serde(default)]
    pub minus: Option<String>,
    /// Column for x instead of time (a path in the plane, `y` against `x`).
    #[serde(default)]
    pub against: Option<String>,
    /// The legend's name for the line.
    pub label: String,
}

/// Parses the manifest; a failure names the field (`sections[2].claims[1].ours`).
pub fn parse(text: &str) -> anyhow::Result<Manifest> {
    let de = &mut serde_json::Deserializer::from_str(text);
    serde_path_to_error::deserialize(de).map_err(|e| {
        let path = e.path().to_string();
        anyhow::anyhow!("{path}: {}", e.into_inner())
    })
}

/// A name that is safe as a file name in a folder: letters, digits, '-',
/// '_', '.', not starting with '.'.
pub fn is_file_name(s: &str) -> bool {
    !s.is_empty()
        && !s.starts_with('.')
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.'))
}

impl Manifest {
    /// The checks serde cannot make; each error names its manifest path.
    pub fn validate(&self) -> anyhow::Result<()> {
        if self.sections.is_empty() {
            bail!("sections: the manifest lists no section");
        }
        let mut figure_ids = BTreeSet::new();
        for (i, section) in self.sections.iter().enumerate() {
            let at = format!("sections[{i}]");
            section.validate(&at, &mut figure_ids)?;
        }
        Ok(())
    }
}

impl Section {
    fn validate(&self, at: &str, figure_ids: &mut BTreeSet<String>) -> anyhow::Result<()> {
        if self.scenarios.is_empty() {
            bail!("{at}.scenarios: a section runs at least one scenario");
        }
        let mut listed = BTreeSet::new();
        for (j, s) in self.scenarios.iter().enumerate() {
            if !is_file_name(s) || !s.ends_with(".json") {
                bail!("{at}.scenarios[{j}]: {s:?} is not a scenario file name (NAME.json)");
            }
            if !listed.insert(s.as_str()) {
                bail!("{at}.scenarios[{j}]: {s:?} is listed twice");
            }
        }
        let uses = |path: String, s: &str| -> anyhow::Result<()> {
            if !listed.contains(s) {
                bail!(
                    "{path}: scenario {s:?} is not in {at}.scenarios ({})",
                    self.scenarios.join(", ")
                );
            }
            Ok(())
        };
        for (j, c) in self.claims.iter().enumerate() {
            let at = format!("{at}.claims[{j}]");
            if c.note.trim().is_empty() {
                bail!("{at}.note: every claim says why ours differs, or that it agrees");
            }
            match (&c.ours, c.format) {
                (Some(q), Some(_)) => {
                    uses(format!("{at}.ours.scenario"), &q.scenario)?;
                    q.parse().map_err(|e| {
                        anyhow::anyhow!("{}: {e}", e.path_under(&format!("{at}.ours")))
                    })?;
                }
                (Some(_), None) => bail!("{at}.format: a claim with a query gives its decimals"),
                (None, Some(_)) => bail!("{at}.format: only a claim with a query (ours) has one"),
                (None, None) => {
                    if c.expect.is_some() {
                        bail!("{at}.expect: only a claim with a query (ours) has bounds");
                    }
                }
            }
            if let Some(e) = c.expect {
                match (e.min, e.max) {
                    (None, None) => bail!("{at}.expect: give min, max or both"),
                    (Some(a), Some(b)) if a > b => bail!("{at}.expect: min {a} > max {b}"),
                    _ => {}
                }
            }
        }
        for (k, f) in self.figures.iter().enumerate() {
            let at = format!("{at}.figures[{k}]");
            if !is_file_name(&f.id) {
                bail!(
                    "{at}.id: {:?} must be a file name of letters, digits, '-', '_' and '.'",
                    f.id
                );
            }
            if !figure_ids.insert(f.id.clone()) {
                bail!("{at}.id: figure {:?} appears twice in the manifest", f.id);
            }
            if f.panels.is_empty() {
                bail!("{at}.panels: a figure has at least one panel");
            }
            for (p, panel) in f.panels.iter().enumerate() {
                let at = format!("{at}.panels[{p}]");
                if panel.lines.is_empty() {
                    bail!("{at}.lines: a panel draws at least one line");
                }
                if let Some(s) = panel.scale {
                    if !s.is_finite() || s == 0.0 {
                        bail!("{at}.scale: must be a finite, non-zero factor");
                    }
                }
                for (name, v) in [("from_s", panel.from_s), ("to_s", panel.to_s)] {
                    if v.is_some_and(|v| !v.is_finite()) {
                        bail!("{at}.{name}: must be a finite time");
                    }
                }
                if let (Some(a), Some(b)) = (panel.from_s, panel.to_s) {
                    if a >= b {
                        bail!("{at}.to_s: the window ends ({b} s) before it starts ({a} s)");
                    }
                }
                for (l, line) in panel.lines.iter().enumerate() {
                    uses(format!("{at}.lines[{l}].scenario"), &line.scenario)?;
                    if line.against.is_some() && panel.x_label.is_none() {
                        bail!(
                            "{at}.x_label: lines[{l}] is drawn against {:?}, so the panel names its x axis",
                            line.against.as_deref().unwrap_or_default()
                        );
                    }
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn manifest(claims: &str, figures: &str) -> String {
        format!(
            r#"{{"sections": [{{"id": "4.4.4", "title": "t", "scenarios": ["a.json"],
                "claims": {claims}, "figures": {figures}}}]}}"#
        )
    }

    fn error(text: &str) -> String {
        match parse(text).and_then(|m| m.validate()) {
            Ok(()) => panic!("accepted: {text}"),
            Err(e) => format!("{e:#}"),
        }
    }

    #[test]
    fn parse_errors_name_the_field() {
        let e = error(&manifest(
            r#"[{"thesis": "t", "thesis_value": "v", "note": "n", "format": 2,
                "ours": {"scenario": "a.json", "maxabs": "x"}}]"#,
            "[]",
        ));
        assert!(
            e.starts_with("sections[0].claims[0].ours.maxabs: unknown field"),
            "{e}"
        );
    }

    #[test]
    fn validation_names_the_path() {
        let claim = |ours: &str| {
            manifest(
                &format!(
                    r#"[{{"thesis": "t", "thesis_value": "v", "note": "n", "format": 2, "ours": {ours}}}]"#
                ),
                "[]",
            )
        };
        let e = error(&claim(r#"{"scenario": "b.json", "max_abs": "x"}"#));
        assert!(e.contains("sections[0].claims[0].ours.scenario: scenario \"b.json\" is not in sections[0].scenarios"), "{e}");
        let e = error(&claim(
            r#"{"scenario": "a.json", "max_abs": "x", "t_s": 1}"#,
        ));
        assert!(
            e.contains("sections[0].claims[0].ours.t_s: max_abs takes no t_s"),
            "{e}"
        );
        let e = error(&manifest(
            r#"[{"thesis": "t", "thesis_value": "v", "note": "n", "ours": {"scenario": "a.json", "max_abs": "x"}}]"#,
            "[]",
        ));
        assert!(e.contains("sections[0].claims[0].format"), "{e}");
        let line = r#"{"scenario": "a.json", "column": "y", "against": "x", "label": "path"}"#;
        let e = error(&manifest(
            "[]",
            &format!(
                r#"[{{"id": "fig-4.9", "thesis_figure": "Fig. 4.9", "caption": "c",
                "panels": [{{"title": "(b)", "y_label": "y (m)", "lines": [{line}]}}]}}]"#
            ),
        ));
        assert!(
            e.contains("sections[0].figures[0].panels[0].x_label"),
            "{e}"
        );
        let e = error(&manifest(
            "[]",
            r#"[{"id": "../fig", "thesis_figure": "Fig. 4.9", "caption": "c", "panels": []}]"#,
        ));
        assert!(e.contains("sections[0].figures[0].id"), "{e}");
    }

    #[test]
    fn file_names() {
        assert!(is_file_name("fig-4.3"));
        assert!(is_file_name("4.4.4-afsmc-lab-gantry-2d.json"));
        assert!(!is_file_name("../fig"));
        assert!(!is_file_name(".hidden"));
        assert!(!is_file_name("a/b.json"));
        assert!(!is_file_name(""));
    }
}
