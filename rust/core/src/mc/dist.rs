//! The distributions a dispersion draws from: the declaration (`DistDoc`, part of the
//! dispersion document), its checks (`check_dist`), the validated `Dist` and its sampling,
//! and how a draw combines with the nominal value (`Apply`).

use rand::RngExt;
use rand_distr::{Distribution, Exp1, StandardNormal};
use schemars::JsonSchema;
use serde::Deserialize;
use serde_json::Value;

use super::dispersion_error;
use super::values::{all_finite, json_fixed_point, numeric_shape, to_json_fixed_points};
use crate::error::{CoreError, CoreResult};

/// A distribution as written in a dispersion entry: `dist = "<kind>"` with the kind's
/// parameters beside it (the entry's other keys are its target: `path`, `apply`, ...).
///
/// Serde reads a kind's parameters as the content of its variant (`{"normal": {...}}`, so that
/// errors keep the parameter's path); [`dist_from_map`] and `study::doc` put the `dist` key
/// beside them, in the document and in its schema.
#[derive(Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub(crate) enum DistDoc {
    /// Normal N(mean, std).
    Normal {
        /// Left out: 0 for `apply = "delta"`, 1 for `"scale"` (an unbiased perturbation);
        /// `"absolute"` needs it.
        #[serde(default)]
        mean: Option<f64>,
        /// Standard deviation, >= 0.
        std: f64,
    },
    /// Normal N(mean, std) restricted to [low, high] (a left-out bound is infinite).
    TruncatedNormal {
        /// Left out: 0 for `apply = "delta"`, 1 for `"scale"`; `"absolute"` needs it.
        #[serde(default)]
        mean: Option<f64>,
        /// Standard deviation of the untruncated normal, >= 0.
        std: f64,
        #[serde(default)]
        low: Option<f64>,
        #[serde(default)]
        high: Option<f64>,
    },
    /// Uniform on [low, high).
    Uniform { low: f64, high: f64 },
    /// exp(N(mu, sigma)): median exp(mu).
    LogNormal {
        #[serde(default)]
        mu: f64,
        /// Log-space standard deviation, >= 0.
        sigma: f64,
    },
    /// Triangular on [low, high] with its peak at `mode`.
    Triangular { low: f64, mode: f64, high: f64 },
    /// User-supplied values: `values`, or a `csv` file's `column` (read by the dispersion
    /// file's reader, relative to the file, into `values`).
    Samples {
        /// Numbers, or (rectangular) arrays of the target's shape.
        #[serde(default)]
        values: Option<Vec<Value>>,
        /// A CSV file of samples (instead of `values`).
        #[serde(default)]
        csv: Option<String>,
        /// The CSV column (needed when the file has several).
        #[serde(default)]
        column: Option<String>,
        #[serde(default)]
        pick: Pick,
        /// Dispersions of the same group take the same row.
        #[serde(default)]
        group: Option<String>,
    },
}

/// A distribution from its table as written (`dist` and its parameters). Errors give the key
/// at fault (`std`; `dist` for the kind itself) and serde's message.
pub(crate) fn dist_from_map(
    mut map: serde_json::Map<String, Value>,
) -> Result<DistDoc, (Option<String>, String)> {
    let kind = match map.remove("dist") {
        Some(Value::String(k)) => k,
        Some(_) => {
            return Err((
                Some("dist".into()),
                "invalid type: expected a string".into(),
            ))
        }
        None => return Err((Some("dist".into()), "missing field `dist`".into())),
    };
    let tagged = Value::Object([(kind, Value::Object(map))].into_iter().collect());
    serde_path_to_error::deserialize(tagged).map_err(|e| {
        // The path is `<kind>.<param>`: the parameter's own; none (or the kind) is `dist`.
        let path = e.path().to_string();
        let message = e.into_inner().to_string();
        let param = path.split_once('.').map(|(_, p)| p.to_string());
        let param = match (param, message.strip_prefix("missing field `")) {
            (_, Some(rest)) => Some(rest.split('`').next().unwrap_or_default().to_string()),
            (Some(p), None) if !p.is_empty() => Some(p),
            _ => Some("dist".to_string()),
        };
        (param, message)
    })
}

/// How a dispersion's draw combines with the nominal value.
#[derive(Deserialize, JsonSchema, Clone, Copy, Debug, PartialEq, Eq, Default)]
#[serde(rename_all = "snake_case")]
pub enum Apply {
    /// nominal + draw
    #[default]
    Delta,
    /// nominal * draw
    Scale,
    /// the draw replaces the nominal
    Absolute,
}

impl Apply {
    #[inline]
    pub(crate) fn combine(self, nominal: f64, x: f64) -> f64 {
        match self {
            Apply::Delta => nominal + x,
            Apply::Scale => nominal * x,
            Apply::Absolute => x,
        }
    }
    pub(crate) fn name(self) -> &'static str {
        match self {
            Apply::Delta => "delta",
            Apply::Scale => "scale",
            Apply::Absolute => "absolute",
        }
    }
}

/// Which row of a `samples` dispersion a sample takes.
#[derive(Deserialize, JsonSchema, Clone, Copy, Debug, PartialEq, Eq, Default)]
#[serde(rename_all = "snake_case")]
pub enum Pick {
    /// Row i for sample i.
    #[default]
    Index,
    /// A uniformly random row.
    Random,
}

/// User-supplied sample rows: numbers, or arrays of the target's shape.
#[derive(Clone, Debug)]
pub enum Rows {
    Scalar(Vec<f64>),
    Array(Vec<Value>),
}

impl Rows {
    pub fn len(&self) -> usize {
        match self {
            Rows::Scalar(v) => v.len(),
            Rows::Array(v) => v.len(),
        }
    }
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// A validated distribution.
#[derive(Clone, Debug)]
pub enum Dist {
    Normal {
        mean: f64,
        std: f64,
    },
    /// Normal(mean, std) restricted to [low, high] (infinite when unbounded).
    TruncatedNormal {
        mean: f64,
        std: f64,
        low: f64,
        high: f64,
    },
    Uniform {
        low: f64,
        high: f64,
    },
    /// exp(Normal(mu, sigma)).
    LogNormal {
        mu: f64,
        sigma: f64,
    },
    Triangular {
        low: f64,
        mode: f64,
        high: f64,
    },
    Samples {
        rows: Rows,
        pick: Pick,
        group: Option<String>,
    },
}

/// One draw: a number, or a row of a `samples` dispersion.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Draw {
    Value(f64),
    Row(usize),
}

const MAX_REJECTIONS: usize = 1_000_000;

/// A standard normal restricted to [a, b] (a < b, either may be infinite). Rejection from the
/// normal when the interval holds enough of it, otherwise Robert's (1995) uniform or
/// exponential proposals; the acceptance rate stays above about 0.3 for any interval.
fn standard_truncated_normal<R: rand::Rng + ?Sized>(rng: &mut R, a: f64, b: f64) -> f64 {
    if b < 0.0 {
        return -standard_truncated_normal(rng, -b, -a);
    }
    let fallback = a.max(0.0).min(b);
    if a <= 0.0 {
        if b - a >= 2.5 {
            for _ in 0..MAX_REJECTIONS {
                let z: f64 = StandardNormal.sample(rng);
                if z >= a && z <= b {
                    return z;
                }
            }
        } else {
            for _ in 0..MAX_REJECTIONS {
                let z = a + (b - a) * rng.random::<f64>();
                if rng.random::<f64>() <= (-0.5 * z * z).exp() {
                    return z;
                }
            }
        }
    } else {
        let w = b - a;
        if w <= 1.0 && a * w <= 1.0 {
            for _ in 0..MAX_REJECTIONS {
                let z = a + w * rng.random::<f64>();
                if rng.random::<f64>() <= (0.5 * (a * a - z * z)).exp() {
                    return z;
                }
            }
        } else {
            let alpha = 0.5 * (a + (a * a + 4.0).sqrt());
            for _ in 0..MAX_REJECTIONS {
                let e: f64 = Exp1.sample(rng);
                let z = a + e / alpha;
                let d = z - alpha;
                if z <= b && rng.random::<f64>() <= (-0.5 * d * d).exp() {
                    return z;
                }
            }
        }
    }
    fallback
}

impl Dist {
    /// Draws one value (or row) from `rng`.
    pub fn sample<R: rand::Rng + ?Sized>(&self, rng: &mut R) -> Draw {
        match *self {
            Dist::Normal { mean, std } => {
                let z: f64 = StandardNormal.sample(rng);
                Draw::Value(mean + std * z)
            }
            Dist::TruncatedNormal {
                mean,
                std,
                low,
                high,
            } => {
                if std == 0.0 {
                    return Draw::Value(mean);
                }
                let z = standard_truncated_normal(rng, (low - mean) / std, (high - mean) / std);
                // Round-off must not leave the interval.
                Draw::Value((mean + std * z).clamp(low, high))
            }
            Dist::Uniform { low, high } => {
                let u: f64 = rng.random();
                Draw::Value((low + (high - low) * u).min(high))
            }
            Dist::LogNormal { mu, sigma } => {
                let z: f64 = StandardNormal.sample(rng);
                Draw::Value((mu + sigma * z).exp())
            }
            Dist::Triangular { low, mode, high } => {
                let u: f64 = rng.random();
                let span = high - low;
                let split = (mode - low) / span;
                let x = if u < split {
                    low + (u * span * (mode - low)).sqrt()
                } else {
                    high - ((1.0 - u) * span * (high - mode)).sqrt()
                };
                Draw::Value(x.clamp(low, high))
            }
            Dist::Samples { ref rows, .. } => {
                let n = rows.len() as u64;
                Draw::Row(rng.random_range(0..n) as usize)
            }
        }
    }

    pub(crate) fn kind(&self) -> &'static str {
        match self {
            Dist::Normal { .. } => "normal",
            Dist::TruncatedNormal { .. } => "truncated_normal",
            Dist::Uniform { .. } => "uniform",
            Dist::LogNormal { .. } => "log_normal",
            Dist::Triangular { .. } => "triangular",
            Dist::Samples { .. } => "samples",
        }
    }
}

/// Where a distribution's errors point: the dispersion's (first) path, or, for a
/// distribution checked on its own, the parameter at fault.
#[derive(Clone, Copy)]
pub(crate) struct At<'a>(pub(crate) Option<&'a str>);

impl At<'_> {
    fn err(self, param: &str, reason: impl Into<String>) -> CoreError {
        dispersion_error(self.0.unwrap_or(param), reason)
    }
    fn finite(self, name: &str, v: f64) -> CoreResult<f64> {
        if v.is_finite() {
            Ok(v)
        } else {
            Err(self.err(name, format!("`{name}` = {v} must be finite")))
        }
    }
    fn spread(self, name: &str, v: f64) -> CoreResult<f64> {
        if v.is_finite() && v >= 0.0 {
            Ok(v)
        } else {
            Err(self.err(name, format!("`{name}` = {v} must be finite and >= 0")))
        }
    }
    /// A left-out mean: 0 for delta, 1 for scale (an unbiased perturbation); absolute has none.
    fn mean(self, kind: &str, mean: Option<f64>, apply: Apply) -> CoreResult<f64> {
        match (mean, apply) {
            (Some(m), _) => self.finite("mean", m),
            (None, Apply::Delta) => Ok(0.0),
            (None, Apply::Scale) => Ok(1.0),
            (None, Apply::Absolute) => Err(self.err(
                "mean",
                format!("{kind} with apply = \"absolute\" needs an explicit `mean`"),
            )),
        }
    }
}

/// Checks a declared distribution's parameters for a dispersion applied as `apply`; errors
/// name `at`. Samples still to be read from a `csv` file are refused (the file's reader puts
/// them in `values`).
pub(crate) fn check_dist(at: At<'_>, doc: DistDoc, apply: Apply) -> CoreResult<Dist> {
    Ok(match doc {
        DistDoc::Normal { mean, std } => Dist::Normal {
            mean: at.mean("normal", mean, apply)?,
            std: at.spread("std", std)?,
        },
        DistDoc::TruncatedNormal {
            mean,
            std,
            low,
            high,
        } => check_truncated(
            at,
            at.mean("truncated_normal", mean, apply)?,
            at.spread("std", std)?,
            low,
            high,
        )?,
        DistDoc::Uniform { low, high } => {
            let (low, high) = (at.finite("low", low)?, at.finite("high", high)?);
            if low >= high {
                return Err(at.err(
                    "high",
                    format!("uniform needs low < high, got low = {low}, high = {high}"),
                ));
            }
            Dist::Uniform { low, high }
        }
        DistDoc::LogNormal { mu, sigma } => Dist::LogNormal {
            mu: at.finite("mu", mu)?,
            sigma: at.spread("sigma", sigma)?,
        },
        DistDoc::Triangular { low, mode, high } => {
            let (low, mode, high) = (
                at.finite("low", low)?,
                at.finite("mode", mode)?,
                at.finite("high", high)?,
            );
            if !(low < high && low <= mode && mode <= high) {
                return Err(at.err(
                    "mode",
                    format!(
                        "triangular needs low <= mode <= high and low < high, got low = {low}, \
                         mode = {mode}, high = {high}"
                    ),
                ));
            }
            Dist::Triangular { low, mode, high }
        }
        DistDoc::Samples {
            values,
            csv,
            column,
            pick,
            group,
        } => {
            let values = match samples_source(at, values, csv.as_deref(), column.as_deref())? {
                Some(values) => values,
                None => {
                    return Err(at.err(
                        "csv",
                        "samples from a `csv` file are read into `values` by the dispersion \
                         file's reader (Dispersions.from_toml): give `values` here",
                    ))
                }
            };
            Dist::Samples {
                rows: check_rows(at, values)?,
                pick,
                group,
            }
        }
    })
}

/// The `values` of a samples entry (None: to be read from its `csv` file); `values` and
/// `csv` are exclusive, `column` goes with `csv`.
pub(crate) fn samples_source(
    at: At<'_>,
    values: Option<Vec<Value>>,
    csv: Option<&str>,
    column: Option<&str>,
) -> CoreResult<Option<Vec<Value>>> {
    match (values, csv) {
        (Some(_), Some(_)) => Err(at.err("csv", "give `values` or `csv`, not both")),
        (None, None) => Err(at.err("values", "samples needs `values` (or a `csv` file)")),
        (Some(_), None) if column.is_some() => Err(at.err(
            "column",
            "`column` names a column of the `csv` file: give `csv`",
        )),
        (None, Some("")) => Err(at.err("csv", "`csv` must be the name of a CSV file")),
        (values, _) => Ok(values),
    }
}

fn check_truncated(
    at: At<'_>,
    mean: f64,
    std: f64,
    low: Option<f64>,
    high: Option<f64>,
) -> CoreResult<Dist> {
    let low = match low {
        Some(v) => at.finite("low", v)?,
        None => f64::NEG_INFINITY,
    };
    let high = match high {
        Some(v) => at.finite("high", v)?,
        None => f64::INFINITY,
    };
    if low >= high {
        return Err(at.err(
            "high",
            format!("truncated_normal needs low < high, got low = {low}, high = {high}"),
        ));
    }
    if std == 0.0 && !(low..=high).contains(&mean) {
        return Err(at.err(
            "mean",
            format!("truncated_normal with std = 0 needs low <= mean <= high, got mean = {mean}"),
        ));
    }
    if std > 0.0 {
        for (name, bound) in [("low", low), ("high", high)] {
            if bound.is_finite() && ((bound - mean) / std).abs() > 1e6 {
                return Err(at.err(
                    name,
                    format!("truncated_normal {name} = {bound} is more than 1e6 std from the mean"),
                ));
            }
        }
    }
    Ok(Dist::TruncatedNormal {
        mean,
        std,
        low,
        high,
    })
}

/// Sample rows: at least one, all of the first one's shape, finite; moved to JSON fixed points.
fn check_rows(at: At<'_>, values: Vec<Value>) -> CoreResult<Rows> {
    if values.is_empty() {
        return Err(at.err("values", "samples needs at least one value"));
    }
    let shape = numeric_shape(&values[0]).ok_or_else(|| {
        at.err(
            "values",
            "samples values must be numbers or (rectangular) arrays of numbers",
        )
    })?;
    for (i, v) in values.iter().enumerate() {
        if numeric_shape(v).as_ref() != Some(&shape) {
            return Err(at.err(
                "values",
                format!("samples value [{i}] does not have the shape of value [0]"),
            ));
        }
        if !all_finite(v) {
            return Err(at.err("values", format!("samples value [{i}] is not finite")));
        }
    }
    Ok(if shape.is_empty() {
        let mut out = Vec::with_capacity(values.len());
        for v in &values {
            out.push(json_fixed_point(v.as_f64().unwrap_or(f64::NAN)));
        }
        Rows::Scalar(out)
    } else {
        let mut values = values;
        values.iter_mut().for_each(to_json_fixed_points);
        Rows::Array(values)
    })
}

impl Dist {
    /// The distribution in the document's form with every parameter as the study uses it
    /// (a left-out mean filled in, infinite bounds left out; samples without their rows).
    pub(crate) fn resolved(&self) -> Value {
        use serde_json::json;
        match self {
            Dist::Normal { mean, std } => json!({"dist": "normal", "mean": mean, "std": std}),
            Dist::TruncatedNormal {
                mean,
                std,
                low,
                high,
            } => {
                let mut v = json!({"dist": "truncated_normal", "mean": mean, "std": std});
                for (k, b) in [("low", low), ("high", high)] {
                    if b.is_finite() {
                        v[k] = json!(b);
                    }
                }
                v
            }
            Dist::Uniform { low, high } => json!({"dist": "uniform", "low": low, "high": high}),
            Dist::LogNormal { mu, sigma } => {
                json!({"dist": "log_normal", "mu": mu, "sigma": sigma})
            }
            Dist::Triangular { low, mode, high } => {
                json!({"dist": "triangular", "low": low, "mode": mode, "high": high})
            }
            Dist::Samples { rows, pick, group } => json!({
                "dist": "samples",
                "rows": rows.len(),
                "pick": match pick { Pick::Index => "index", Pick::Random => "random" },
                "group": group,
            }),
        }
    }
}

#[cfg(test)]
mod tests {
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    use super::*;

    fn moments(dist: Dist, n: usize) -> (f64, f64, f64, f64) {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let xs: Vec<f64> = (0..n)
            .map(|_| match dist.sample(&mut rng) {
                Draw::Value(x) => x,
                Draw::Row(r) => r as f64,
            })
            .collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n as f64 - 1.0);
        let lo = xs.iter().cloned().fold(f64::INFINITY, f64::min);
        let hi = xs.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        (mean, var.sqrt(), lo, hi)
    }

    /// Mean within 5 standard errors, std within 2 %.
    fn assert_moments(got: (f64, f64, f64, f64), mean: f64, std: f64, n: usize) {
        let se = std / (n as f64).sqrt();
        assert!(
            (got.0 - mean).abs() < 5.0 * se,
            "mean {} vs {mean} (se {se})",
            got.0
        );
        assert!((got.1 / std - 1.0).abs() < 0.02, "std {} vs {std}", got.1);
    }

    const N: usize = 100_000;

    #[test]
    fn normal_moments() {
        let m = moments(
            Dist::Normal {
                mean: 2.0,
                std: 0.5,
            },
            N,
        );
        assert_moments(m, 2.0, 0.5, N);
    }

    #[test]
    fn uniform_moments() {
        let m = moments(
            Dist::Uniform {
                low: -1.0,
                high: 3.0,
            },
            N,
        );
        assert_moments(m, 1.0, 4.0 / 12f64.sqrt(), N);
        assert!(m.2 >= -1.0 && m.3 < 3.0);
    }

    #[test]
    fn log_normal_moments() {
        let (mu, s) = (0.1f64, 0.25f64);
        let mean = (mu + 0.5 * s * s).exp();
        let std = ((s * s).exp() - 1.0).sqrt() * mean;
        let m = moments(Dist::LogNormal { mu, sigma: s }, N);
        assert_moments(m, mean, std, N);
        assert!(m.2 > 0.0);
    }

    #[test]
    fn triangular_moments() {
        let (a, c, b) = (1.0f64, 2.0f64, 5.0f64);
        let mean = (a + b + c) / 3.0;
        let std = ((a * a + b * b + c * c - a * b - a * c - b * c) / 18.0).sqrt();
        let m = moments(
            Dist::Triangular {
                low: a,
                mode: c,
                high: b,
            },
            N,
        );
        assert_moments(m, mean, std, N);
        assert!(m.2 >= a && m.3 <= b);
    }

    /// Moments of a standard normal truncated to [a, b] (Johnson, Kotz & Balakrishnan).
    fn truncated_moments(a: f64, b: f64) -> (f64, f64) {
        // Numerical integration on a fine grid (Simpson), good to ~1e-10.
        let (lo, hi) = (a.max(-12.0), b.min(12.0));
        let n = 200_000;
        let h = (hi - lo) / n as f64;
        let (mut z0, mut z1, mut z2) = (0.0, 0.0, 0.0);
        for i in 0..=n {
            let x = lo + h * i as f64;
            let w = if i == 0 || i == n {
                1.0
            } else if i % 2 == 1 {
                4.0
            } else {
                2.0
            };
            let p = (-0.5 * x * x).exp() * w;
            z0 += p;
            z1 += p * x;
            z2 += p * x * x;
        }
        let mean = z1 / z0;
        (mean, (z2 / z0 - mean * mean).sqrt())
    }

    #[test]
    fn truncated_normal_moments_in_every_regime() {
        // (a, b) in std units: wide, narrow around 0, one-sided tail, narrow tail, far tail,
        // mirrored.
        let cases = [
            (-2.0, 2.0),
            (-0.5, 1.0),
            (0.0, f64::INFINITY),
            (1.5, 2.0),
            (3.0, f64::INFINITY),
            (4.0, 9.0),
            (f64::NEG_INFINITY, -2.5),
            (-1.0, f64::INFINITY),
        ];
        let (mean, std) = (10.0, 2.0);
        for (a, b) in cases {
            let (m0, s0) = truncated_moments(a, b);
            let m = moments(
                Dist::TruncatedNormal {
                    mean,
                    std,
                    low: mean + std * a,
                    high: mean + std * b,
                },
                N,
            );
            assert_moments(m, mean + std * m0, std * s0, N);
            assert!(m.2 >= mean + std * a && m.3 <= mean + std * b, "{a} {b}");
        }
    }

    #[test]
    fn samples_random_pick_covers_rows_uniformly() {
        let dist = Dist::Samples {
            rows: Rows::Scalar(vec![0.0; 4]),
            pick: Pick::Random,
            group: None,
        };
        // Row indices 0..3 uniform: mean 1.5, std sqrt(15/12).
        let m = moments(dist, N);
        assert_moments(m, 1.5, (15.0f64 / 12.0).sqrt(), N);
    }
}
