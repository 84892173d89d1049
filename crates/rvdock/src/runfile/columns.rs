//! The column names of a row type, and the number formats of its cells.

use serde::de::{self, DeserializeOwned, Visitor};
use serde::{ser, Serialize, Serializer};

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

/// Serializers of `f64` cells in one fixed format each (`serialize_with`). A serializer that
/// is not human-readable ([`row_cells`]) gets the number itself.
macro_rules! float_formats {
    ($($(#[$doc:meta])* $name:ident => $fmt:literal;)*) => {$(
        $(#[$doc])*
        pub(crate) fn $name<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
            if s.is_human_readable() {
                s.collect_str(&format_args!($fmt, v))
            } else {
                s.serialize_f64(*v)
            }
        }
    )*};
}

/// `{:.9e}`: states, commands and errors ([`super::sci::sci9`], the same bytes).
pub(crate) fn sci9<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
    if s.is_human_readable() {
        s.serialize_str(super::sci::sci9(*v).as_str())
    } else {
        s.serialize_f64(*v)
    }
}

/// Serializers of `f64` cells in a fixed format each, written by [`super::sci`]'s exact
/// integer formatting where it answers and by the standard formatting otherwise (the same
/// bytes either way).
macro_rules! fast_float_formats {
    ($($(#[$doc:meta])* $name:ident => $fmt:literal, $fast:expr;)*) => {$(
        $(#[$doc])*
        pub(crate) fn $name<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
            if !s.is_human_readable() {
                return s.serialize_f64(*v);
            }
            let fast: fn(f64) -> Option<super::sci::Cell> = $fast;
            match fast(*v) {
                Some(cell) => s.serialize_str(cell.as_str()),
                None => s.collect_str(&format_args!($fmt, v)),
            }
        }
    )*};
}

fast_float_formats! {
    /// `{:.3e}`: the slack.
    sci3 => "{:.3e}", |x| super::sci::sci(x, 3);
    /// `{:.6}`: times (s), ECI positions (m: 13 significant digits in low orbit).
    fixed6 => "{:.6}", |x| super::sci::fixed(x, 6);
    /// `{:.9}`: ECI velocities (m/s: 13 significant digits in low orbit).
    fixed9 => "{:.9}", |x| super::sci::fixed(x, 9);
    /// `{:.12}`: quaternion components.
    fixed12 => "{:.12}", |x| super::sci::fixed(x, 12);
    /// `{:.3}`: neighbour ages (s).
    fixed3 => "{:.3}", |x| super::sci::fixed(x, 3);
    /// `{:.2}`: wall times (µs).
    fixed2 => "{:.2}", |x| super::sci::fixed(x, 2);
}

float_formats! {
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
    /// [`sci9`], an empty cell for `None`.
    sci9_opt => sci9;
}

/// One cell of a row at full precision ([`row_cells`]).
#[derive(Debug, Clone, PartialEq)]
pub enum Cell {
    /// A number (every float column).
    Float(f64),
    /// An integer (ids, counts).
    Int(i64),
    /// A text cell (statuses).
    Text(String),
    /// An empty cell (an optional number that is absent).
    Empty,
}

/// The cells of `row` in column order, as [`column_names`] names them, at full precision (the
/// CSV files round numbers to their column's format). `row` must be a flat struct of numbers,
/// integers, strings and optional numbers, as every row type is.
pub fn row_cells<T: Serialize>(row: &T) -> Result<Vec<(&'static str, Cell)>, String> {
    let mut out = Vec::new();
    row.serialize(CellsOf(&mut out))
        .map_err(|e| e.to_string())?;
    Ok(out)
}

/// The serializer of a row struct into its cells.
struct CellsOf<'a>(&'a mut Vec<(&'static str, Cell)>);
/// The serializer of one cell.
struct CellOf;

type SerError = de::value::Error;

fn not_flat<T>() -> Result<T, SerError> {
    Err(ser::Error::custom(
        "a row holds numbers, integers and text only",
    ))
}

impl<'a> ser::SerializeStruct for CellsOf<'a> {
    type Ok = ();
    type Error = SerError;
    fn serialize_field<V: ?Sized + Serialize>(
        &mut self,
        key: &'static str,
        value: &V,
    ) -> Result<(), SerError> {
        let cell = value.serialize(CellOf)?;
        self.0.push((key, cell));
        Ok(())
    }
    fn end(self) -> Result<(), SerError> {
        Ok(())
    }
}

/// The compound forms a row never has.
macro_rules! no_compound {
    () => {
        type SerializeSeq = ser::Impossible<Self::Ok, SerError>;
        type SerializeTuple = ser::Impossible<Self::Ok, SerError>;
        type SerializeTupleStruct = ser::Impossible<Self::Ok, SerError>;
        type SerializeTupleVariant = ser::Impossible<Self::Ok, SerError>;
        type SerializeMap = ser::Impossible<Self::Ok, SerError>;
        type SerializeStructVariant = ser::Impossible<Self::Ok, SerError>;
        fn serialize_bytes(self, _: &[u8]) -> Result<Self::Ok, SerError> {
            not_flat()
        }
        fn serialize_unit_struct(self, _: &'static str) -> Result<Self::Ok, SerError> {
            not_flat()
        }
        fn serialize_unit_variant(
            self,
            _: &'static str,
            _: u32,
            _: &'static str,
        ) -> Result<Self::Ok, SerError> {
            not_flat()
        }
        fn serialize_newtype_struct<V: ?Sized + Serialize>(
            self,
            _: &'static str,
            _: &V,
        ) -> Result<Self::Ok, SerError> {
            not_flat()
        }
        fn serialize_newtype_variant<V: ?Sized + Serialize>(
            self,
            _: &'static str,
            _: u32,
            _: &'static str,
            _: &V,
        ) -> Result<Self::Ok, SerError> {
            not_flat()
        }
        fn serialize_seq(self, _: Option<usize>) -> Result<Self::SerializeSeq, SerError> {
            not_flat()
        }
        fn serialize_tuple(self, _: usize) -> Result<Self::SerializeTuple, SerError> {
            not_flat()
        }
        fn serialize_tuple_struct(
            self,
            _: &'static str,
            _: usize,
        ) -> Result<Self::SerializeTupleStruct, SerError> {
            not_flat()
        }
        fn serialize_tuple_variant(
            self,
            _: &'static str,
            _: u32,
            _: &'static str,
            _: usize,
        ) -> Result<Self::SerializeTupleVariant, SerError> {
            not_flat()
        }
        fn serialize_map(self, _: Option<usize>) -> Result<Self::SerializeMap, SerError> {
            not_flat()
        }
        fn serialize_struct_variant(
            self,
            _: &'static str,
            _: u32,
            _: &'static str,
            _: usize,
        ) -> Result<Self::SerializeStructVariant, SerError> {
            not_flat()
        }
        fn is_human_readable(&self) -> bool {
            false
        }
    };
}

/// The scalar forms, each as `$cell`.
macro_rules! scalars {
    ($($name:ident: $ty:ty => $cell:expr;)*) => {$(
        fn $name(self, v: $ty) -> Result<Self::Ok, SerError> {
            #[allow(clippy::redundant_closure_call)]
            $cell(v)
        }
    )*};
}

impl<'a> ser::Serializer for CellsOf<'a> {
    type Ok = ();
    type Error = SerError;
    type SerializeStruct = Self;
    no_compound!();
    scalars! {
        serialize_bool: bool => |_| not_flat();
        serialize_i8: i8 => |_| not_flat();
        serialize_i16: i16 => |_| not_flat();
        serialize_i32: i32 => |_| not_flat();
        serialize_i64: i64 => |_| not_flat();
        serialize_u8: u8 => |_| not_flat();
        serialize_u16: u16 => |_| not_flat();
        serialize_u32: u32 => |_| not_flat();
        serialize_u64: u64 => |_| not_flat();
        serialize_f32: f32 => |_| not_flat();
        serialize_f64: f64 => |_| not_flat();
        serialize_char: char => |_| not_flat();
        serialize_str: &str => |_| not_flat();
    }
    fn serialize_none(self) -> Result<(), SerError> {
        not_flat()
    }
    fn serialize_some<V: ?Sized + Serialize>(self, _: &V) -> Result<(), SerError> {
        not_flat()
    }
    fn serialize_unit(self) -> Result<(), SerError> {
        not_flat()
    }
    fn serialize_struct(self, _: &'static str, _: usize) -> Result<Self, SerError> {
        Ok(self)
    }
}

impl ser::Serializer for CellOf {
    type Ok = Cell;
    type Error = SerError;
    type SerializeStruct = ser::Impossible<Cell, SerError>;
    no_compound!();
    scalars! {
        serialize_bool: bool => |_| not_flat();
        serialize_i8: i8 => |v| Ok(Cell::Int(i64::from(v)));
        serialize_i16: i16 => |v| Ok(Cell::Int(i64::from(v)));
        serialize_i32: i32 => |v| Ok(Cell::Int(i64::from(v)));
        serialize_i64: i64 => |v| Ok(Cell::Int(v));
        serialize_u8: u8 => |v| Ok(Cell::Int(i64::from(v)));
        serialize_u16: u16 => |v| Ok(Cell::Int(i64::from(v)));
        serialize_u32: u32 => |v| Ok(Cell::Int(i64::from(v)));
        serialize_u64: u64 => |v| i64::try_from(v).map(Cell::Int).or_else(|_| not_flat());
        serialize_f32: f32 => |v| Ok(Cell::Float(f64::from(v)));
        serialize_f64: f64 => |v| Ok(Cell::Float(v));
        serialize_char: char => |v: char| Ok(Cell::Text(v.to_string()));
        serialize_str: &str => |v: &str| Ok(Cell::Text(v.to_owned()));
    }
    fn serialize_none(self) -> Result<Cell, SerError> {
        Ok(Cell::Empty)
    }
    fn serialize_some<V: ?Sized + Serialize>(self, v: &V) -> Result<Cell, SerError> {
        v.serialize(self)
    }
    fn serialize_unit(self) -> Result<Cell, SerError> {
        Ok(Cell::Empty)
    }
    fn serialize_struct(
        self,
        _: &'static str,
        _: usize,
    ) -> Result<Self::SerializeStruct, SerError> {
        not_flat()
    }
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

    #[derive(serde::Serialize)]
    struct Out {
        #[serde(serialize_with = "sci3")]
        x: f64,
        #[serde(serialize_with = "sci9_opt")]
        y: Option<f64>,
        #[serde(serialize_with = "sci9_opt")]
        z: Option<f64>,
        n: usize,
        s: &'static str,
    }

    /// The cells are the values at full precision, where the CSV cell is rounded.
    #[test]
    fn cells_at_full_precision() {
        let x = std::f64::consts::PI * 1e-7;
        let row = Out {
            x,
            y: Some(-x),
            z: None,
            n: 7,
            s: "solved",
        };
        let cells = row_cells(&row).unwrap();
        assert_eq!(
            cells,
            [
                ("x", Cell::Float(x)),
                ("y", Cell::Float(-x)),
                ("z", Cell::Empty),
                ("n", Cell::Int(7)),
                ("s", Cell::Text("solved".into())),
            ]
        );
        let mut w = csv::WriterBuilder::new()
            .has_headers(false)
            .from_writer(Vec::new());
        w.serialize(&row).unwrap();
        let line = String::from_utf8(w.into_inner().unwrap()).unwrap();
        assert_eq!(line, "3.142e-7,-3.141592654e-7,,7,solved\n");
        assert!(row_cells(&vec![1.0]).is_err());
    }

    #[test]
    fn names_in_declaration_order() {
        assert_eq!(column_names::<Row>(), ["b", "a", "c_m"]);
        assert!(column_names::<f64>().is_empty());
    }
}
