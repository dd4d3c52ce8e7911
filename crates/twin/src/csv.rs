//! The trajectory of a run as CSV text: a header of column names, then
//! every `record_every`-th step and the last one. Numbers are written in
//! Rust's shortest round-trip form, so equal runs give equal bytes.

use std::fmt::Write;

use crate::run::RunOutput;

/// The recorded rows as CSV.
pub fn trajectory_csv(run: &RunOutput) -> String {
    let mut out = String::with_capacity(run.rows.len() / run.record_every.max(1) * 12 + 256);
    out.push_str(&run.columns.join(","));
    out.push('\n');
    let n = run.len();
    for k in 0..n {
        if k % run.record_every != 0 && k + 1 != n {
            continue;
        }
        for (j, v) in run.row(k).iter().enumerate() {
            if j > 0 {
                out.push(',');
            }
            let _ = write!(out, "{v}");
        }
        out.push('\n');
    }
    out
}
