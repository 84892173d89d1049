//! The column names of a row type, and the number formats of its cells.

use serde::de::{self, DeserializeOwned, Visitor};
use serde::Serializer;

/// The column names of the row type `T`: the field names of its derived `Deserialize`, in
/// declaration order. (Read off the `deserialize_struct` call, which is given them; a type
/// that is not a struct has none.)
pub fn column_names<T: DeserializeOwned>() -> &'static [&'static str] {
    let mut probe = FieldProbe(&[]);
    // The probe always refuses to produce a value: it only records what it was asked for.
    let _ = T::deserialize(&mut probe);
    probe.0
}

/// A deserializer that records the field list of the struct asked of it and fails.
struct FieldProbe(&'static [&'static str]);

impl<'de> de::Deserializer<'de> for &mut FieldProbe {
    type Error = de::value::Error;

    fn deserialize_any<V: Visitor<'de>>(self, _: V) -> Result<V::Value, Self::Error> {
        Err(de::Error::custom("not a struct"))
    }

    fn deserialize_struct<V: Visitor<'de>>(
        self,
        _name: &'static str,
        fields: &'static [&'static str],
        _: V,
    ) -> Result<V::Value, Self::Error> {
        self.0 = fields;
        Err(de::Error::custom("field names recorded"))
    }

    serde::forward_to_deserialize_any! {
        bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string bytes byte_buf
        option unit unit_struct newtype_struct seq tuple tuple_struct map enum identifier
        ignored_any
    }
}

/// Serializers of `f64` cells in one fixed format each (`serialize_with`).
macro_rules! float_formats {
    ($($(#[$doc:meta])* $name:ident => $fmt:literal;)*) => {$(
        $(#[$doc])*
        pub(crate) fn $name<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
            s.collect_str(&format_args!($fmt, v))
        }
    )*};
}

float_formats! {
    /// `{:.9e}`: states, commands and errors.
    sci9 => "{:.9e}";
    /// `{:.3e}`: the slack.
    sci3 => "{:.3e}";
    /// `{:.6}`: times (s), ECI positions (m: 13 significant digits in low orbit).
    fixed6 => "{:.6}";
    /// `{:.9}`: ECI velocities (m/s: 13 significant digits in low orbit).
    fixed9 => "{:.9}";
    /// `{:.12}`: quaternion components.
    fixed12 => "{:.12}";
    /// `{:.3}`: neighbour ages (s).
    fixed3 => "{:.3}";
    /// `{:.2}`: wall times (µs).
    fixed2 => "{:.2}";
    /// `{}`: Rust's shortest form that reads back to the same bits.
    exact => "{}";
}

/// Serializers of `Option<f64>` cells: the format of the plain one, an empty cell for `None`.
macro_rules! optional_formats {
    ($($(#[$doc:meta])* $name:ident => $plain:ident;)*) => {$(
        $(#[$doc])*
        pub(crate) fn $name<S: Serializer>(v: &Option<f64>, s: S) -> Result<S::Ok, S::Error> {
            match v {
                Some(x) => $plain(x, s),
                None => s.serialize_none(),
            }
        }
    )*};
}

optional_formats! {
    /// [`exact`], an empty cell for `None`.
    exact_opt => exact;
    /// [`fixed6`], an empty cell for `None`.
    fixed6_opt => fixed6;
    /// [`fixed9`], an empty cell for `None`.
    fixed9_opt => fixed9;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(serde::Deserialize)]
    #[allow(dead_code)]
    struct Row {
        b: f64,
        a: Option<u32>,
        c_m: String,
    }

    #[test]
    fn names_in_declaration_order() {
        assert_eq!(column_names::<Row>(), ["b", "a", "c_m"]);
        assert!(column_names::<f64>().is_empty());
    }
}
