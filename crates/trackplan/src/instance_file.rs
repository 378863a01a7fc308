//! The planning-instance file (`trackplan export --instance`, `trackplan plan --instance`): the
//! planner's [`Instance`] as pretty JSON.
//!
//! Format: `{"nodes": [{id, q, r, x_m, y_m, p_loss}], "moves": [{from, to, cost_s, p_ij,
//! messages?, energy_j?}], "o", "d", "delta", "seed"?, "energy_budget_j"?, "gap"?: {loss_threshold,
//! max_s}}`. Unknown fields are rejected. Node ids are arbitrary distinct u64; moves and `o`, `d`
//! refer to ids; several moves may join two nodes. A move's score is `1 - p_ij`
//! (`docs/model.md`). The optional fields are written only when set, so files without them (the
//! flat model: one message per move, no energy, no budgets) read and write as before; a move
//! without `messages` carries one message, without `energy_j` none. Every field is validated as it
//! is read ([`Instance::validate`]).

use thiserror::Error;
use trackplan_planner::{Instance, InstanceError};

/// Bytes of instance JSON per AU of a hexagonal grid (one node and six moves): the largest
/// measured, rounded up.
pub const JSON_BYTES_PER_AU: u64 = 700;

/// Why an instance file cannot be read.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum InstanceFileError {
    /// The text is not valid JSON for the format (serde's message includes line and column).
    #[error("instance JSON: {0}")]
    Json(String),
    /// A field value is invalid (the message names the field and index).
    #[error(transparent)]
    Invalid(#[from] InstanceError),
}

/// Parses and validates an instance file.
pub fn parse(text: &str) -> Result<Instance, InstanceFileError> {
    let instance: Instance =
        serde_json::from_str(text).map_err(|e| InstanceFileError::Json(e.to_string()))?;
    instance.validate()?;
    Ok(instance)
}

/// The instance file's text: pretty JSON.
pub fn to_json(instance: &Instance) -> String {
    serde_json::to_string_pretty(instance).expect("an instance always serializes")
}

#[cfg(test)]
mod tests {
    use super::*;
    use trackplan_planner::{InstanceGap, InstanceMove, InstanceNode};

    fn tiny() -> Instance {
        let node = |id, q, p_loss| InstanceNode {
            id,
            q,
            r: 0,
            x_m: 7.5 * q as f64,
            y_m: 0.0,
            p_loss,
        };
        let mv = |from, to| InstanceMove {
            from,
            to,
            cost_s: 1.0,
            p_ij: 0.25,
            messages: None,
            energy_j: None,
        };
        Instance {
            nodes: vec![node(10, 0, 0.0), node(20, 1, 0.5), node(30, 2, 0.0)],
            moves: vec![mv(10, 20), mv(20, 30), mv(20, 10), mv(30, 20)],
            o: 10,
            d: 30,
            delta: 0.5,
            seed: Some(7),
            energy_budget_j: None,
            gap: None,
        }
    }

    #[test]
    fn round_trip_writes_optional_fields_only_when_set() {
        let inst = tiny();
        assert_eq!(parse(&to_json(&inst)).unwrap(), inst);
        let text = to_json(&inst);
        for absent in ["messages", "energy_j", "energy_budget_j", "gap"] {
            assert!(!text.contains(absent), "{absent} written when unset");
        }
        assert!(text.contains("\"seed\": 7"));
        let mut inst = tiny();
        inst.moves.push(InstanceMove {
            messages: Some(2.0),
            energy_j: Some(30.0),
            ..inst.moves[0].clone()
        });
        inst.energy_budget_j = Some(100.0);
        inst.gap = Some(InstanceGap {
            loss_threshold: 0.6,
            max_s: 4.0,
        });
        assert_eq!(parse(&to_json(&inst)).unwrap(), inst);
    }

    #[test]
    fn errors_name_the_field() {
        let text = to_json(&tiny()).replace("\"p_loss\"", "\"p_lost\"");
        let e = parse(&text).unwrap_err().to_string();
        assert!(
            e.starts_with("instance JSON: unknown field `p_lost`"),
            "{e}"
        );
        let text = to_json(&tiny()).replace("\"delta\": 0.5,", "");
        let e = parse(&text).unwrap_err().to_string();
        assert!(e.contains("missing field `delta`"), "{e}");
        let text = to_json(&tiny()).replace("\"o\": 10", "\"o\": -3");
        assert!(matches!(parse(&text), Err(InstanceFileError::Json(_))));
        // parsed, then validated: the field and its index
        let text = to_json(&tiny()).replace("\"p_ij\": 0.25", "\"p_ij\": 1.25");
        assert_eq!(
            parse(&text).unwrap_err().to_string(),
            "moves[0].p_ij = 1.25 is outside [0, 1]"
        );
    }
}
