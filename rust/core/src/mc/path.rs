//! Dotted paths into the scenario document (`release.mach`, `stages[0].mass_kg`,
//! `stages.descent.ct_scale`, a list item by its `name`): the parser, their resolution in a
//! canonical document (to a JSON pointer and steps, with errors that name what is there) and
//! the slot a resolved path points at. The same grammar as the Python `Scenario.get`.

use serde_json::Value;

#[derive(Clone, Debug, PartialEq)]
pub(crate) enum PathStep {
    Key(String),
    Index(usize),
}

/// `"stages[0].inflation.tau[2]"` -> `[Key(stages), Index(0), Key(inflation), Key(tau), Index(2)]`
/// (the grammar of the Python `chutesim._schema.parse_path`).
fn parse_path(path: &str) -> Result<Vec<PathStep>, String> {
    if path.is_empty() {
        return Err("a path must be a non-empty string".into());
    }
    let mut parsed = Vec::new();
    for seg in path.split('.') {
        let (name, mut rest) = match seg.find('[') {
            Some(i) => (&seg[..i], &seg[i..]),
            None => (seg, ""),
        };
        if name.contains(']') || (name.is_empty() && rest.is_empty()) {
            return Err(format!("malformed path (segment {seg:?})"));
        }
        if !name.is_empty() {
            parsed.push(PathStep::Key(name.to_string()));
        }
        while !rest.is_empty() {
            let close = rest
                .find(']')
                .ok_or_else(|| format!("malformed path (segment {seg:?})"))?;
            let digits = &rest[1..close];
            if !rest.starts_with('[')
                || digits.is_empty()
                || !digits.bytes().all(|c| c.is_ascii_digit())
            {
                return Err(format!("malformed path (segment {seg:?})"));
            }
            let i = digits
                .parse::<usize>()
                .map_err(|_| format!("malformed path (segment {seg:?})"))?;
            parsed.push(PathStep::Index(i));
            rest = &rest[close + 1..];
        }
    }
    Ok(parsed)
}

/// The JSON type of a value, for messages.
pub(crate) fn describe(v: &Value) -> &'static str {
    match v {
        Value::Null => "null",
        Value::Bool(_) => "bool",
        Value::Number(_) => "number",
        Value::String(_) => "string",
        Value::Array(_) => "array",
        Value::Object(_) => "object",
    }
}

/// The dotted path walked so far, one step further.
fn join_walked(walked: &str, step: &PathStep) -> String {
    match step {
        PathStep::Index(i) => format!("{walked}[{i}]"),
        PathStep::Key(k) if walked.is_empty() => k.clone(),
        PathStep::Key(k) => format!("{walked}.{k}"),
    }
}

/// A key as a JSON pointer segment (RFC 6901).
fn escape_pointer(key: &str) -> String {
    key.replace('~', "~0").replace('/', "~1")
}

/// The value at resolved steps (faster than `Value::pointer_mut`, which re-parses the pointer).
pub(crate) fn slot_mut<'a>(root: &'a mut Value, steps: &[PathStep]) -> Option<&'a mut Value> {
    let mut cur = root;
    for step in steps {
        cur = match (cur, step) {
            (Value::Object(map), PathStep::Key(k)) => map.get_mut(k)?,
            (Value::Array(items), PathStep::Index(i)) => items.get_mut(*i)?,
            _ => return None,
        };
    }
    Some(cur)
}

/// Resolves a dotted path in the canonical document: its JSON pointer, its steps (list items
/// named by `name` resolved to indices) and the value there.
pub(crate) fn resolve<'a>(
    root: &'a Value,
    path: &str,
) -> Result<(String, Vec<PathStep>, &'a Value), String> {
    let parsed = parse_path(path)?;
    let mut cur = root;
    let mut steps = Vec::with_capacity(parsed.len());
    let mut pointer = String::new();
    let mut walked = String::new();
    for step in &parsed {
        let where_ = if walked.is_empty() {
            String::new()
        } else {
            format!(" in `{walked}`")
        };
        let next: (&Value, String, PathStep) = match (cur, step) {
            (Value::Object(map), PathStep::Key(k)) => match map.get(k) {
                Some(v) => (v, escape_pointer(k), PathStep::Key(k.clone())),
                None => {
                    let mut keys: Vec<&str> = map.keys().map(|s| s.as_str()).collect();
                    keys.sort_unstable();
                    return Err(format!(
                        "unknown path: no field {k:?}{where_}; fields are {}",
                        keys.join(", ")
                    ));
                }
            },
            (Value::Array(items), PathStep::Key(k)) => {
                match items
                    .iter()
                    .position(|it| it.get("name").and_then(Value::as_str) == Some(k.as_str()))
                {
                    Some(i) => (&items[i], i.to_string(), PathStep::Index(i)),
                    None => {
                        let names: Vec<&str> = items
                            .iter()
                            .filter_map(|it| it.get("name").and_then(Value::as_str))
                            .collect();
                        return Err(format!(
                            "unknown path: no item named {k:?}{where_}; names are {}",
                            if names.is_empty() {
                                "(none)".to_string()
                            } else {
                                names.join(", ")
                            }
                        ));
                    }
                }
            }
            (Value::Array(items), PathStep::Index(i)) => match items.get(*i) {
                Some(v) => (v, i.to_string(), PathStep::Index(*i)),
                None => {
                    return Err(format!(
                        "unknown path: index {i} out of range (length {}){where_}",
                        items.len()
                    ))
                }
            },
            (Value::Null, _) => {
                return Err(format!("`{walked}` is not set (null) in the base scenario"));
            }
            (other, step) => {
                let what = match step {
                    PathStep::Key(k) => format!("field {k:?}"),
                    PathStep::Index(i) => format!("index {i}"),
                };
                return Err(format!(
                    "unknown path: a {} has no {what}{where_}",
                    describe(other)
                ));
            }
        };
        cur = next.0;
        pointer.push('/');
        pointer.push_str(&next.1);
        steps.push(next.2);
        walked = join_walked(&walked, step);
    }
    check_varies(&steps)?;
    Ok((pointer, steps, cur))
}

/// Refuses a path that a batch cannot vary per sample: a stage's `count` fixes its
/// per-canopy output columns (`columns::OutputLayout`), which every row shares.
fn check_varies(steps: &[PathStep]) -> Result<(), String> {
    match steps {
        [PathStep::Key(s), PathStep::Index(_), PathStep::Key(c)]
            if s == "stages" && c == "count" =>
        {
            Err(
                "a cluster's canopy count fixes the study's output columns (one set per \
                 canopy), so it cannot vary between samples: set it in the scenario and run \
                 one study per count"
                    .into(),
            )
        }
        _ => Ok(()),
    }
}
