//! Writing a value at a resolved path straight into a typed [`ScenarioConfig`], the typed
//! twin of writing it into the scenario document and deserialising the whole document again.
//!
//! [`Patch::patch`] walks the resolved steps (`Key` to a field, or to a field of a tagged
//! enum's current variant; `Index` to a list item) and deserialises the new value's JSON
//! into the field it ends on (`T::deserialize(&value)`). serde's derived deserialisers read
//! every field from its own part of the document, so the field gets the bits a whole-document
//! parse would give it. A step the scenario does not have (a missing item, an enum in another
//! variant, an unset option walked into) or a value the field's type refuses is `Err(Miss)`:
//! the caller then builds the sample from the document, which reports the error in its words.
//!
//! The scenario's structs and enums implement it by `#[derive(Patch)]` (crate
//! `chutesim-derive`) on their own declarations in `crate::config`, so a field added to the
//! scenario is a path here without being listed a second time. This module holds the trait,
//! the leaf types written whole, and the containers (`Option`, `Vec`).

use serde::de::DeserializeOwned;
use serde_json::Value;

use super::path::PathStep;
#[cfg(doc)]
use crate::config::ScenarioConfig;

/// The path is not one this scenario has, or the value does not fit the field's type.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Miss;

pub(crate) type Patched = Result<(), Miss>;

/// A part of the scenario a value can be written into at a resolved path.
pub(crate) trait Patch {
    /// Writes `value` at `steps` below `self` (`steps` empty: `self` itself).
    fn patch(&mut self, steps: &[PathStep], value: &Value) -> Patched;
}

/// `*slot` = `value` deserialised as its type.
pub(crate) fn leaf<T: DeserializeOwned>(slot: &mut T, value: &Value) -> Patched {
    *slot = T::deserialize(value).map_err(|_| Miss)?;
    Ok(())
}

/// Types written whole: numbers, flags and names (the enums without fields derive theirs).
macro_rules! patch_leaf {
    ($($ty:ty),* $(,)?) => {$(
        impl Patch for $ty {
            fn patch(&mut self, steps: &[PathStep], value: &Value) -> Patched {
                if steps.is_empty() {
                    leaf(self, value)
                } else {
                    Err(Miss)
                }
            }
        }
    )*};
}

patch_leaf!(f64, u64, usize, bool, String);

impl<T: Patch + DeserializeOwned> Patch for Option<T> {
    /// An option is transparent in the document: its steps are its value's.
    fn patch(&mut self, steps: &[PathStep], value: &Value) -> Patched {
        match (steps.is_empty(), self) {
            (true, slot) => leaf(slot, value),
            (false, Some(inner)) => inner.patch(steps, value),
            (false, None) => Err(Miss),
        }
    }
}

impl<T: Patch + DeserializeOwned> Patch for Vec<T> {
    fn patch(&mut self, steps: &[PathStep], value: &Value) -> Patched {
        match steps.split_first() {
            None => leaf(self, value),
            Some((PathStep::Index(i), rest)) => self.get_mut(*i).ok_or(Miss)?.patch(rest, value),
            Some((PathStep::Key(_), _)) => Err(Miss),
        }
    }
}

#[cfg(test)]
mod tests {
    //! The derive's rules on types made for them (the scenario's own types are checked against
    //! the document route in `mc::study::typed_tests`).
    use super::{Miss, Patch, PathStep};
    use chutesim_derive::Patch;
    use serde::{Deserialize, Deserializer};
    use serde_json::json;

    fn doubled<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        Ok(2.0 * f64::deserialize(d)?)
    }

    #[derive(Debug, Deserialize, PartialEq, Patch)]
    struct Part {
        plain_m: f64,
        #[serde(rename = "renamed_m")]
        inner_name: f64,
        #[serde(deserialize_with = "doubled")]
        custom: f64,
        shape: Shape,
        kind: Kind,
        items: Vec<f64>,
    }

    #[derive(Debug, Deserialize, PartialEq, Patch)]
    #[serde(tag = "kind", rename_all = "snake_case")]
    enum Shape {
        Round { radius_m: f64 },
        Flat {},
    }

    #[derive(Debug, Deserialize, PartialEq, Patch)]
    #[serde(rename_all = "snake_case")]
    enum Kind {
        One,
        Two,
    }

    fn steps(keys: &[&str]) -> Vec<PathStep> {
        keys.iter()
            .map(|k| match k.parse::<usize>() {
                Ok(i) => PathStep::Index(i),
                Err(_) => PathStep::Key(k.to_string()),
            })
            .collect()
    }

    fn part() -> Part {
        Part {
            plain_m: 1.0,
            inner_name: 2.0,
            custom: 3.0,
            shape: Shape::Round { radius_m: 4.0 },
            kind: Kind::One,
            items: vec![5.0, 6.0],
        }
    }

    #[test]
    fn fields_are_written_under_their_document_names() {
        let mut p = part();
        p.patch(&steps(&["plain_m"]), &json!(10.0)).unwrap();
        p.patch(&steps(&["renamed_m"]), &json!(20.0)).unwrap();
        p.patch(&steps(&["shape", "radius_m"]), &json!(40.0))
            .unwrap();
        p.patch(&steps(&["kind"]), &json!("two")).unwrap();
        p.patch(&steps(&["items", "1"]), &json!(60.0)).unwrap();
        let want = Part {
            plain_m: 10.0,
            inner_name: 20.0,
            shape: Shape::Round { radius_m: 40.0 },
            kind: Kind::Two,
            items: vec![5.0, 60.0],
            ..part()
        };
        assert_eq!(p, want);
    }

    #[test]
    fn what_the_document_route_must_handle_is_a_miss_and_changes_nothing() {
        let cases: [(&[&str], serde_json::Value); 8] = [
            (&["inner_name"], json!(1.0)), // the Rust name, not the document's
            (&["custom"], json!(1.0)),     // read by deserialize_with: not written whole
            (&["shape", "kind"], json!("flat")), // the tag
            (&["shape", "width_m"], json!(1.0)), // no such field in the current variant
            (&["kind", "x"], json!(1.0)),  // into a leaf
            (&["items", "2"], json!(1.0)), // past the list's end
            (&["plain_m"], json!("text")), // a value the field refuses
            (&[], json!({})),              // the struct whole
        ];
        for (path, value) in cases {
            let mut p = part();
            assert_eq!(p.patch(&steps(path), &value), Err(Miss), "{path:?}");
            assert_eq!(p, part(), "{path:?}");
        }
        let mut flat = Shape::Flat {};
        assert_eq!(flat.patch(&steps(&["radius_m"]), &json!(1.0)), Err(Miss));
    }
}
