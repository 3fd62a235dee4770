//! Parameter tables read only from tables: serde reads a struct from a sequence as well as from a
//! map, so `trifocal = [1.0, 2.0]` in a scenario or `"params": [1, 2]` in a `serve` init would
//! silently set the first fields in order (k1 = 1, k2 = 2). Every table field of a parameter
//! struct is read through [`table`], which accepts a map only.

use serde::de::{Deserialize, Deserializer, MapAccess, Visitor};
use std::marker::PhantomData;

/// Deserializes `T` from a map (a TOML table, a JSON object) only; a sequence or a scalar is the
/// error "invalid type: sequence, expected a table of named fields". Use as
/// `#[serde(deserialize_with = "servo::table")]`.
///
/// ```
/// use serde::Deserialize;
///
/// #[derive(Deserialize, Debug)]
/// struct Gains { k1: f64, k2: f64 }
/// #[derive(Deserialize, Debug)]
/// struct File {
///     #[serde(deserialize_with = "servo::table")]
///     gains: Gains,
/// }
/// let ok: File = serde_json::from_str(r#"{"gains": {"k1": 1, "k2": 2}}"#).unwrap();
/// assert_eq!((ok.gains.k1, ok.gains.k2), (1.0, 2.0));
/// let e = serde_json::from_str::<File>(r#"{"gains": [1, 2]}"#).unwrap_err();
/// assert!(e.to_string().starts_with("invalid type: sequence, expected a table of named fields"), "{e}");
/// ```
pub fn table<'de, D, T>(deserializer: D) -> Result<T, D::Error>
where
    D: Deserializer<'de>,
    T: Deserialize<'de>,
{
    struct MapOnly<T>(PhantomData<T>);
    impl<'de, T: Deserialize<'de>> Visitor<'de> for MapOnly<T> {
        type Value = T;
        fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
            f.write_str("a table of named fields")
        }
        fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<T, A::Error> {
            T::deserialize(serde::de::value::MapAccessDeserializer::new(map))
        }
    }
    deserializer.deserialize_map(MapOnly(PhantomData))
}
