//! The column names of a row type, and the number formats of its cells.

use serde::de::{self, DeserializeOwned, Visitor};
use std::fmt;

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

/// A number cell in one fixed format, and the name of the newtype that carries it.
///
/// A formatted cell reaches a human-readable serializer as the newtype struct
/// `format.token` around the number ([`formatted`]). Every serializer but
/// [`super::record::RecordWriter`] sees through a newtype (the `csv` crate's among them) and
/// gets the text, as `serialize_str`; the record writer knows the token, takes the number
/// out ([`number_of`]) and writes the format's bytes straight into its record, without the
/// `&str` (whose UTF-8 validation cost about a hundred instructions a cell) and without the
/// scan for bytes that need quoting, which a number's text never holds (digits, `-`, `.`,
/// `e`, `inf`, `NaN`).
#[derive(Debug)]
pub(crate) struct NumberFormat {
    /// The newtype's name.
    token: &'static str,
    /// [`super::sci`]'s exact integer formatting, `None` where it does not answer.
    fast: fn(f64) -> Option<super::sci::Cell>,
    /// The standard formatting.
    slow: fn(f64, &mut fmt::Formatter<'_>) -> fmt::Result,
}

impl NumberFormat {
    /// The format whose newtype is named `token`.
    pub(crate) fn of_token(token: &str) -> Option<&'static NumberFormat> {
        FORMATS.iter().copied().find(|f| f.token == token)
    }

    /// `x` in this format, appended to `out`.
    pub(crate) fn write(&self, x: f64, out: &mut Vec<u8>) {
        match (self.fast)(x) {
            Some(cell) => out.extend_from_slice(cell.as_bytes()),
            None => {
                use std::io::Write as _;
                // Writing into a `Vec` does not fail.
                let _ = write!(out, "{}", Text(self, x));
            }
        }
    }
}

/// `x` as `format` writes it.
struct Text<'a>(&'a NumberFormat, f64);

impl fmt::Display for Text<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        (self.0.slow)(self.1, f)
    }
}

/// The newtype's content: the number, which a human-readable serializer gets as its text.
struct Formatted(&'static NumberFormat, f64);

impl Serialize for Formatted {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let Formatted(format, x) = *self;
        if !s.is_human_readable() {
            return s.serialize_f64(x);
        }
        match (format.fast)(x) {
            Some(cell) => s.serialize_str(cell.as_str()),
            None => s.collect_str(&Text(format, x)),
        }
    }
}

/// `x` in `format` for a human-readable serializer ([`NumberFormat`]), the number itself for
/// one that is not ([`row_cells`]).
fn formatted<S: Serializer>(
    format: &'static NumberFormat,
    x: f64,
    s: S,
) -> Result<S::Ok, S::Error> {
    if s.is_human_readable() {
        s.serialize_newtype_struct(format.token, &Formatted(format, x))
    } else {
        s.serialize_f64(x)
    }
}

/// The number inside a [`formatted`] newtype (`None` for anything else).
pub(crate) fn number_of<T: ?Sized + Serialize>(value: &T) -> Option<f64> {
    value.serialize(NumberOf).ok()
}

/// Serializers of `f64` cells in a fixed format each, written by [`super::sci`]'s exact
/// integer formatting where it answers and by the standard formatting otherwise (the same
/// bytes either way).
macro_rules! fixed_formats {
    ($($(#[$doc:meta])* $name:ident, $format:ident => $fmt:literal, $fast:expr;)*) => {
        $(
            #[doc = concat!("The format of [`", stringify!($name), "`].")]
            static $format: NumberFormat = NumberFormat {
                token: concat!("$rvdock::runfile::", stringify!($name)),
                fast: $fast,
                slow: |x, f| write!(f, $fmt, x),
            };
            $(#[$doc])*
            pub(crate) fn $name<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
                formatted(&$format, *v, s)
            }
        )*
        /// Every fixed format, the most used first.
        static FORMATS: &[&NumberFormat] = &[$(&$format),*];
    };
}

fixed_formats! {
    /// `{:.9e}`: states, commands and errors ([`super::sci::sci9`], the same bytes).
    sci9, SCI9 => "{:.9e}", |x| Some(super::sci::sci9(x));
    /// `{:.6}`: times (s), ECI positions (m: 13 significant digits in low orbit).
    fixed6, FIXED6 => "{:.6}", |x| super::sci::fixed(x, 6);
    /// `{:.3e}`: the slack.
    sci3, SCI3 => "{:.3e}", |x| super::sci::sci(x, 3);
    /// `{:.9}`: ECI velocities (m/s: 13 significant digits in low orbit).
    fixed9, FIXED9 => "{:.9}", |x| super::sci::fixed(x, 9);
    /// `{:.12}`: quaternion components.
    fixed12, FIXED12 => "{:.12}", |x| super::sci::fixed(x, 12);
    /// `{:.3}`: neighbour ages (s).
    fixed3, FIXED3 => "{:.3}", |x| super::sci::fixed(x, 3);
    /// `{:.2}`: wall times (µs).
    fixed2, FIXED2 => "{:.2}", |x| super::sci::fixed(x, 2);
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

/// The serializer that takes the number out of a [`formatted`] newtype's content.
struct NumberOf;

impl ser::Serializer for NumberOf {
    type Ok = f64;
    type Error = SerError;
    type SerializeStruct = ser::Impossible<f64, SerError>;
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
        serialize_f64: f64 => Ok;
        serialize_char: char => |_| not_flat();
        serialize_str: &str => |_| not_flat();
    }
    fn serialize_none(self) -> Result<f64, SerError> {
        not_flat()
    }
    fn serialize_some<V: ?Sized + Serialize>(self, _: &V) -> Result<f64, SerError> {
        not_flat()
    }
    fn serialize_unit(self) -> Result<f64, SerError> {
        not_flat()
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

    /// Each format's newtype is known by its name and holds the number, which the record
    /// writer formats itself; a serializer that sees through the newtype gets the text.
    #[test]
    fn formatted_cells_carry_their_number_and_read_as_text() {
        let x = -1.234_567_890_123e-3;
        for &format in FORMATS {
            let found = NumberFormat::of_token(format.token).unwrap();
            assert!(std::ptr::eq(found, format), "{}", format.token);
            assert_eq!(number_of(&Formatted(format, x)), Some(x));
            let mut bytes = Vec::new();
            format.write(x, &mut bytes);
            let text = Text(format, x).to_string();
            assert_eq!(String::from_utf8(bytes).unwrap(), text);
            let json = serde_json::to_string(&Formatted(format, x)).unwrap();
            assert_eq!(json, format!("\"{text}\""));
        }
        assert_eq!(number_of(&1.0f32), None);
        assert_eq!(number_of("1.0"), None);
        assert!(NumberFormat::of_token("$rvdock::runfile::sci4").is_none());
        let row = Out {
            x,
            y: None,
            z: Some(1e300),
            n: 1,
            s: "a,b",
        };
        assert_eq!(
            serde_json::to_string(&row).unwrap(),
            r#"{"x":"-1.235e-3","y":null,"z":"1.000000000e300","n":1,"s":"a,b"}"#
        );
    }

    #[test]
    fn names_in_declaration_order() {
        assert_eq!(column_names::<Row>(), ["b", "a", "c_m"]);
        assert!(column_names::<f64>().is_empty());
    }
}
