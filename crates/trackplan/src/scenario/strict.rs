//! Strict shapes for the scenario's schema: serde (and so TOML and JSON) accepts a sequence for a
//! struct (`area = [250.0, 250.0, 5.0, 7, "junk"]`, extra items ignored) and more items than a
//! fixed-length array holds. These `deserialize_with` helpers accept a table only as a table and
//! a pair only as exactly two numbers.

use std::fmt;
use std::marker::PhantomData;

use serde::de::{
    self, value::MapAccessDeserializer, Deserializer, IgnoredAny, MapAccess, SeqAccess, Visitor,
};
use serde::Deserialize;

/// A value that must be written as a table (`[name]` or `{ ... }`), never as an array.
struct TableOnly<T>(T);

impl<'de, T: Deserialize<'de>> Deserialize<'de> for TableOnly<T> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V<T>(PhantomData<T>);
        impl<'de, T: Deserialize<'de>> Visitor<'de> for V<T> {
            type Value = T;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a table (`[section]` or `{ key = value, ... }`), not an array")
            }
            fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<T, A::Error> {
                T::deserialize(MapAccessDeserializer::new(map))
            }
        }
        d.deserialize_map(V(PhantomData)).map(TableOnly)
    }
}

/// `deserialize_with` for a struct field written as a table.
pub(super) fn table<'de, D: Deserializer<'de>, T: Deserialize<'de>>(d: D) -> Result<T, D::Error> {
    TableOnly::<T>::deserialize(d).map(|t| t.0)
}

/// `deserialize_with` for an optional table (`null` in JSON is absent).
pub(super) fn opt_table<'de, D: Deserializer<'de>, T: Deserialize<'de>>(
    d: D,
) -> Result<Option<T>, D::Error> {
    Option::<TableOnly<T>>::deserialize(d).map(|o| o.map(|t| t.0))
}

/// `deserialize_with` for an array of tables (`[[name]]` or `[{ ... }, ...]`).
pub(super) fn table_vec<'de, D: Deserializer<'de>, T: Deserialize<'de>>(
    d: D,
) -> Result<Vec<T>, D::Error> {
    Vec::<TableOnly<T>>::deserialize(d).map(|v| v.into_iter().map(|t| t.0).collect())
}

/// `deserialize_with` for an optional array of tables.
pub(super) fn opt_table_vec<'de, D: Deserializer<'de>, T: Deserialize<'de>>(
    d: D,
) -> Result<Option<Vec<T>>, D::Error> {
    Option::<Vec<TableOnly<T>>>::deserialize(d)
        .map(|o| o.map(|v| v.into_iter().map(|t| t.0).collect()))
}

/// Exactly two numbers `[a, b]`.
struct Pair([f64; 2]);

impl<'de> Deserialize<'de> for Pair {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = [f64; 2];
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("an array of exactly two numbers")
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<[f64; 2], A::Error> {
                let a: f64 = seq
                    .next_element()?
                    .ok_or_else(|| de::Error::invalid_length(0, &self))?;
                let b: f64 = seq
                    .next_element()?
                    .ok_or_else(|| de::Error::invalid_length(1, &self))?;
                let mut n = 2;
                while seq.next_element::<IgnoredAny>()?.is_some() {
                    n += 1;
                }
                if n > 2 {
                    return Err(de::Error::invalid_length(n, &self));
                }
                Ok([a, b])
            }
        }
        d.deserialize_seq(V).map(Pair)
    }
}

/// `deserialize_with` for an optional pair of numbers (`null` in JSON is absent).
pub(super) fn opt_pair<'de, D: Deserializer<'de>>(d: D) -> Result<Option<[f64; 2]>, D::Error> {
    Option::<Pair>::deserialize(d).map(|o| o.map(|p| p.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, Deserialize, PartialEq)]
    #[serde(deny_unknown_fields)]
    struct Inner {
        a: f64,
        #[serde(default)]
        b: f64,
    }

    #[derive(Debug, Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Outer {
        #[serde(default, deserialize_with = "opt_table")]
        inner: Option<Inner>,
        #[serde(default, deserialize_with = "opt_pair")]
        p: Option<[f64; 2]>,
        #[serde(default, deserialize_with = "table_vec")]
        list: Vec<Inner>,
    }

    #[test]
    fn tables_only_as_tables() {
        let ok: Outer = toml::from_str("inner = { a = 1.0 }\n[[list]]\na = 2.0\n").unwrap();
        assert_eq!(ok.inner, Some(Inner { a: 1.0, b: 0.0 }));
        assert_eq!(ok.list.len(), 1);
        for text in [
            "inner = [1.0, 2.0]\n",
            "inner = [1.0, 2.0, 7, \"junk\"]\n",
            "list = [[1.0]]\n",
        ] {
            let e = toml::from_str::<Outer>(text).unwrap_err().to_string();
            assert!(e.contains("table"), "{text}: {e}");
        }
        let json: Outer = serde_json::from_str(r#"{"inner": null, "p": null}"#).unwrap();
        assert!(json.inner.is_none() && json.p.is_none());
        assert!(serde_json::from_str::<Outer>(r#"{"inner": [1.0]}"#).is_err());
    }

    #[test]
    fn pairs_have_exactly_two_numbers() {
        let ok: Outer = toml::from_str("p = [1.0, 2.0]\n").unwrap();
        assert_eq!(ok.p, Some([1.0, 2.0]));
        for text in [
            "p = [1.0]\n",
            "p = []\n",
            "p = [1.0, 2.0, 3.0]\n",
            "p = [250.0, 250.0, \"junk\", {a=1}]\n",
            "p = { x = 1.0 }\n",
        ] {
            assert!(toml::from_str::<Outer>(text).is_err(), "{text}");
        }
    }
}
