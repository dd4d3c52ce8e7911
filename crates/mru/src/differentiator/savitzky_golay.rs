//! Causal Savitzky-Golay differentiation: a least-squares polynomial fit over
//! the last `W` samples (or those of the last `span_s` seconds), evaluated
//! at the newest one.
//!
//! Savitzky & Golay (1964) fit a polynomial of order `p` to a sliding window
//! by least squares and read the value and derivatives off the fit; on an even
//! grid that is a fixed FIR filter. Here the fit is redone at each sample from
//! the window's actual times, so uneven spacing and jitter are handled
//! exactly, and it is evaluated at the window's newest end (the "interp" edge
//! of a non-causal filter), so there is no built-in half-window delay. The
//! price of the end-point is noise gain: the end of a least-squares fit is its
//! least constrained point.
//!
//! Numerics: times are shifted and scaled to `u ∈ [−1, 1]` over the window
//! (newest at `u = 1`) and values are taken relative to the newest sample, so
//! the `(p+1)×(p+1)` normal equations stay well conditioned for `p ≤ 3`
//! whatever the clock's epoch; they are solved by Cholesky on the stack. Cost
//! per update `O(W p²)`, no allocation.
use serde::{Deserialize, Serialize};

use super::{check_sample, ConfigError, Differentiator, DifferentiatorError, Estimate};

/// Largest window a [`SavitzkyGolay`] can hold: the ring buffer is a fixed
/// array of this size, so updates never allocate.
pub const MAX_WINDOW: usize = 256;

fn default_order() -> u8 {
    2
}

fn max_window() -> usize {
    MAX_WINDOW
}

/// Configuration of a [`SavitzkyGolay`] estimator.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SavitzkyGolayConfig {
    /// `W`, samples in the fit, `order + 1 ..= MAX_WINDOW`. Longer: less noise,
    /// more bias on curved signals (the fit's error grows as `span^{p+1−d}`
    /// for derivative `d`). Default [`MAX_WINDOW`], for a fit bounded by
    /// `span_s` instead.
    #[serde(default = "max_window")]
    pub window: usize,
    /// Polynomial order, 2 (default) or 3. Order 3 removes the bias from
    /// `f'''` at the cost of more noise gain for the same window.
    #[serde(default = "default_order")]
    pub order: u8,
    /// The fit takes only the samples at most this long before the newest
    /// (and at most `window` of them), s: a window in time, which means
    /// the same at any sample rate. At least `order + 1` samples are fitted
    /// when the window holds them, however old.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub span_s: Option<f64>,
}

impl SavitzkyGolayConfig {
    /// A quadratic fit over `window` samples.
    pub fn new(window: usize) -> Self {
        Self {
            window,
            order: default_order(),
            span_s: None,
        }
    }

    /// A fit of `order` over the samples of the last `span_s` seconds.
    pub fn over_span(span_s: f64, order: u8) -> Self {
        Self {
            window: MAX_WINDOW,
            order,
            span_s: Some(span_s),
        }
    }

    /// Checks the order and the window.
    pub fn validate(&self) -> Result<(), ConfigError> {
        if !(2..=3).contains(&self.order) {
            return Err(ConfigError::Order(self.order));
        }
        let min = usize::from(self.order) + 1;
        if !(min..=MAX_WINDOW).contains(&self.window) {
            return Err(ConfigError::Window {
                window: self.window,
                min,
                max: MAX_WINDOW,
            });
        }
        if let Some(span) = self.span_s {
            if !(span.is_finite() && span > 0.0) {
                return Err(ConfigError::Span(span));
            }
        }
        Ok(())
    }
}

/// Causal Savitzky-Golay estimator over a fixed-size ring buffer.
///
/// Until `W` samples have arrived it fits what it has, with the order lowered
/// to `samples − 1` when needed (one sample: value only; two: a line), so the
/// first outputs are usable rather than absent.
#[derive(Clone, Debug)]
pub struct SavitzkyGolay {
    config: SavitzkyGolayConfig,
    t: [f64; MAX_WINDOW],
    f: [f64; MAX_WINDOW],
    /// Index of the newest sample.
    head: usize,
    len: usize,
}

impl SavitzkyGolay {
    /// Builds the estimator; fails on an invalid configuration.
    pub fn new(config: SavitzkyGolayConfig) -> Result<Self, ConfigError> {
        config.validate()?;
        Ok(Self {
            config,
            t: [0.0; MAX_WINDOW],
            f: [0.0; MAX_WINDOW],
            head: 0,
            len: 0,
        })
    }

    /// The configuration it was built from.
    pub fn config(&self) -> &SavitzkyGolayConfig {
        &self.config
    }

    /// Samples currently in the window.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether the window is empty (no sample since construction or reset).
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The `i`-th newest sample (0 = newest).
    fn sample(&self, i: usize) -> (f64, f64) {
        let w = self.config.window;
        let k = (self.head + w - i) % w;
        (self.t[k], self.f[k])
    }

    /// Samples in the fit: the window's, less those older than `span_s`
    /// before the newest (keeping `order + 1` when there are that many).
    fn fitted(&self) -> usize {
        let Some(span) = self.config.span_s else {
            return self.len;
        };
        let t_new = self.sample(0).0;
        let within = (1..self.len)
            .take_while(|&i| t_new - self.sample(i).0 <= span)
            .count()
            + 1;
        within.max((usize::from(self.config.order) + 1).min(self.len))
    }

    /// Fits the window and evaluates at the newest sample.
    fn fit(&self) -> Estimate {
        let n = self.fitted();
        let (t_new, f_new) = self.sample(0);
        if n == 1 {
            return Estimate {
                value: f_new,
                rate: 0.0,
                acceleration: 0.0,
            };
        }
        let (t_old, _) = self.sample(n - 1);
        let half = 0.5 * (t_new - t_old);
        let p = usize::from(self.config.order).min(n - 1);
        let m = p + 1;
        // Normal equations G c = b in the basis 1, u, u², u³.
        let mut g = [[0.0_f64; 4]; 4];
        let mut b = [0.0_f64; 4];
        for i in 0..n {
            let (t, f) = self.sample(i);
            // `t − t_new` is exact (Sterbenz) even on an epoch clock, so the
            // newest sample sits at u = 1 exactly.
            let u = (t - t_new) / half + 1.0;
            let y = f - f_new;
            let mut pw = [1.0_f64; 7];
            for j in 1..(2 * m - 1) {
                pw[j] = pw[j - 1] * u;
            }
            for (r, row) in g.iter_mut().enumerate().take(m) {
                for (c, cell) in row.iter_mut().enumerate().take(m) {
                    *cell += pw[r + c];
                }
                b[r] += pw[r] * y;
            }
        }
        let c = match cholesky_solve(&g, &b, m) {
            Some(c) => c,
            // Unreachable for strictly increasing times (G is then positive
            // definite); fall back to the value alone rather than panic.
            None => {
                return Estimate {
                    value: f_new,
                    rate: 0.0,
                    acceleration: 0.0,
                }
            }
        };
        // Evaluate at u = 1: p(1) = Σ c_j, p'(1) = Σ j c_j, p''(1) = Σ j(j−1) c_j.
        let mut value = 0.0;
        let mut d1 = 0.0;
        let mut d2 = 0.0;
        for (j, cj) in c.iter().enumerate().take(m) {
            let jf = j as f64;
            value += cj;
            d1 += jf * cj;
            d2 += jf * (jf - 1.0) * cj;
        }
        Estimate {
            value: f_new + value,
            rate: d1 / half,
            acceleration: d2 / (half * half),
        }
    }
}

/// Solves the symmetric positive-definite `m×m` system `g c = b` (top-left
/// block of `g`) by Cholesky; `None` if not positive definite.
fn cholesky_solve(g: &[[f64; 4]; 4], b: &[f64; 4], m: usize) -> Option<[f64; 4]> {
    let dot = |x: &[f64; 4], y: &[f64; 4], n: usize| -> f64 {
        x.iter().zip(y).take(n).map(|(a, b)| a * b).sum()
    };
    // Lower factor, row by row: l[i][j] for j ≤ i.
    let mut l = [[0.0_f64; 4]; 4];
    for i in 0..m {
        for j in 0..=i {
            let s = g[i][j] - dot(&l[i], &l[j], j);
            if i == j {
                if s.is_nan() || s <= 1e-12 * g[i][i].abs() {
                    return None;
                }
                l[i][i] = s.sqrt();
            } else {
                l[i][j] = s / l[j][j];
            }
        }
    }
    // Forward substitution l y = b.
    let mut y = [0.0_f64; 4];
    for i in 0..m {
        y[i] = (b[i] - dot(&l[i], &y, i)) / l[i][i];
    }
    // Back substitution lᵀ x = y.
    let mut x = [0.0_f64; 4];
    for i in (0..m).rev() {
        let s: f64 = ((i + 1)..m).map(|k| l[k][i] * x[k]).sum();
        x[i] = (y[i] - s) / l[i][i];
    }
    Some(x)
}

impl Differentiator for SavitzkyGolay {
    fn check(&self, t_s: f64, value: f64) -> Result<(), DifferentiatorError> {
        check_sample(self.last_time(), t_s, value)
    }

    fn update(&mut self, t_s: f64, value: f64) -> Result<Estimate, DifferentiatorError> {
        self.check(t_s, value)?;
        let w = self.config.window;
        self.head = if self.len == 0 {
            0
        } else {
            (self.head + 1) % w
        };
        self.t[self.head] = t_s;
        self.f[self.head] = value;
        self.len = (self.len + 1).min(w);
        Ok(self.fit())
    }

    fn reset(&mut self) {
        self.head = 0;
        self.len = 0;
    }

    fn last_time(&self) -> Option<f64> {
        (self.len > 0).then(|| self.t[self.head])
    }
}
