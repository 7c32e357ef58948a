//! Building a study: the set parsed, every path resolved against the base scenario and every
//! parameter checked, once, up front; errors name the path (or the place in the document).

use std::collections::HashMap;

use serde_json::Value;

use super::super::correlation::check_block;
use super::super::dispersion_error;
use super::super::dist::{check_dist, Apply, At, Dist, Pick, Rows};
use super::super::path::{describe, resolve};
use super::super::values::{canonical_base, numeric_shape};
use super::doc::{parse_set, DispersionDoc, DispersionSetDoc};
use super::{Dispersion, Study, Target, TargetKind};
use crate::error::CoreResult;

/// What the dispersions checked so far have claimed: the document pointers they write and
/// the `samples` groups (index, rows, pick).
#[derive(Default)]
struct Claims {
    pointers: HashMap<String, String>,
    groups: HashMap<String, (usize, usize, Pick)>,
}

impl Study {
    /// Parses the base scenario (JSON of [`ScenarioConfig`](crate::config::ScenarioConfig))
    /// and the dispersion set and checks every path and parameter. The base must parse; it is
    /// not compiled here (a study over an invalid base reports `invalid_input` per sample).
    pub fn new(base_json: &str, dispersions_json: &str) -> CoreResult<Study> {
        let (base, layout) = canonical_base(base_json)?;
        let DispersionSetDoc {
            setup,
            setup_events,
            dispersions: docs,
            correlations,
            weather,
            failures,
        } = parse_set(dispersions_json)?;
        for (key, empty) in [
            ("setup", setup.is_empty()),
            ("setup_events", setup_events.is_empty()),
            ("weather", weather.is_none()),
        ] {
            if !empty {
                return Err(dispersion_error(
                    key,
                    "a study disperses the prepared scenario: the set's setup (and weather \
                     ensemble) is applied first (Dispersions.prepare), not by the study",
                ));
            }
        }
        let mut dispersions: Vec<Dispersion> = Vec::with_capacity(docs.len());
        let mut claims = Claims::default();
        for (k, d) in docs.into_iter().enumerate() {
            let dispersion = build_dispersion(&base, k, d, &dispersions, &mut claims)?;
            dispersions.push(dispersion);
        }
        let mut taken = vec![None; dispersions.len()];
        let mut blocks = Vec::with_capacity(correlations.len());
        for (b, c) in correlations.into_iter().enumerate() {
            let block = check_block(b, c, &dispersions, &mut taken)?;
            for (j, &k) in block.members.iter().enumerate() {
                dispersions[k].corr = Some((b, j));
            }
            blocks.push(block);
        }
        let turbulence = base
            .pointer("/environment/turbulence")
            .is_some_and(Value::is_object);
        let failures = super::failures::build_failures(&base, failures)?;
        let typed = super::typed::typed_base(&base, &dispersions);
        Ok(Study {
            typed,
            failures,
            base,
            dispersions,
            blocks,
            n_groups: claims.groups.len(),
            layout,
            turbulence,
        })
    }
}

/// Dispersion `k` checked against the base and the dispersions before it.
fn build_dispersion(
    base: &Value,
    k: usize,
    d: DispersionDoc,
    before: &[Dispersion],
    claims: &mut Claims,
) -> CoreResult<Dispersion> {
    let (paths, name) = d.target.paths_and_name(&format!("dispersions[{k}]"))?;
    let apply = d.target.apply;
    let field = paths[0].clone();
    let dist = check_dist(At(Some(&field)), d.dist, apply)?;
    let row_shape: Option<Vec<usize>> = match &dist {
        Dist::Samples {
            rows: Rows::Array(v),
            ..
        } => numeric_shape(&v[0]),
        Dist::Samples { .. } => Some(Vec::new()),
        _ => None,
    };
    let mut targets = Vec::with_capacity(paths.len());
    for path in &paths {
        targets.push(target(base, path, apply, row_shape.as_deref(), claims)?);
    }
    if before.iter().any(|o| o.name == name) {
        return Err(dispersion_error(
            &field,
            format!("duplicate column name {name:?}"),
        ));
    }
    let group = group_of(&field, &dist, claims)?;
    Ok(Dispersion {
        name,
        paths,
        apply,
        dist,
        targets,
        group,
        corr: None,
    })
}

/// The value at `path` in the base, checked as a target of `apply` (and of samples rows of
/// `row_shape`), and not claimed by an earlier dispersion.
fn target(
    base: &Value,
    path: &str,
    apply: Apply,
    row_shape: Option<&[usize]>,
    claims: &mut Claims,
) -> CoreResult<Target> {
    let (pointer, steps, value) = resolve(base, path).map_err(|r| dispersion_error(path, r))?;
    let kind = target_kind(path, value)?;
    check_fit(path, &kind, apply, row_shape)?;
    if pointer == "/environment/turbulence/seed" || pointer == "/environment/turbulence/realization"
    {
        return Err(dispersion_error(
            path,
            "set per sample by the study (its seed and the sample index): not dispersible",
        ));
    }
    if let Some(prev) = claims.pointers.insert(pointer, path.to_string()) {
        return Err(dispersion_error(
            path,
            format!("dispersed twice (also by `{prev}`); combine them into one"),
        ));
    }
    Ok(Target {
        path: path.to_string(),
        steps,
        nominal: value.clone(),
        kind,
    })
}

/// What the value at `path` is: a number, a (nested) array of numbers, or unset.
fn target_kind(path: &str, value: &Value) -> CoreResult<TargetKind> {
    Ok(match value {
        Value::Number(n) => TargetKind::Scalar(n.as_f64().unwrap_or(f64::NAN)),
        Value::Null => TargetKind::Unset,
        v @ Value::Array(_) => TargetKind::Array(numeric_shape(v).ok_or_else(|| {
            dispersion_error(
                path,
                "the value there is an array that is not all numbers: not dispersible",
            )
        })?),
        other => {
            return Err(dispersion_error(
                path,
                format!(
                    "the value there is a {}, not a number: not dispersible",
                    describe(other)
                ),
            ))
        }
    })
}

/// Whether a draw applied as `apply` (samples rows of `row_shape`) fits a target of `kind`.
fn check_fit(
    path: &str,
    kind: &TargetKind,
    apply: Apply,
    row_shape: Option<&[usize]>,
) -> CoreResult<()> {
    match (kind, row_shape) {
        (TargetKind::Unset, _) if apply != Apply::Absolute => Err(dispersion_error(
            path,
            format!(
                "the value is unset (null) in the base scenario: only apply = \"absolute\" can \
                 set it, not {:?}",
                apply.name()
            ),
        )),
        (TargetKind::Array(_), None) if apply == Apply::Absolute => Err(dispersion_error(
            path,
            "the value is an array: apply = \"absolute\" needs samples rows of its shape (delta \
             and scale act elementwise)",
        )),
        (TargetKind::Array(shape), Some(rs)) if !rs.is_empty() && rs != shape.as_slice() => {
            Err(dispersion_error(
                path,
                format!("samples rows have shape {rs:?} but the value there has shape {shape:?}"),
            ))
        }
        (TargetKind::Scalar(_), Some(rs)) if !rs.is_empty() => Err(dispersion_error(
            path,
            format!("samples rows have shape {rs:?} but the value there is a number"),
        )),
        _ => Ok(()),
    }
}

/// The index of a grouped `samples` dispersion's group (every member has the same number of
/// rows and pick); None when not grouped.
fn group_of(field: &str, dist: &Dist, claims: &mut Claims) -> CoreResult<Option<usize>> {
    let Dist::Samples {
        rows,
        pick,
        group: Some(g),
    } = dist
    else {
        return Ok(None);
    };
    let next = claims.groups.len();
    let entry = claims
        .groups
        .entry(g.clone())
        .or_insert((next, rows.len(), *pick));
    if entry.1 != rows.len() || entry.2 != *pick {
        return Err(dispersion_error(
            field,
            format!(
                "samples group {g:?}: every member needs the same number of rows and the same pick"
            ),
        ));
    }
    Ok(Some(entry.0))
}
