//! `cranetwin model …`: plant inspection for control engineers.

use anyhow::{bail, Context};
use cranetwin_api::model::{EvalInput, EvalOutput, FieldError, LinearizeInput, LinearizeOutput};
use cranetwin_dynamics::spec::{DynInput, LinearizationMethod, ModelSpec, SpecError, MODEL_KINDS};
use cranetwin_dynamics::StepError;
use serde_json::{json, Value};

fn field_error(e: &SpecError) -> FieldError {
    let field = match e {
        SpecError::Param(p) => Some(format!("model.{}", p.field)),
        SpecError::Length { field, .. } => Some((*field).to_string()),
        SpecError::Step(StepError::LimitLeft { .. }) => Some("q".to_string()),
        SpecError::Step(StepError::NonFinite { quantity, .. }) => Some((*quantity).to_string()),
        SpecError::Step(StepError::VesselOnFixedBase { .. }) => Some("vessel".to_string()),
        SpecError::Step(_) => None,
        SpecError::Method(_) => Some("method".to_string()),
    };
    FieldError {
        field,
        message: e.to_string(),
    }
}

fn eval_one(input: &EvalInput) -> Result<EvalOutput, FieldError> {
    let plant = input
        .model
        .build()
        .map_err(|e| field_error(&SpecError::Param(e)))?;
    let n = plant.dof();
    let zeros = vec![0.0; n];
    let qd = input.q_dot.clone().unwrap_or_else(|| zeros.clone());
    let u = input
        .u
        .clone()
        .unwrap_or_else(|| vec![0.0; plant.actuators().len()]);
    let d = input.disturbance.clone().unwrap_or(zeros);
    let given = match (&input.u, &input.tau) {
        (Some(_), Some(_)) => {
            return Err(FieldError {
                field: Some("tau".into()),
                message: "give either u (actuator inputs) or tau (generalised forces), not both"
                    .into(),
            })
        }
        (_, Some(tau)) => DynInput::GeneralizedForces(tau),
        _ => DynInput::Actuators(&u),
    };
    let e = plant
        .evaluate(
            input.t_s,
            &input.q,
            &qd,
            given,
            &input.vessel,
            input.wind_velocity_m_s,
            &d,
        )
        .map_err(|e| field_error(&e))?;
    Ok(EvalOutput {
        coordinates: plant
            .coordinates()
            .iter()
            .map(|c| c.name.to_string())
            .collect(),
        evaluation: e,
    })
}

/// Evaluates every element of a JSON array; returns the array with results
/// (or an `error`) added to each element, and the number of failures.
pub fn eval(text: &str) -> anyhow::Result<(Value, usize)> {
    let doc: Value = serde_json::from_str(text).context("input is not valid JSON")?;
    let Value::Array(items) = doc else {
        bail!(
            "input must be a JSON array of states (got {})",
            kind_of(&doc)
        );
    };
    let mut failures = 0;
    let mut out = Vec::with_capacity(items.len());
    for (i, item) in items.into_iter().enumerate() {
        let Value::Object(mut obj) = item else {
            failures += 1;
            out.push(json!({"error": {"field": Value::Null, "message": format!("element {i} is not an object")}}));
            continue;
        };
        let parsed: Result<EvalInput, _> = serde_json::from_value(Value::Object(obj.clone()));
        let result = match parsed {
            Ok(input) => eval_one(&input),
            Err(e) => Err(FieldError {
                field: None,
                message: e.to_string(),
            }),
        };
        match result {
            Ok(r) => {
                if let Value::Object(add) = serde_json::to_value(r)? {
                    obj.extend(add);
                }
            }
            Err(e) => {
                failures += 1;
                obj.insert("error".into(), serde_json::to_value(e)?);
            }
        }
        out.push(Value::Object(obj));
    }
    Ok((Value::Array(out), failures))
}

fn kind_of(v: &Value) -> &'static str {
    match v {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "an array",
        Value::Object(_) => "an object",
    }
}

fn rows(m: &nalgebra::DMatrix<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|i| m.row(i).iter().copied().collect())
        .collect()
}

/// Linearises about the operating point in `text`.
pub fn linearize(text: &str) -> anyhow::Result<LinearizeOutput> {
    let input: LinearizeInput = serde_json::from_str(text).context("invalid linearize request")?;
    let plant = input
        .model
        .build()
        .map_err(|e| anyhow::anyhow!(field_error(&SpecError::Param(e)).message))?;
    let n = plant.dof();
    let qd = input.q_dot.clone().unwrap_or_else(|| vec![0.0; n]);
    let u = input
        .u
        .clone()
        .unwrap_or_else(|| vec![0.0; plant.actuators().len()]);
    let lin = plant
        .linearize(
            input.method,
            &input.q,
            &qd,
            &u,
            &input.vessel,
            input.wind_velocity_m_s,
        )
        .map_err(|e| anyhow::anyhow!(field_error(&e).message))?;
    let names: Vec<String> = plant
        .coordinates()
        .iter()
        .map(|c| c.name.to_string())
        .collect();
    let form = match input.method {
        LinearizationMethod::Jacobian => {
            "x_dot ≈ f0 + A (x − x0) + B (u − u0) + D d, x = [q; q_dot], exact Jacobians at (x0, u0); Coulomb friction excluded"
        }
        LinearizationMethod::TeixeiraZak => {
            "x_dot ≈ A x + B u + D d in absolute coordinates (Teixeira & Zak [134], thesis Sec. 3.4.1); A x0 = f(x0, 0); Coulomb friction excluded"
        }
    };
    Ok(LinearizeOutput {
        model: plant.kind().to_string(),
        method: input.method,
        form: form.to_string(),
        state: names
            .iter()
            .cloned()
            .chain(names.iter().map(|n| format!("{n}_dot")))
            .collect(),
        inputs: plant
            .actuators()
            .iter()
            .map(|a| a.name.to_string())
            .collect(),
        disturbances: names,
        a: rows(&lin.a),
        b: rows(&lin.b),
        d: rows(&lin.d),
        f0: lin.f0.iter().copied().collect(),
    })
}

/// Coordinates, actuators and thesis parameters of one model or all.
pub fn describe(kind: Option<&str>) -> anyhow::Result<Value> {
    let kinds: Vec<&str> = match kind {
        Some(k) if MODEL_KINDS.contains(&k) => vec![k],
        Some(k) => bail!(
            "unknown model kind {k:?}; known kinds: {}",
            MODEL_KINDS.join(", ")
        ),
        None => MODEL_KINDS.to_vec(),
    };
    let mut out = Vec::new();
    for k in kinds {
        let plant = ModelSpec::thesis(k).expect("known kind").build()?;
        let coordinates: Vec<Value> = plant
            .coordinates()
            .iter()
            .map(|c| json!({"name": c.name, "unit": c.unit, "actuated": c.actuated, "limit": c.kind.limit()}))
            .collect();
        let actuators: Vec<Value> = plant
            .actuators()
            .iter()
            .map(|a| json!({"name": a.name, "unit": a.unit}))
            .collect();
        out.push(json!({
            "kind": k,
            "coordinates": coordinates,
            "actuators": actuators,
            "vessel_coupling": format!("{:?}", plant.vessel_coupling()),
            "thesis_model": plant.spec(),
        }));
    }
    Ok(if out.len() == 1 {
        out.remove(0)
    } else {
        Value::Array(out)
    })
}
