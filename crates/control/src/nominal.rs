//! The controller's own model of the plant: nominal parameters (which may
//! differ from the plant's), evaluated at the measured state.

use cranetwin_dynamics::plant::{vessel_arrays, GroundSwayJets, InertialTerms};
use cranetwin_dynamics::{CraneModel, Plant};
use nalgebra::{DMatrix, DVector, SMatrix, SVector};

use crate::controller::{ControlError, Measurement};

/// `M(q)`, `φ(q, q̇)` (inertial, Coriolis, vessel and gravity terms, no
/// friction) and the input map `E(q)`, `e0(q)` (first `m` columns) of the
/// nominal model, with `M q̈ + φ = E u + e0`.
#[derive(Debug, Clone)]
pub struct NominalTerms {
    pub mass_matrix: DMatrix<f64>,
    pub phi: DVector<f64>,
    pub input_map: DMatrix<f64>,
    pub input_offset: DVector<f64>,
}

/// [`NominalTerms`] on fixed-size matrices (no allocation), with the
/// vessel state the model saw and the whole inertial evaluation (energies,
/// payload Jacobian) for laws that need more than `M` and `φ`.
#[derive(Debug, Clone, Copy)]
pub struct StaticNominalTerms<const N: usize> {
    pub vessel: cranetwin_dynamics::VesselState,
    pub terms: InertialTerms<f64, N>,
    /// `E`: its first `m` columns are used.
    pub input_map: SMatrix<f64, N, N>,
    pub input_offset: SVector<f64, N>,
}

/// Evaluates the nominal model on fixed-size matrices. With
/// `use_vessel = false` the controller ignores the vessel's motion (a
/// crane without a motion sensor).
pub fn nominal_terms_static<M: CraneModel<N>, const N: usize>(
    model: &Plant<M, N>,
    m: &Measurement<N>,
    use_vessel: bool,
) -> Result<StaticNominalTerms<N>, ControlError> {
    static_terms_with(model, m, use_vessel, |arrays| {
        (model.inertial_terms(&m.q, &m.qd, arrays), ())
    })
    .map(|(terms, ())| terms)
}

/// [`nominal_terms_static`] and the nominal model's ground-frame sway
/// (value, rate, Jacobian) at the measured state, from one evaluation of
/// its kinematics ([`Plant::inertial_terms_and_ground_sway`]).
pub fn nominal_terms_and_ground_sway<M: CraneModel<N>, const N: usize>(
    model: &Plant<M, N>,
    m: &Measurement<N>,
    use_vessel: bool,
) -> Result<(StaticNominalTerms<N>, GroundSwayJets<N>), ControlError> {
    static_terms_with(model, m, use_vessel, |arrays| {
        model.inertial_terms_and_ground_sway(&m.q, &m.qd, arrays)
    })
}

/// The pass of [`nominal_terms_and_ground_sway`] (`M`, `φ` and the
/// ground-frame sway at the measured state and vessel) evaluated by a
/// caller, for [`crate::controller::Controller::control_given`]. It
/// borrows them: a pass is about 500 bytes, and a group's four would be
/// copied on every step.
#[derive(Debug, Clone, Copy)]
pub struct GivenPass<'a, const N: usize> {
    pub terms: &'a InertialTerms<f64, N>,
    pub sway: &'a GroundSwayJets<N>,
}

/// [`nominal_terms_and_ground_sway`] with its pass `given`: the same
/// checks of the measurement and the same input map, not the pass.
pub fn nominal_terms_given<M: CraneModel<N>, const N: usize>(
    model: &Plant<M, N>,
    m: &Measurement<N>,
    use_vessel: bool,
    given: GivenPass<'_, N>,
) -> Result<(StaticNominalTerms<N>, GroundSwayJets<N>), ControlError> {
    static_terms_with(model, m, use_vessel, |_| (*given.terms, *given.sway))
}

fn static_terms_with<M: CraneModel<N>, const N: usize, X>(
    model: &Plant<M, N>,
    m: &Measurement<N>,
    use_vessel: bool,
    evaluate: impl FnOnce(&[[f64; 6]; 3]) -> (InertialTerms<f64, N>, X),
) -> Result<(StaticNominalTerms<N>, X), ControlError> {
    model.check_state(m.t, &m.q, &m.qd)?;
    let vessel = if use_vessel {
        model.effective_vessel(m.t, &m.vessel)?
    } else {
        cranetwin_dynamics::VesselState::STILL
    };
    let arrays = vessel_arrays(&vessel);
    let (terms, extra) = evaluate(&arrays);
    let (input_map, input_offset) = model.model.input_map(&m.q, &arrays[0]);
    Ok((
        StaticNominalTerms {
            vessel,
            terms,
            input_map,
            input_offset,
        },
        extra,
    ))
}

/// Evaluates the nominal model ([`nominal_terms_static`] as dynamic-size
/// matrices, the input map cut to the actuators).
pub fn nominal_terms<M: CraneModel<N>, const N: usize>(
    model: &Plant<M, N>,
    m: &Measurement<N>,
    use_vessel: bool,
) -> Result<NominalTerms, ControlError> {
    let st = nominal_terms_static(model, m, use_vessel)?;
    let inputs = M::ACTUATORS.len();
    Ok(NominalTerms {
        mass_matrix: DMatrix::from_fn(N, N, |i, j| st.terms.mass_matrix[(i, j)]),
        phi: DVector::from_fn(N, |i, _| st.terms.bias[i]),
        input_map: DMatrix::from_fn(N, inputs, |i, j| st.input_map[(i, j)]),
        input_offset: DVector::from_fn(N, |i, _| st.input_offset[i]),
    })
}

pub(crate) fn sv_to_dv<const N: usize>(v: &SVector<f64, N>) -> DVector<f64> {
    DVector::from_fn(N, |i, _| v[i])
}

/// The actuator inputs that hold the nominal model still at `q` against
/// gravity: solves `E_a(q) u = φ_a(q, 0) − e0_a(q)` over the actuated rows
/// (least squares if `E_a` is not square).
pub fn gravity_feedforward<M: CraneModel<N>, const N: usize>(
    model: &Plant<M, N>,
    t: f64,
    q: &SVector<f64, N>,
) -> Result<DVector<f64>, ControlError> {
    let m = Measurement {
        t,
        q: *q,
        qd: SVector::zeros(),
        vessel: cranetwin_dynamics::VesselState::STILL,
    };
    let nt = nominal_terms(model, &m, false)?;
    actuator_inputs_for::<M, N>(&nt, &(&nt.phi - &nt.input_offset), t)
}

/// The actuator inputs `u` whose generalised force matches `tau` on the
/// actuated rows: `E_a(q) u = tau_a` (least squares if `E_a` is not square).
pub fn actuator_inputs_for<M: CraneModel<N>, const N: usize>(
    nt: &NominalTerms,
    tau: &DVector<f64>,
    t: f64,
) -> Result<DVector<f64>, ControlError> {
    let actuated: Vec<usize> = (0..N).filter(|i| M::COORDINATES[*i].actuated).collect();
    let e_a = DMatrix::from_fn(actuated.len(), nt.input_map.ncols(), |r, c| {
        nt.input_map[(actuated[r], c)]
    });
    let rhs = DVector::from_fn(actuated.len(), |r, _| tau[actuated[r]]);
    e_a.svd(true, true)
        .solve(&rhs, 1e-12)
        .map_err(|_| ControlError::SingularInputGain { t })
}
