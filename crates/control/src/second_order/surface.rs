//! The 2-SMC's sliding surface seen through the linearisation: what motion
//! `s = 0` leaves, and a surface designed so that this motion is stable.
//!
//! The thesis picks `Γ`, `Λ` of (6.6)/(6.20) by hand and never checks what
//! the sliding vector leaves to the unactuated sway. Near an equilibrium
//! `(q0, 0)` (payload hanging, still vessel) the sliding vector is linear
//! in `x_e = [q − q0; q̇]`: `s ≈ S_x x_e`, `S_x = [Λ P, Γ P]`, where `P`
//! (N × N) maps `q − q0` to the error coordinates of the law — identity
//! rows for the actuated and model-frame swing coordinates, the rows of
//! `∂δ/∂q` for the ground-frame sways of Sec. 6.3.2. Once `s = 0` is
//! reached, the linearised closed loop moves on `null(S_x)` with the
//! equivalent control, whatever the reaching law
//! ([`crate::model_reference::sliding_motion`]); its eigenvalues say
//! whether the sway decays on the surface, and how fast.
//!
//! **Design.** The same construction as the LQR surface of Sec. 5.3.2
//! (Utkin-Young), applied to the linearisation at `(q0, 0)`: regular form,
//! reduced Riccati equation, `S_x = S2 [L_s I] T`. Since `s = 0` is the
//! same surface for `S_x` and `G S_x` (`G` nonsingular), `Γ` and `Λ` are
//! then normalised to `Γ_a = I`, as in the thesis, so that `s` keeps the
//! units the switching gains were chosen for.

use cranetwin_dynamics::{CraneModel, Plant, VesselState};
use nalgebra::{Complex, DMatrix, SVector};

use super::SwayFrame;
use crate::model_reference::lqr_surface::{self, LqrSurfaceOptions};
use crate::model_reference::{
    sliding_eigenvalues, DesignError, LinearisationMethod, ReferenceInputGain, ReferenceModel,
};

/// The linearised sliding motion of a 2-SMC surface.
#[derive(Debug, Clone, PartialEq)]
pub struct SurfaceAnalysis {
    /// `S_x = [Λ P, Γ P]`, m × 2N, on `x_e = [q − q0; q̇]`.
    pub s_x: DMatrix<f64>,
    /// Eigenvalues of the sliding motion (2N − m of them), largest real
    /// part first.
    pub eigenvalues: Vec<Complex<f64>>,
}

impl SurfaceAnalysis {
    /// The largest real part: negative when the sliding motion is stable.
    pub fn abscissa(&self) -> f64 {
        self.eigenvalues.first().map(|e| e.re).unwrap_or(f64::NAN)
    }

    /// The smallest damping ratio `−Re λ / |λ|` (1 for a real negative
    /// eigenvalue, negative for a growing one).
    pub fn min_damping_ratio(&self) -> f64 {
        self.eigenvalues
            .iter()
            .map(|e| {
                let r = e.norm();
                if r > 0.0 {
                    -e.re / r
                } else {
                    0.0
                }
            })
            .fold(f64::INFINITY, f64::min)
    }

    /// The eigenvalues as rows `[re, im]`, for a design report.
    pub fn eigenvalue_rows(&self) -> DMatrix<f64> {
        DMatrix::from_fn(self.eigenvalues.len(), 2, |i, j| {
            if j == 0 {
                self.eigenvalues[i].re
            } else {
                self.eigenvalues[i].im
            }
        })
    }
}

/// A surface designed by [`design_surface`].
#[derive(Debug, Clone, PartialEq)]
pub struct DesignedSurface {
    /// `Γ`, `Λ` (m × N) with `Γ_a = I`.
    pub gamma: DMatrix<f64>,
    pub lambda: DMatrix<f64>,
    /// The reduced Riccati equation's relative residual.
    pub riccati_relative_residual: f64,
    pub analysis: SurfaceAnalysis,
}

/// `P`: `q − q0 ↦ e` at `(q0, 0)` on a still vessel.
fn error_map<M: CraneModel<N>, const N: usize>(
    model: &Plant<M, N>,
    frame: SwayFrame,
    q0: &SVector<f64, N>,
) -> DMatrix<f64> {
    let mut p = DMatrix::identity(N, N);
    if frame == SwayFrame::Ground {
        let (_, _, j) = model.ground_sway_jacobian(q0, &SVector::zeros(), &VesselState::STILL);
        for (k, i) in super::unactuated::<M, N>().into_iter().enumerate() {
            for c in 0..N {
                p[(i, c)] = j[(k, c)];
            }
        }
    }
    p
}

fn linearisation<M: CraneModel<N>, const N: usize>(
    model: &Plant<M, N>,
    q0: &SVector<f64, N>,
) -> Result<ReferenceModel, DesignError> {
    ReferenceModel::design(
        model,
        q0,
        LinearisationMethod::Taylor,
        ReferenceInputGain::Identity,
    )
}

fn check_shapes<M: CraneModel<N>, const N: usize>(
    gamma: &DMatrix<f64>,
    lambda: &DMatrix<f64>,
) -> Result<(), DesignError> {
    let m = M::ACTUATORS.len();
    for (what, mat) in [("Γ", gamma), ("Λ", lambda)] {
        if mat.shape() != (m, N) {
            return Err(DesignError::Shape {
                what,
                expected: format!("{m}×{N}"),
                got: format!("{}×{}", mat.nrows(), mat.ncols()),
            });
        }
    }
    Ok(())
}

/// The linearised sliding motion of `s = Γ ė + Λ e` about `(q0, 0)`.
pub fn analyse<M: CraneModel<N>, const N: usize>(
    model: &Plant<M, N>,
    gamma: &DMatrix<f64>,
    lambda: &DMatrix<f64>,
    frame: SwayFrame,
    q0: &SVector<f64, N>,
) -> Result<SurfaceAnalysis, DesignError> {
    check_shapes::<M, N>(gamma, lambda)?;
    let rm = linearisation(model, q0)?;
    analyse_on(&rm, &error_map(model, frame, q0), gamma, lambda)
}

/// [`analyse`] on a linearisation and error map already at hand.
fn analyse_on(
    rm: &ReferenceModel,
    p: &DMatrix<f64>,
    gamma: &DMatrix<f64>,
    lambda: &DMatrix<f64>,
) -> Result<SurfaceAnalysis, DesignError> {
    let (m, n) = gamma.shape();
    let mut s_x = DMatrix::zeros(m, 2 * n);
    s_x.view_mut((0, 0), (m, n)).copy_from(&(lambda * p));
    s_x.view_mut((0, n), (m, n)).copy_from(&(gamma * p));
    let eigenvalues = sliding_eigenvalues(rm, &s_x)?;
    Ok(SurfaceAnalysis { s_x, eigenvalues })
}

/// Designs `Γ`, `Λ` for the law's error coordinates: the LQR sliding
/// surface of the linearisation at `(q0, 0)` for the state weight
/// `diag(state_weight)` on `x_e = [q − q0; q̇]`.
pub fn design_surface<M: CraneModel<N>, const N: usize>(
    model: &Plant<M, N>,
    frame: SwayFrame,
    q0: &SVector<f64, N>,
    state_weight: &[f64],
) -> Result<DesignedSurface, DesignError> {
    let m = M::ACTUATORS.len();
    if state_weight.len() != 2 * N {
        return Err(DesignError::Shape {
            what: "state weight",
            expected: format!("{} values", 2 * N),
            got: state_weight.len().to_string(),
        });
    }
    if !state_weight.iter().all(|w| w.is_finite() && *w > 0.0) {
        return Err(DesignError::NotPositive("every state weight"));
    }
    let rm = linearisation(model, q0)?;
    let lqr = lqr_surface::design(
        &rm,
        &LqrSurfaceOptions {
            state_weight: DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(
                state_weight,
            )),
            s2: DMatrix::identity(m, m),
            transform: None,
        },
    )?;
    let s_x = lqr.s_x();
    let p = error_map(model, frame, q0);
    let p_inv = p
        .clone()
        .try_inverse()
        .ok_or(DesignError::Singular("∂e/∂q (the ground-frame sway map)"))?;
    let lambda_full = s_x.columns(0, N) * &p_inv;
    let gamma_full = s_x.columns(N, N) * &p_inv;
    let act = super::actuated::<M, N>();
    let g_a_inv = gamma_full
        .select_columns(act.iter())
        .try_inverse()
        .ok_or(DesignError::Singular("Γ_a of the designed surface"))?;
    let gamma = &g_a_inv * gamma_full;
    let lambda = &g_a_inv * lambda_full;
    let analysis = analyse_on(&rm, &p, &gamma, &lambda)?;
    Ok(DesignedSurface {
        gamma,
        lambda,
        riccati_relative_residual: lqr.riccati_relative_residual,
        analysis,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use cranetwin_dynamics::model::{BoomCrane3dParams, GantryCrane2dParams};

    fn boom() -> Plant<BoomCrane3dParams, 5> {
        Plant::new(BoomCrane3dParams::default()).unwrap()
    }

    /// Γ, Λ of Sec. 6.3.2 with the sway gains of the luff channel signed
    /// `luff_sign`.
    fn thesis_boom_gains(luff_sign: f64) -> (DMatrix<f64>, DMatrix<f64>) {
        let gamma = DMatrix::from_row_slice(
            3,
            5,
            &[
                1.0,
                0.0,
                0.0,
                0.5,
                0.0,
                0.0,
                1.0,
                0.0,
                0.0,
                0.5 * luff_sign,
                0.0,
                0.0,
                1.0,
                0.0,
                0.0,
            ],
        );
        let lambda = DMatrix::from_row_slice(
            3,
            5,
            &[
                2.0, 0.0, 0.0, -1.0, 0.0, 0.0, 2.0, 0.0, 0.0, -luff_sign, 0.0, 0.0, 1.0, 0.0, 0.0,
            ],
        );
        (gamma, lambda)
    }

    /// The cart-pendulum has a closed form. The 2-D gantry's payload hangs
    /// at `−(y + l sin θ)` along the vessel's y axis (the cart at `−y`), so
    /// at a fixed rope `ÿ + l θ̈ + g θ = 0` whatever the masses; with
    /// `s = ẏ + λ y + γ θ̇ + λθ θ` the motion on `s = 0` has the
    /// characteristic polynomial `(l − γ) p³ + (l λ − λθ) p² + g p + g λ`
    /// (eliminate `y` by `(p + λ) Y = −(γ p + λθ) Θ`): stable iff, besides
    /// positive coefficients, `γ λ > λθ`. At `θ = 0`, `l̇ = 0` the rope
    /// channel is decoupled and adds the root `−λ_l`.
    #[test]
    fn gantry_sliding_motion_matches_the_closed_form() {
        let params = GantryCrane2dParams::default();
        let plant = Plant::new(params.clone()).unwrap();
        let l = 7.0;
        let q0 = SVector::from([0.0, l, 0.0]);
        let (lam, gam, lam_t, lam_l) = (2.0, 0.5, -1.0, 3.0);
        let gamma = DMatrix::from_row_slice(2, 3, &[1.0, 0.0, gam, 0.0, 1.0, 0.0]);
        let lambda = DMatrix::from_row_slice(2, 3, &[lam, 0.0, lam_t, 0.0, lam_l, 0.0]);
        let a = analyse(&plant, &gamma, &lambda, SwayFrame::Model, &q0).unwrap();
        assert_eq!(a.eigenvalues.len(), 4, "{:?}", a.eigenvalues);
        let g = params.gravity_m_s2;
        let coeffs = [l - gam, l * lam - lam_t, g, g * lam];
        let poly = |p: Complex<f64>| {
            coeffs
                .iter()
                .fold(Complex::new(0.0, 0.0), |acc, c| acc * p + *c)
        };
        let mut rope_root = 0;
        for e in &a.eigenvalues {
            if (e - Complex::new(-lam_l, 0.0)).norm() < 1e-9 {
                rope_root += 1;
                continue;
            }
            let scale = coeffs.iter().map(|c| c.abs()).sum::<f64>() * (1.0 + e.norm().powi(3));
            assert!(poly(*e).norm() / scale < 1e-12, "{e} is no root");
        }
        assert_eq!(rope_root, 1, "{:?}", a.eigenvalues);
    }

    /// Sec. 6.3.2 as printed: the same signs on both sway channels. Luffing
    /// up moves the boom tip inwards, against the radial sway θ2, so the
    /// luff channel needs the opposite sign; as printed, the sliding motion
    /// grows (the run leaves the swing limit), with the luff sign flipped it
    /// decays.
    #[test]
    fn thesis_boom_surface_is_unstable_as_printed_and_stable_with_the_luff_sign_flipped() {
        let q0 = SVector::from([1.0, 1.0, 15.0, 0.0, 0.0]);
        let (g, l) = thesis_boom_gains(1.0);
        let printed = analyse(&boom(), &g, &l, SwayFrame::Ground, &q0).unwrap();
        assert!(printed.abscissa() > 0.0, "{:?}", printed.eigenvalues);
        let (g, l) = thesis_boom_gains(-1.0);
        let flipped = analyse(&boom(), &g, &l, SwayFrame::Ground, &q0).unwrap();
        assert!(flipped.abscissa() < 0.0, "{:?}", flipped.eigenvalues);
        assert_eq!(flipped.eigenvalues.len(), 7);
    }

    #[test]
    fn designed_surface_is_stable_normalised_and_agrees_with_its_analysis() {
        let q0 = SVector::from([1.0, 1.0, 15.0, 0.0, 0.0]);
        for frame in [SwayFrame::Model, SwayFrame::Ground] {
            let d = design_surface(&boom(), frame, &q0, &[1.0; 10]).unwrap();
            assert!(d.riccati_relative_residual < 1e-9);
            assert!(d.analysis.abscissa() < 0.0);
            let g_a = d.gamma.columns(0, 3);
            assert!((g_a - DMatrix::<f64>::identity(3, 3)).amax() < 1e-12);
            // The normalised surface spans the LQR one: S_x of the
            // normalised gains has the same null space, so the same motion.
            let again = analyse(&boom(), &d.gamma, &d.lambda, frame, &q0).unwrap();
            for (a, b) in again.eigenvalues.iter().zip(&d.analysis.eigenvalues) {
                assert!((a - b).norm() < 1e-9);
            }
        }
    }

    #[test]
    fn bad_shapes_and_weights_are_errors() {
        let q0 = SVector::from([1.0, 1.0, 15.0, 0.0, 0.0]);
        let g = DMatrix::zeros(2, 5);
        assert!(analyse(&boom(), &g, &g, SwayFrame::Model, &q0).is_err());
        assert!(design_surface(&boom(), SwayFrame::Model, &q0, &[1.0; 9]).is_err());
        let mut w = [1.0; 10];
        w[3] = f64::NAN;
        assert!(design_surface(&boom(), SwayFrame::Model, &q0, &w).is_err());
    }
}
