//! The method parameters of a live session, from the method's own table as a client sends it
//! (`serve`'s init `params`, the Python module's `LiveSession(params=…)`): the keys of a
//! scenario's table of that method (`{"k1": 0.2, "stop_error": 0.05}` for `trifocal`).

use crate::{Method, MethodParams, ParamError};
use thiserror::Error;

/// A parameter table that does not make valid parameters of its method.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum LiveParamsError {
    /// Not a table of the method's fields (an unknown key, a value of the wrong type).
    #[error("params: {0}")]
    Table(String),
    /// A value out of range (`[trifocal] k1: must be in (0, 1000000] (got 0)`).
    #[error("params: {0}")]
    Invalid(#[from] ParamError),
}

/// The parameters of `method` from its table (None: the defaults); the other methods keep
/// their defaults. A live tracker mismatches points, so the trifocal law runs its robust
/// estimate unless the table says `"robust": false` (or names the estimator `"constrained"`
/// without saying `robust`); under `trifocal-fov`, whose table holds only its own options, it
/// always does.
pub fn live_params(
    method: Method,
    table: Option<serde_json::Value>,
) -> Result<MethodParams, LiveParamsError> {
    let mut table = table.unwrap_or_else(|| serde_json::Value::Object(serde_json::Map::new()));
    if method == Method::Trifocal {
        if let serde_json::Value::Object(map) = &mut table {
            let estimator_is_linear = map
                .get("estimator")
                .is_none_or(|e| e.as_str() == Some("linear"));
            if estimator_is_linear {
                map.entry("robust").or_insert(serde_json::Value::Bool(true));
            }
        }
    }
    let mut wrapped = serde_json::Map::new();
    wrapped.insert(method.name().to_string(), table);
    let mut params: MethodParams = serde_json::from_value(serde_json::Value::Object(wrapped))
        .map_err(|e| LiveParamsError::Table(e.to_string()))?;
    if method == Method::TrifocalFov {
        // its table is its own options; the law underneath runs the live robust default
        params.trifocal.robust = true;
    }
    params.validate()?;
    Ok(params)
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn the_trifocal_law_is_robust_unless_told_otherwise() {
        assert!(live_params(Method::Trifocal, None).unwrap().trifocal.robust);
        let off = live_params(Method::Trifocal, Some(json!({"robust": false}))).unwrap();
        assert!(!off.trifocal.robust);
        let k1 = live_params(Method::Trifocal, Some(json!({"k1": 0.3}))).unwrap();
        assert_eq!(k1.trifocal.k1, 0.3);
        assert!(k1.trifocal.robust);
    }

    #[test]
    fn bad_tables_are_one_line_errors_naming_the_field() {
        let unknown = live_params(Method::Ibvs, Some(json!({"lambdaa": 1.0}))).unwrap_err();
        assert!(
            unknown
                .to_string()
                .starts_with("params: unknown field `lambdaa`"),
            "{unknown}"
        );
        let range = live_params(Method::Trifocal, Some(json!({"k1": 0.0}))).unwrap_err();
        assert!(
            range.to_string().starts_with("params: [trifocal] k1: "),
            "{range}"
        );
    }
}
