//! JSON input of the command line, parsed field by field so that every error names the field.

use nalgebra::DMatrix;
use serde_json::Value;

use super::CliError;
use crate::lti::StateSpace;
use crate::supply::SupplyRate;

/// Read and parse a JSON file.
pub(crate) fn read_json(path: &std::path::Path) -> Result<Value, CliError> {
    let text = std::fs::read_to_string(path).map_err(|e| CliError::Input(format!("cannot read {}: {e}", path.display())))?;
    serde_json::from_str(&text).map_err(|e| CliError::Input(format!("{} is not valid JSON: {e}", path.display())))
}

pub(crate) fn field<'a>(v: &'a Value, name: &str, path: &str) -> Result<&'a Value, CliError> {
    let obj = v.as_object().ok_or_else(|| CliError::Input(format!("{path} must be a JSON object")))?;
    obj.get(name).ok_or_else(|| CliError::Input(format!("missing field {}", join(path, name))))
}

pub(crate) fn join(path: &str, name: &str) -> String {
    if path.is_empty() {
        name.to_string()
    } else {
        format!("{path}.{name}")
    }
}

/// A number (finite).
pub(crate) fn number(v: &Value, path: &str) -> Result<f64, CliError> {
    let x = v.as_f64().ok_or_else(|| CliError::Input(format!("{path} must be a number")))?;
    if !x.is_finite() {
        return Err(CliError::Input(format!("{path} must be finite")));
    }
    Ok(x)
}

/// A matrix given as an array of rows. `[]` is the 0×0 matrix; `[[]]` a 1×0 one.
pub(crate) fn matrix(v: &Value, path: &str) -> Result<DMatrix<f64>, CliError> {
    let rows = v.as_array().ok_or_else(|| CliError::Input(format!("{path} must be an array of rows (arrays of numbers)")))?;
    if rows.is_empty() {
        return Ok(DMatrix::zeros(0, 0));
    }
    let mut data = Vec::new();
    let mut ncols = None;
    for (i, r) in rows.iter().enumerate() {
        let r = r.as_array().ok_or_else(|| CliError::Input(format!("{path}[{i}] must be an array of numbers (a row)")))?;
        match ncols {
            None => ncols = Some(r.len()),
            Some(c) if c != r.len() => return Err(CliError::Input(format!("{path} has ragged rows: row 0 has {c} entries, row {i} has {}", r.len()))),
            _ => {}
        }
        for (j, x) in r.iter().enumerate() {
            data.push(number(x, &format!("{path}[{i}][{j}]"))?);
        }
    }
    Ok(DMatrix::from_row_slice(rows.len(), ncols.unwrap_or(0), &data))
}

/// `{"A":…, "B":…, "C":…, "D":…}`; `D` may be omitted (zero).
pub(crate) fn system(v: &Value, path: &str) -> Result<StateSpace, CliError> {
    let a = matrix(field(v, "A", path)?, &join(path, "A"))?;
    let b = matrix(field(v, "B", path)?, &join(path, "B"))?;
    let c = matrix(field(v, "C", path)?, &join(path, "C"))?;
    let d = match v.as_object().and_then(|o| o.get("D")) {
        Some(d) => matrix(d, &join(path, "D"))?,
        None => DMatrix::zeros(c.nrows(), b.ncols()),
    };
    StateSpace::new(a, b, c, d).map_err(|e| CliError::Input(format!("{path}: {e}")))
}

/// `{"Q":…, "S":…, "R":…}`.
pub(crate) fn supply(v: &Value, path: &str) -> Result<SupplyRate, CliError> {
    let q = matrix(field(v, "Q", path)?, &join(path, "Q"))?;
    let s = matrix(field(v, "S", path)?, &join(path, "S"))?;
    let r = matrix(field(v, "R", path)?, &join(path, "R"))?;
    SupplyRate::new(q, s, r).map_err(|e| CliError::Input(format!("{path}: {e}")))
}
