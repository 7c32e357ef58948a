//! The numbers a study writes into a scenario document: every float moved to a fixed point of
//! the core's JSON text round trip (so a sample flown here and re-read from its JSON are
//! bit-identical), the canonical base document, the shape of a numeric value, and a draw
//! combined with a nominal value elementwise.

use serde_json::{Number, Value};

use super::dist::Apply;
use crate::config::ScenarioConfig;
use crate::error::{CoreError, CoreResult};
use crate::mc::columns::OutputLayout;

/// Shape of a numeric value: `[]` for a number, `[n, m, ...]` for (rectangular) arrays; `None`
/// if it is not all numbers.
pub(crate) fn numeric_shape(v: &Value) -> Option<Vec<usize>> {
    match v {
        Value::Number(_) => Some(Vec::new()),
        Value::Array(items) => {
            let first = numeric_shape(items.first()?)?;
            for it in &items[1..] {
                if numeric_shape(it)? != first {
                    return None;
                }
            }
            let mut shape = vec![items.len()];
            shape.extend(first);
            Some(shape)
        }
        _ => None,
    }
}

/// Whether a number, or every number of a (nested) array, is finite.
pub(crate) fn all_finite(v: &Value) -> bool {
    match v {
        Value::Number(n) => n.as_f64().is_some_and(f64::is_finite),
        Value::Array(items) => items.iter().all(all_finite),
        _ => false,
    }
}

/// The nearest fixed point of `x -> parse(format(x))` under serde_json's own formatting and
/// parsing. serde_json's default float parser is not correctly rounded (it can be one ulp off
/// for 17-digit numbers), so a value written to text and read back by the core may move; a
/// fixed point does not. Python's float text round trip is exact, so a value at its fixed point also
/// survives a trip through Python. A no-op when serde_json parses exactly.
pub fn json_fixed_point(x: f64) -> f64 {
    if !x.is_finite() {
        return x;
    }
    let mut x = x;
    // The text in a buffer on the stack (no allocation per value written); serde_json's own
    // writer and reader, as `to_string` and `from_str` would use.
    let mut buf = [0u8; 64];
    for _ in 0..8 {
        let mut w: &mut [u8] = &mut buf;
        if serde_json::to_writer(&mut w, &x).is_err() {
            return x;
        }
        let len = 64 - w.len();
        let y: f64 = match serde_json::from_slice(&buf[..len]) {
            Ok(y) => y,
            Err(_) => return x,
        };
        if y.to_bits() == x.to_bits() {
            return x;
        }
        x = y;
    }
    x
}

/// `x` as a JSON number (None if it is not finite).
pub(crate) fn number(x: f64) -> Option<Value> {
    Number::from_f64(x).map(Value::Number)
}

/// Moves every float of a document to its [`json_fixed_point`], in place.
pub(crate) fn to_json_fixed_points(v: &mut Value) {
    match v {
        Value::Number(n) if n.is_f64() => {
            if let Some(s) = n
                .as_f64()
                .and_then(|x| Number::from_f64(json_fixed_point(x)))
            {
                *n = s;
            }
        }
        Value::Array(items) => items.iter_mut().for_each(to_json_fixed_points),
        Value::Object(map) => map.values_mut().for_each(to_json_fixed_points),
        _ => {}
    }
}

/// `nominal` combined with `x` elementwise; Err(value) on a non-finite result.
pub(crate) fn combine_elementwise(nominal: &Value, apply: Apply, x: f64) -> Result<Value, f64> {
    match nominal {
        Value::Number(n) => {
            let v = json_fixed_point(apply.combine(n.as_f64().unwrap_or(f64::NAN), x));
            number(v).ok_or(v)
        }
        Value::Array(items) => items
            .iter()
            .map(|it| combine_elementwise(it, apply, x))
            .collect::<Result<Vec<_>, _>>()
            .map(Value::Array),
        other => Ok(other.clone()),
    }
}

/// `nominal` combined with a row of the same shape elementwise.
pub(crate) fn combine_rows(nominal: &Value, apply: Apply, row: &Value) -> Result<Value, f64> {
    match (nominal, row) {
        (_, Value::Number(r)) => {
            let r = r.as_f64().unwrap_or(f64::NAN);
            match nominal {
                Value::Number(n) => {
                    let v = json_fixed_point(apply.combine(n.as_f64().unwrap_or(f64::NAN), r));
                    number(v).ok_or(v)
                }
                // Absolute onto an unset value.
                _ => {
                    let v = json_fixed_point(r);
                    number(v).ok_or(v)
                }
            }
        }
        (Value::Array(ns), Value::Array(rs)) => ns
            .iter()
            .zip(rs)
            .map(|(n, r)| combine_rows(n, apply, r))
            .collect::<Result<Vec<_>, _>>()
            .map(Value::Array),
        (_, Value::Array(rs)) => rs
            .iter()
            .map(|r| combine_rows(&Value::Null, Apply::Absolute, r))
            .collect::<Result<Vec<_>, _>>()
            .map(Value::Array),
        (_, other) => Ok(other.clone()),
    }
}

/// The canonical document of a base scenario (every field present with its default, unset
/// options null, every number moved to its [`json_fixed_point`]), what a batch modifies in
/// place per sample, and the output columns of its flights.
pub(crate) fn canonical_base(base_json: &str) -> CoreResult<(Value, OutputLayout)> {
    let cfg = ScenarioConfig::from_json(base_json)?;
    let layout = OutputLayout::of(&cfg);
    let mut base =
        serde_json::to_value(&cfg).map_err(|e| CoreError::parse(None, format!("base: {e}")))?;
    to_json_fixed_points(&mut base);
    Ok((base, layout))
}

#[cfg(test)]
mod tests {
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;
    use rand_distr::{Distribution, StandardNormal};

    use super::*;

    #[test]
    fn json_fixed_point_survives_the_text_round_trip() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for _ in 0..20_000 {
            let z: f64 = StandardNormal.sample(&mut rng);
            let x = json_fixed_point(0.95 + 0.01 * z);
            let back: f64 = serde_json::from_str(&serde_json::to_string(&x).unwrap()).unwrap();
            assert_eq!(back.to_bits(), x.to_bits());
        }
    }

    /// The fixed point through `to_string` / `from_str` (what the stack buffer replaced).
    fn fixed_point_by_strings(mut x: f64) -> f64 {
        if !x.is_finite() {
            return x;
        }
        for _ in 0..8 {
            let y: f64 = serde_json::from_str(&serde_json::to_string(&x).unwrap()).unwrap();
            if y.to_bits() == x.to_bits() {
                return x;
            }
            x = y;
        }
        x
    }

    #[test]
    fn the_stack_buffer_gives_the_strings_fixed_point() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let extremes = [
            0.0,
            -0.0,
            f64::MIN_POSITIVE,
            -f64::MIN_POSITIVE / 3.0,
            f64::MAX,
            f64::MIN,
            5e-324,
            1.2345678901234567e-300,
            -9.87654321098765e299,
            f64::NAN,
            f64::INFINITY,
        ];
        let drawn = (0..50_000).map(|i| {
            let z: f64 = StandardNormal.sample(&mut rng);
            z * 10f64.powi(i % 40 - 20)
        });
        for x in extremes.into_iter().chain(drawn) {
            let (a, b) = (json_fixed_point(x), fixed_point_by_strings(x));
            assert!(
                a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()),
                "{x:e}"
            );
        }
    }
}
