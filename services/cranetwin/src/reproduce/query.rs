//! A claim's query: one number measured on one scenario run, written in
//! the manifest as data so that a new thesis result is a manifest edit,
//! not code.
//!
//! Time windows are inclusive and must lie inside the run: a window past
//! the end would otherwise quietly measure less than the manifest says.

use std::fmt::Write as _;

use cranetwin_twin::RunOutput;
use serde::Deserialize;
use serde_json::Value;

/// A query as written in the manifest: the scenario it reads and exactly
/// one kind key (`metric`, `max_abs`, …) with the parameters that kind
/// takes. Flat rather than a serde enum so that serde names a misspelt
/// key (`deny_unknown_fields`) and [`QuerySpec::parse`] names a missing
/// or misplaced one.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct QuerySpec {
    /// A file name from the section's `scenarios`.
    pub scenario: String,
    /// JSON pointer into the run's metrics (`crates/twin/src/metrics.rs`).
    #[serde(default)]
    pub metric: Option<String>,
    #[serde(default)]
    pub max_abs: Option<String>,
    #[serde(default)]
    pub mean: Option<String>,
    #[serde(default)]
    pub value_at: Option<String>,
    /// `[COL, REF_COL]`.
    #[serde(default)]
    pub max_abs_error: Option<[String; 2]>,
    /// `[COL, REF_COL]`.
    #[serde(default)]
    pub settles_within: Option<[String; 2]>,
    #[serde(default)]
    pub first_below: Option<String>,
    #[serde(default)]
    pub from_s: Option<f64>,
    #[serde(default)]
    pub to_s: Option<f64>,
    #[serde(default)]
    pub t_s: Option<f64>,
    #[serde(default)]
    pub band: Option<f64>,
}

/// An inclusive time window; `None` ends are the run's own.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Window {
    pub from_s: Option<f64>,
    pub to_s: Option<f64>,
}

/// A validated query.
#[derive(Debug, Clone, PartialEq)]
pub enum Query {
    /// A number (or null) in the serialised `Metrics`.
    Metric { pointer: String },
    /// `max |COL|` over the window.
    MaxAbs { column: String, window: Window },
    /// Mean of COL over the window.
    Mean { column: String, window: Window },
    /// COL at the sample nearest to `t_s`.
    ValueAt { column: String, t_s: f64 },
    /// `max |COL − REF|` over the window.
    MaxAbsError {
        column: String,
        reference: String,
        window: Window,
    },
    /// First time after which `|COL − REF| ≤ band` to the end of the run.
    SettlesWithin {
        column: String,
        reference: String,
        band: f64,
    },
    /// First time `|COL| ≤ band`.
    FirstBelow { column: String, band: f64 },
}

/// A query that cannot be parsed or answered, and the field at fault,
/// relative to the query (`max_abs`, `max_abs_error[1]`, `t_s`; empty for
/// the query as a whole). The caller prefixes the manifest path.
#[derive(Debug, Clone, PartialEq)]
pub struct FieldError {
    pub field: String,
    pub message: String,
}

impl std::fmt::Display for FieldError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for FieldError {}

impl FieldError {
    fn new(field: impl Into<String>, message: impl Into<String>) -> Self {
        FieldError {
            field: field.into(),
            message: message.into(),
        }
    }

    /// `path.field`, or `path` when the error is about the whole query.
    pub fn path_under(&self, path: &str) -> String {
        if self.field.is_empty() {
            path.to_string()
        } else {
            format!("{path}.{}", self.field)
        }
    }
}

const KINDS: &str = "metric, max_abs, mean, value_at, max_abs_error, settles_within or first_below";

impl QuerySpec {
    /// Checks that exactly one kind is given, with the parameters it takes
    /// and no others.
    pub fn parse(&self) -> Result<Query, FieldError> {
        let present: Vec<&str> = [
            ("metric", self.metric.is_some()),
            ("max_abs", self.max_abs.is_some()),
            ("mean", self.mean.is_some()),
            ("value_at", self.value_at.is_some()),
            ("max_abs_error", self.max_abs_error.is_some()),
            ("settles_within", self.settles_within.is_some()),
            ("first_below", self.first_below.is_some()),
        ]
        .into_iter()
        .filter_map(|(k, p)| p.then_some(k))
        .collect();
        let kind = match present.as_slice() {
            [] => return Err(FieldError::new("", format!("needs one of {KINDS}"))),
            [k] => *k,
            [a, b, ..] => {
                return Err(FieldError::new(
                    *b,
                    format!("a query has one kind; this one also has {a}"),
                ))
            }
        };
        let windowed = matches!(kind, "max_abs" | "mean" | "max_abs_error");
        for (name, value) in [("from_s", self.from_s), ("to_s", self.to_s)] {
            if value.is_some() && !windowed {
                return Err(FieldError::new(
                    name,
                    format!(
                        "{kind} takes no time window (only max_abs, mean and max_abs_error do)"
                    ),
                ));
            }
            if let Some(v) = value {
                if !v.is_finite() {
                    return Err(FieldError::new(name, "must be a finite time"));
                }
            }
        }
        if let (Some(a), Some(b)) = (self.from_s, self.to_s) {
            if a > b {
                return Err(FieldError::new(
                    "to_s",
                    format!("the window ends ({b} s) before it starts ({a} s)"),
                ));
            }
        }
        if self.t_s.is_some() && kind != "value_at" {
            return Err(FieldError::new("t_s", format!("{kind} takes no t_s")));
        }
        let banded = matches!(kind, "settles_within" | "first_below");
        if self.band.is_some() && !banded {
            return Err(FieldError::new("band", format!("{kind} takes no band")));
        }
        let band = || match self.band {
            Some(b) if b.is_finite() && b >= 0.0 => Ok(b),
            Some(_) => Err(FieldError::new("band", "must be a finite number ≥ 0")),
            None => Err(FieldError::new("band", format!("{kind} needs a band"))),
        };
        let window = Window {
            from_s: self.from_s,
            to_s: self.to_s,
        };
        let s = |v: &Option<String>| v.clone().unwrap_or_default();
        let pair = |v: &Option<[String; 2]>| v.clone().unwrap_or_default();
        Ok(match kind {
            "metric" => {
                let pointer = s(&self.metric);
                if !pointer.starts_with('/') {
                    return Err(FieldError::new(
                        "metric",
                        format!("{pointer:?} is not a JSON pointer (it starts with '/')"),
                    ));
                }
                Query::Metric { pointer }
            }
            "max_abs" => Query::MaxAbs {
                column: s(&self.max_abs),
                window,
            },
            "mean" => Query::Mean {
                column: s(&self.mean),
                window,
            },
            "value_at" => match self.t_s {
                Some(t_s) if t_s.is_finite() => Query::ValueAt {
                    column: s(&self.value_at),
                    t_s,
                },
                Some(_) => return Err(FieldError::new("t_s", "must be a finite time")),
                None => return Err(FieldError::new("t_s", "value_at needs t_s")),
            },
            "max_abs_error" => {
                let [column, reference] = pair(&self.max_abs_error);
                Query::MaxAbsError {
                    column,
                    reference,
                    window,
                }
            }
            "settles_within" => {
                let [column, reference] = pair(&self.settles_within);
                Query::SettlesWithin {
                    column,
                    reference,
                    band: band()?,
                }
            }
            _ => Query::FirstBelow {
                column: s(&self.first_below),
                band: band()?,
            },
        })
    }
}

/// Sample times are k·h, so 3 s may be stored as 3.0000000000000004.
const SLACK: f64 = 1e-9;

/// One column of a run, or an error naming the column and listing those
/// the run has.
pub fn column(run: &RunOutput, name: &str, field: &str) -> Result<Vec<f64>, FieldError> {
    run.column(name).ok_or_else(|| {
        FieldError::new(
            field,
            format!(
                "no column {name:?} in the run of {}; its columns are {}",
                run.scenario,
                run.columns.join(", ")
            ),
        )
    })
}

/// The indices of the samples in `window`; the window must lie inside
/// the run and hold at least one sample.
pub fn window_indices(t: &[f64], window: Window) -> Result<std::ops::Range<usize>, FieldError> {
    let (Some(&t0), Some(&t1)) = (t.first(), t.last()) else {
        return Err(FieldError::new("", "the run has no samples"));
    };
    let from = window.from_s.unwrap_or(t0);
    let to = window.to_s.unwrap_or(t1);
    if from < t0 - SLACK {
        return Err(FieldError::new(
            "from_s",
            format!("{from} s is before the run starts ({t0} s)"),
        ));
    }
    if to > t1 + SLACK {
        return Err(FieldError::new(
            "to_s",
            format!("{to} s is past the end of the run ({t1} s)"),
        ));
    }
    let start = t.partition_point(|&x| x < from - SLACK);
    let end = t.partition_point(|&x| x <= to + SLACK);
    if start >= end {
        return Err(FieldError::new(
            "",
            format!("no samples in t ∈ [{from}, {to}] s"),
        ));
    }
    Ok(start..end)
}

fn finite(v: &[f64], t: &[f64], name: &str, field: &str) -> Result<(), FieldError> {
    match v.iter().position(|x| !x.is_finite()) {
        None => Ok(()),
        Some(k) => Err(FieldError::new(
            field,
            format!("column {name:?} is {} at t = {} s", v[k], t[k]),
        )),
    }
}

impl Query {
    /// The query's answer on `run` (whose serialised metrics are
    /// `metrics`): a number, or `None` where the quantity does not exist
    /// in the run (never settles, a null metric).
    pub fn evaluate(&self, run: &RunOutput, metrics: &Value) -> Result<Option<f64>, FieldError> {
        let t = column(run, "t_s", "")?;
        match self {
            Query::Metric { pointer } => metric(metrics, pointer),
            Query::MaxAbs { column: c, window } => {
                let v = column(run, c, "max_abs")?;
                let r = window_indices(&t, *window)?;
                finite(&v[r.clone()], &t[r.clone()], c, "max_abs")?;
                Ok(Some(v[r].iter().fold(0.0, |m, x| m.max(x.abs()))))
            }
            Query::Mean { column: c, window } => {
                let v = column(run, c, "mean")?;
                let r = window_indices(&t, *window)?;
                finite(&v[r.clone()], &t[r.clone()], c, "mean")?;
                Ok(Some(v[r.clone()].iter().sum::<f64>() / r.len() as f64))
            }
            Query::ValueAt { column: c, t_s } => {
                let v = column(run, c, "value_at")?;
                let k = nearest(&t, *t_s).ok_or_else(|| {
                    FieldError::new(
                        "t_s",
                        format!(
                            "{t_s} s is outside the run ({} to {} s)",
                            t.first().copied().unwrap_or(0.0),
                            t.last().copied().unwrap_or(0.0)
                        ),
                    )
                })?;
                finite(&v[k..=k], &t[k..=k], c, "value_at")?;
                Ok(Some(v[k]))
            }
            Query::MaxAbsError {
                column: c,
                reference,
                window,
            } => {
                let v = column(run, c, "max_abs_error[0]")?;
                let w = column(run, reference, "max_abs_error[1]")?;
                let r = window_indices(&t, *window)?;
                let e: Vec<f64> = r.clone().map(|k| v[k] - w[k]).collect();
                finite(&e, &t[r], &format!("{c} − {reference}"), "max_abs_error")?;
                Ok(Some(e.iter().fold(0.0, |m, x| m.max(x.abs()))))
            }
            Query::SettlesWithin {
                column: c,
                reference,
                band,
            } => {
                let v = column(run, c, "settles_within[0]")?;
                let w = column(run, reference, "settles_within[1]")?;
                let e: Vec<f64> = v.iter().zip(&w).map(|(a, b)| a - b).collect();
                finite(&e, &t, &format!("{c} − {reference}"), "settles_within")?;
                Ok(match e.iter().rposition(|x| x.abs() > *band) {
                    None => Some(t[0]),
                    Some(k) if k + 1 < t.len() => Some(t[k + 1]),
                    Some(_) => None,
                })
            }
            Query::FirstBelow { column: c, band } => {
                let v = column(run, c, "first_below")?;
                finite(&v, &t, c, "first_below")?;
                Ok(v.iter().position(|x| x.abs() <= *band).map(|k| t[k]))
            }
        }
    }

    /// What the query measures, in words, for the report.
    pub fn describe(&self, run: &RunOutput) -> String {
        let t = run.column("t_s").unwrap_or_default();
        let span = |w: &Window| {
            let a = w.from_s.or(t.first().copied()).unwrap_or(0.0);
            let b = w.to_s.or(t.last().copied()).unwrap_or(0.0);
            format!("t ∈ [{a}, {b}] s")
        };
        let mut s = String::new();
        let _ = match self {
            Query::Metric { pointer } => write!(s, "metrics {pointer}"),
            Query::MaxAbs { column, window } => write!(s, "max |{column}|, {}", span(window)),
            Query::Mean { column, window } => write!(s, "mean {column}, {}", span(window)),
            Query::ValueAt { column, t_s } => write!(s, "{column} at t = {t_s} s"),
            Query::MaxAbsError {
                column,
                reference,
                window,
            } => write!(s, "max |{column} − {reference}|, {}", span(window)),
            Query::SettlesWithin {
                column,
                reference,
                band,
            } => write!(s, "time after which |{column} − {reference}| ≤ {band}"),
            Query::FirstBelow { column, band } => write!(s, "first time |{column}| ≤ {band}"),
        };
        s
    }
}

/// The sample nearest to `t_s`, if `t_s` lies within the run.
fn nearest(t: &[f64], t_s: f64) -> Option<usize> {
    let (t0, t1) = (*t.first()?, *t.last()?);
    if t_s < t0 - SLACK || t_s > t1 + SLACK {
        return None;
    }
    let k = t.partition_point(|&x| x < t_s);
    match k {
        0 => Some(0),
        k if k >= t.len() => Some(t.len() - 1),
        k if (t[k] - t_s).abs() < (t_s - t[k - 1]).abs() => Some(k),
        k => Some(k - 1),
    }
}

fn metric(metrics: &Value, pointer: &str) -> Result<Option<f64>, FieldError> {
    match metrics.pointer(pointer) {
        Some(Value::Null) => Ok(None),
        Some(Value::Number(n)) => Ok(n.as_f64()),
        Some(other) => Err(FieldError::new(
            "metric",
            format!(
                "{pointer} is {}, not a number",
                match other {
                    Value::Object(o) => format!(
                        "an object with {}",
                        o.keys().cloned().collect::<Vec<_>>().join(", ")
                    ),
                    Value::Array(a) => format!("an array of {}", a.len()),
                    _ => format!("{other}"),
                }
            ),
        )),
        None => {
            // Name the deepest part of the pointer that exists and what it
            // holds, so that a typo is one look away from its fix.
            let parts: Vec<&str> = pointer.split('/').skip(1).collect();
            let mut prefix = String::new();
            let mut here = metrics;
            for p in &parts {
                let next = match here {
                    Value::Object(o) => o.get(*p),
                    Value::Array(a) => p.parse::<usize>().ok().and_then(|i| a.get(i)),
                    _ => None,
                };
                match next {
                    Some(v) => {
                        prefix.push('/');
                        prefix.push_str(p);
                        here = v;
                    }
                    None => break,
                }
            }
            let holds = match here {
                Value::Object(o) => {
                    format!("has {}", o.keys().cloned().collect::<Vec<_>>().join(", "))
                }
                Value::Array(a) => format!("is an array of {}", a.len()),
                v => format!("is {v}"),
            };
            let at = if prefix.is_empty() { "/" } else { &prefix };
            Err(FieldError::new(
                "metric",
                format!("no metric at {pointer}; {at} {holds}"),
            ))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A run of 0..=10 s at 0.5 s: `x = t`, `x_ref = 5`, `e = 4 e^(−t)`,
    /// `zero = 0`.
    fn run() -> RunOutput {
        let columns: Vec<String> = ["t_s", "x", "x_ref", "e", "zero"]
            .map(String::from)
            .to_vec();
        let mut rows = Vec::new();
        for k in 0..=20 {
            let t = k as f64 * 0.5;
            rows.extend([t, t, 5.0, 4.0 * (-t).exp(), 0.0]);
        }
        RunOutput {
            scenario: "test".into(),
            model: "lab_gantry_2d".into(),
            controller: "none".into(),
            coordinates: vec!["x".into()],
            actuators: vec![],
            signal_names: vec!["e".into(), "zero".into()],
            columns,
            rows,
            reference_end_s: 0.0,
            fault: None,
            record_every: 1,
            surface_band: 0.01,
            design: None,
        }
    }

    fn metrics() -> Value {
        serde_json::json!({
            "coordinates": [{"name": "x", "step": {"rise_time_s": 1.5, "settling_time_2pct_s": null}}]
        })
    }

    fn eval(json: Value) -> Result<Option<f64>, FieldError> {
        let spec: QuerySpec = serde_json::from_value(json).unwrap();
        spec.parse()?.evaluate(&run(), &metrics())
    }

    #[test]
    fn max_abs_and_mean_over_inclusive_windows() {
        let q = |j| eval(j).unwrap().unwrap();
        assert_eq!(
            q(serde_json::json!({"scenario": "s", "max_abs": "x"})),
            10.0
        );
        assert_eq!(
            q(serde_json::json!({"scenario": "s", "max_abs": "x", "from_s": 1.0, "to_s": 3.0})),
            3.0
        );
        // Mean of t over 1, 1.5, …, 3: 2.
        assert_eq!(
            q(serde_json::json!({"scenario": "s", "mean": "x", "from_s": 1.0, "to_s": 3.0})),
            2.0
        );
        assert_eq!(
            q(serde_json::json!({"scenario": "s", "max_abs_error": ["x", "x_ref"], "to_s": 2.0})),
            5.0
        );
        assert_eq!(
            q(serde_json::json!({"scenario": "s", "max_abs_error": ["x", "x_ref"]})),
            5.0
        );
        assert_eq!(
            q(
                serde_json::json!({"scenario": "s", "max_abs_error": ["x", "x_ref"], "from_s": 4.0, "to_s": 6.0})
            ),
            1.0
        );
    }

    #[test]
    fn value_at_takes_the_nearest_sample_inside_the_run() {
        let q = |t: f64| eval(serde_json::json!({"scenario": "s", "value_at": "x", "t_s": t}));
        assert_eq!(q(2.0).unwrap(), Some(2.0));
        assert_eq!(q(2.2).unwrap(), Some(2.0));
        assert_eq!(q(2.3).unwrap(), Some(2.5));
        assert_eq!(q(10.0).unwrap(), Some(10.0));
        let e = q(10.5).unwrap_err();
        assert_eq!(e.field, "t_s");
        assert!(e.message.contains("outside the run (0 to 10 s)"), "{e}");
    }

    #[test]
    fn settling_and_first_below() {
        let q = |j| eval(j).unwrap();
        // |e| = 4 e^(−t) ≤ 0.1 from t = ln 40 = 3.69 s on: first sample 4 s.
        assert_eq!(
            q(serde_json::json!({"scenario": "s", "settles_within": ["e", "zero"], "band": 0.1})),
            Some(4.0)
        );
        assert_eq!(
            q(serde_json::json!({"scenario": "s", "first_below": "e", "band": 0.1})),
            Some(4.0)
        );
        // Within the band from the first sample on.
        assert_eq!(
            q(serde_json::json!({"scenario": "s", "settles_within": ["e", "zero"], "band": 4.0})),
            Some(0.0)
        );
        // x = t passes x_ref = 5 but leaves the band again: never settles,
        // although it is first within it at 4.5 s.
        assert_eq!(
            q(serde_json::json!({"scenario": "s", "settles_within": ["x", "x_ref"], "band": 0.5})),
            None
        );
        assert_eq!(
            q(serde_json::json!({"scenario": "s", "first_below": "x", "band": 0.0})),
            Some(0.0)
        );
        assert_eq!(
            q(serde_json::json!({"scenario": "s", "first_below": "x_ref", "band": 1.0})),
            None
        );
    }

    #[test]
    fn metrics_by_pointer() {
        let q = |p: &str| eval(serde_json::json!({"scenario": "s", "metric": p}));
        assert_eq!(q("/coordinates/0/step/rise_time_s").unwrap(), Some(1.5));
        assert_eq!(q("/coordinates/0/step/settling_time_2pct_s").unwrap(), None);
        let e = q("/coordinates/0/step/rise_time").unwrap_err();
        assert_eq!(e.field, "metric");
        assert!(
            e.message
                .contains("/coordinates/0/step has rise_time_s, settling_time_2pct_s"),
            "{e}"
        );
        let e = q("/coordinates/0").unwrap_err();
        assert!(e.message.contains("not a number"), "{e}");
        let e = q("coordinates").unwrap_err();
        assert!(e.message.contains("not a JSON pointer"), "{e}");
    }

    #[test]
    fn unknown_columns_are_named_with_the_field() {
        let e = eval(serde_json::json!({"scenario": "s", "max_abs": "phii"})).unwrap_err();
        assert_eq!(e.field, "max_abs");
        assert!(e.message.contains("\"phii\""), "{e}");
        assert!(e.message.contains("t_s, x, x_ref, e, zero"), "{e}");
        let e = eval(serde_json::json!({"scenario": "s", "max_abs_error": ["x", "x_reff"]}))
            .unwrap_err();
        assert_eq!(e.field, "max_abs_error[1]");
        assert_eq!(
            e.path_under("sections[0].claims[2].ours"),
            "sections[0].claims[2].ours.max_abs_error[1]"
        );
    }

    #[test]
    fn malformed_queries_are_refused() {
        let field = |j| eval(j).unwrap_err().field;
        assert_eq!(field(serde_json::json!({"scenario": "s"})), "");
        assert_eq!(
            field(serde_json::json!({"scenario": "s", "max_abs": "x", "mean": "x"})),
            "mean"
        );
        assert_eq!(
            field(serde_json::json!({"scenario": "s", "max_abs": "x", "t_s": 1.0})),
            "t_s"
        );
        assert_eq!(
            field(serde_json::json!({"scenario": "s", "value_at": "x", "from_s": 1.0})),
            "from_s"
        );
        assert_eq!(
            field(serde_json::json!({"scenario": "s", "value_at": "x"})),
            "t_s"
        );
        assert_eq!(
            field(serde_json::json!({"scenario": "s", "first_below": "x"})),
            "band"
        );
        assert_eq!(
            field(serde_json::json!({"scenario": "s", "first_below": "x", "band": -1.0})),
            "band"
        );
        assert_eq!(
            field(serde_json::json!({"scenario": "s", "max_abs": "x", "band": 1.0})),
            "band"
        );
        assert_eq!(
            field(serde_json::json!({"scenario": "s", "max_abs": "x", "from_s": 3.0, "to_s": 2.0})),
            "to_s"
        );
        assert_eq!(
            field(serde_json::json!({"scenario": "s", "max_abs": "x", "from_s": -1.0})),
            "from_s"
        );
        assert_eq!(
            field(serde_json::json!({"scenario": "s", "max_abs": "x", "to_s": 11.0})),
            "to_s"
        );
        assert!(serde_json::from_value::<QuerySpec>(
            serde_json::json!({"scenario": "s", "maxabs": "x"})
        )
        .is_err());
    }

    #[test]
    fn descriptions_name_the_window_actually_used() {
        let spec: QuerySpec = serde_json::from_value(
            serde_json::json!({"scenario": "s", "max_abs_error": ["x", "x_ref"], "from_s": 2.0}),
        )
        .unwrap();
        assert_eq!(
            spec.parse().unwrap().describe(&run()),
            "max |x − x_ref|, t ∈ [2, 10] s"
        );
    }
}
