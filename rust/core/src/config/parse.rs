//! Reading a document's JSON text with serde, and errors that say where: the dotted JSON path
//! of the offending element (via serde_path_to_error) and a plain message without serde's
//! positions or type names.

use serde::de::DeserializeOwned;

/// Deserialises JSON text, tracking where an error happens: `Err((path, message))` with the
/// dotted JSON path of the offending element (`stages[1].normal_force.kind`; `None` when the
/// error is about the document as a whole: not JSON, truncated, trailing characters).
pub fn parse_json<T: DeserializeOwned>(text: &str) -> Result<T, (Option<String>, String)> {
    let mut de = serde_json::Deserializer::from_str(text);
    let value = serde_path_to_error::deserialize(&mut de).map_err(|e| {
        let (path, message) = located(e);
        let reason = plain_reason(&message, path.as_deref());
        (path, reason)
    })?;
    // Trailing characters after the document.
    de.end()
        .map_err(|e| (None, plain_reason(&e.to_string(), None)))?;
    Ok(value)
}

/// A serde_json message in the words the Python layer uses for the same problem (one error
/// vocabulary, whichever layer finds it): `must be a number`, `must be a whole number`,
/// `unknown field; expected one of: a, b`, `unknown kind; expected one of: 'a', 'b'`,
/// `required field is missing`; the JSON position is dropped (the path says where).
pub fn plain_reason(message: &str, path: Option<&str>) -> String {
    let message = match message.rfind(" at line ") {
        Some(at) if message[at..].contains(" column ") => &message[..at],
        _ => message,
    };
    if let Some(rest) = message.strip_prefix("invalid type: ") {
        if let Some((got, expected)) = rest.rsplit_once(", expected ") {
            return format!("{}, got {got}", must_be(expected));
        }
    }
    if let Some(rest) = message.strip_prefix("invalid value: ") {
        if let Some((got, expected)) = rest.rsplit_once(", expected ") {
            return format!("{}, got {got}", must_be(expected));
        }
    }
    if let Some(rest) = message.strip_prefix("unknown field ") {
        let expected = rest.split_once(", expected ").map_or("", |(_, e)| e);
        return format!(
            "unknown field; expected one of: {}",
            name_list(expected, false)
        );
    }
    if let Some(rest) = message.strip_prefix("unknown variant ") {
        let expected = rest.split_once(", expected ").map_or("", |(_, e)| e);
        let what = match path {
            Some(p) if p == "kind" || p.ends_with(".kind") => "kind",
            _ => "value",
        };
        return format!(
            "unknown {what}; expected one of: {}",
            name_list(expected, true)
        );
    }
    if message.starts_with("missing field ") {
        return "required field is missing".to_string();
    }
    message.to_string()
}

/// serde's "expected ..." as the Python layer's "must be ...".
fn must_be(expected: &str) -> String {
    let what = match expected {
        "f64" | "f32" => "a number",
        "u64" | "u32" | "usize" | "i64" | "i32" => "a whole number",
        "a string" => "a string",
        "a boolean" => "true or false",
        "a sequence" => "a list",
        e if e.starts_with("struct ")
            || e.starts_with("internally tagged enum")
            || e == "a map" =>
        {
            "a table"
        }
        e => return format!("must be {e}"),
    };
    format!("must be {what}")
}

/// "`a`, `b` or `c`" / "one of `a`, `b`" as "a, b, c" (quoted `'a', 'b'` with `quote`).
fn name_list(expected: &str, quote: bool) -> String {
    let names: Vec<&str> = expected
        .trim_start_matches("one of ")
        .split(['`'])
        .map(str::trim)
        .filter(|n| !n.is_empty() && *n != "," && *n != "or")
        .collect();
    if quote {
        names
            .iter()
            .map(|n| format!("'{n}'"))
            .collect::<Vec<_>>()
            .join(", ")
    } else {
        names.join(", ")
    }
}

/// A serde path as `stages[1].normal_force.kind`, up to its first unknown segment (a key not
/// yet read); `None` if that leaves nothing (an error about the document as a whole).
/// The dotted JSON path of a serde error (None: at the document's top) and serde's message; a
/// missing field is named by its own path, not by the table that lacks it.
pub fn located<E: std::fmt::Display>(e: serde_path_to_error::Error<E>) -> (Option<String>, String) {
    let mut path = json_path(e.path());
    let message = e.into_inner().to_string();
    if let Some(rest) = message.strip_prefix("missing field `") {
        let name = rest.split('`').next().unwrap_or_default();
        path = Some(match path {
            Some(p) => format!("{p}.{name}"),
            None => name.to_string(),
        });
    }
    (path, message)
}

pub fn json_path(path: &serde_path_to_error::Path) -> Option<String> {
    use serde_path_to_error::Segment;
    let mut out = String::new();
    for segment in path {
        match segment {
            Segment::Seq { index } => out.push_str(&format!("[{index}]")),
            Segment::Map { key } | Segment::Enum { variant: key } => {
                if !out.is_empty() {
                    out.push('.');
                }
                out.push_str(key);
            }
            Segment::Unknown => break,
        }
    }
    (!out.is_empty()).then_some(out)
}
