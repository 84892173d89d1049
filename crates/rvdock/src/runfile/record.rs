//! One CSV record from a flat row, written straight into a byte buffer: the bytes of the `csv`
//! crate's writer as the run files configure it (`,` between fields, `\n` after each record,
//! a field quoted only when it must be), without its per-field machinery.
//!
//! Through `csv::Writer::serialize` every cell of a row passes the serde glue, the writer's
//! output buffer and `csv_core`'s field state machine; a `trajectory.csv` cell cost about 300
//! instructions there besides its number's formatting, and the file about 15 % of a paper run.
//! [`RecordWriter`] appends the cell to a `Vec<u8>` with one scan for the bytes that need
//! quoting. It writes what `csv` writes, byte for byte, for every value a flat row holds:
//!
//! - numbers as `csv` formats them (`ryu` for floats, so `NaN`, `inf`, `-inf`; decimal
//!   integers), `true`/`false`, an empty cell for `None` and `()`, the variant name of a unit
//!   variant;
//! - text (and `collect_str`, formatted into a reused buffer, not a new `String`) as is, or in
//!   `"` with each `"` doubled when it holds `,`, `"`, `\r` or `\n`;
//! - a record whose only cell is empty as `""`, so that it is not read as a blank line;
//! - a number in one of the run files' formats ([`super::columns::NumberFormat`]), which
//!   reaches the writer as a newtype named after its format: the format's bytes, written
//!   straight into the record (the `csv` crate sees through the newtype to the same text).
//!
//! Anything else (a sequence, a map, a nested struct, a newtype variant) is refused, and
//! [`super::csv_text`] then writes the whole table with `csv` itself. The property test below
//! holds both to the same bytes.

use std::fmt::{self, Display, Write as _};

use serde::ser::{self, Impossible, Serialize, SerializeStruct};

use super::columns::{number_of, NumberFormat};

/// A value [`RecordWriter`] does not write (the table is then written by `csv`).
#[derive(Debug)]
pub(crate) struct Unsupported;

impl Display for Unsupported {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("not a flat record")
    }
}

impl std::error::Error for Unsupported {}

impl ser::Error for Unsupported {
    fn custom<T: Display>(_msg: T) -> Self {
        Unsupported
    }
}

/// The bytes that force a cell into quotes (`csv_core` with `,`, `"` and the `\n` terminator,
/// which also quotes `\r`).
fn needs_quotes(cell: &[u8]) -> bool {
    // A fold without an early exit, which the compiler turns into vector compares: a cell is
    // a few bytes and nearly never quoted.
    cell.iter()
        .fold(false, |q, &b| q | matches!(b, b',' | b'"' | b'\n' | b'\r'))
}

/// The decimal digits of `v` (as `Display` writes them) into the end of `buf`; the first
/// written index.
fn digits(mut v: u128, buf: &mut [u8; 40]) -> usize {
    let mut i = buf.len();
    loop {
        i -= 1;
        buf[i] = b'0' + (v % 10) as u8;
        v /= 10;
        if v == 0 {
            return i;
        }
    }
}

/// Appends records to `out`.
pub(crate) struct RecordWriter<'a> {
    out: &'a mut Vec<u8>,
    /// Where the current record starts in `out`.
    start: usize,
    /// Cells written into the current record.
    cells: usize,
    /// Inside the row's struct (a struct within it is refused).
    in_row: bool,
    /// Text formatted by `collect_str` before it is written as a cell.
    scratch: String,
}

impl<'a> RecordWriter<'a> {
    /// A writer appending to `out`.
    pub(crate) fn new(out: &'a mut Vec<u8>) -> Self {
        let start = out.len();
        Self {
            out,
            start,
            cells: 0,
            in_row: false,
            scratch: String::new(),
        }
    }

    /// Starts the next cell of the record.
    fn next_cell(&mut self) {
        if self.cells > 0 {
            self.out.push(b',');
        }
        self.cells += 1;
    }

    /// The next cell of the record.
    pub(crate) fn cell(&mut self, bytes: &[u8]) {
        self.next_cell();
        if needs_quotes(bytes) {
            self.out.push(b'"');
            for &b in bytes {
                if b == b'"' {
                    self.out.push(b'"');
                }
                self.out.push(b);
            }
            self.out.push(b'"');
        } else {
            self.out.extend_from_slice(bytes);
        }
    }

    /// An integer cell, as `Display` (and `csv`'s `itoa`) writes it.
    fn integer(&mut self, negative: bool, magnitude: u128) {
        let mut buf = [0u8; 40];
        let mut i = digits(magnitude, &mut buf);
        if negative {
            i -= 1;
            buf[i] = b'-';
        }
        self.cell(&buf[i..]);
    }

    /// Drop the current record's cells (after a row that could not be written).
    pub(crate) fn abandon_record(&mut self) {
        self.out.truncate(self.start);
        self.cells = 0;
        self.in_row = false;
    }

    /// The buffer up to the record being written: the complete records.
    pub(crate) fn bytes(&self) -> &[u8] {
        &self.out[..self.start]
    }

    /// Drop the complete records from the buffer (after they went out).
    pub(crate) fn clear(&mut self) {
        self.out.drain(..self.start);
        self.start = 0;
    }

    /// End the record.
    pub(crate) fn end_record(&mut self) {
        if self.out.len() == self.start {
            self.out.extend_from_slice(b"\"\"");
        }
        self.out.push(b'\n');
        self.start = self.out.len();
        self.cells = 0;
    }

    /// `row` as one record: its fields in order, then the terminator.
    pub(crate) fn row<T: Serialize + ?Sized>(&mut self, row: &T) -> Result<(), Unsupported> {
        let written = row.serialize(&mut *self);
        self.in_row = false;
        written?;
        self.end_record();
        Ok(())
    }
}

impl<'w> ser::Serializer for &mut RecordWriter<'w> {
    type Ok = ();
    type Error = Unsupported;
    type SerializeSeq = Impossible<(), Unsupported>;
    type SerializeTuple = Impossible<(), Unsupported>;
    type SerializeTupleStruct = Impossible<(), Unsupported>;
    type SerializeTupleVariant = Impossible<(), Unsupported>;
    type SerializeMap = Impossible<(), Unsupported>;
    type SerializeStruct = Self;
    type SerializeStructVariant = Impossible<(), Unsupported>;

    fn serialize_bool(self, v: bool) -> Result<(), Unsupported> {
        self.cell(if v { b"true" } else { b"false" });
        Ok(())
    }
    fn serialize_i8(self, v: i8) -> Result<(), Unsupported> {
        self.serialize_i64(v.into())
    }
    fn serialize_i16(self, v: i16) -> Result<(), Unsupported> {
        self.serialize_i64(v.into())
    }
    fn serialize_i32(self, v: i32) -> Result<(), Unsupported> {
        self.serialize_i64(v.into())
    }
    fn serialize_i64(self, v: i64) -> Result<(), Unsupported> {
        self.serialize_i128(v.into())
    }
    fn serialize_i128(self, v: i128) -> Result<(), Unsupported> {
        self.integer(v < 0, v.unsigned_abs());
        Ok(())
    }
    fn serialize_u8(self, v: u8) -> Result<(), Unsupported> {
        self.serialize_u64(v.into())
    }
    fn serialize_u16(self, v: u16) -> Result<(), Unsupported> {
        self.serialize_u64(v.into())
    }
    fn serialize_u32(self, v: u32) -> Result<(), Unsupported> {
        self.serialize_u64(v.into())
    }
    fn serialize_u64(self, v: u64) -> Result<(), Unsupported> {
        self.serialize_u128(v.into())
    }
    fn serialize_u128(self, v: u128) -> Result<(), Unsupported> {
        self.integer(false, v);
        Ok(())
    }
    fn serialize_f32(self, v: f32) -> Result<(), Unsupported> {
        self.cell(ryu::Buffer::new().format(v).as_bytes());
        Ok(())
    }
    fn serialize_f64(self, v: f64) -> Result<(), Unsupported> {
        self.cell(ryu::Buffer::new().format(v).as_bytes());
        Ok(())
    }
    fn serialize_char(self, v: char) -> Result<(), Unsupported> {
        self.cell(v.encode_utf8(&mut [0; 4]).as_bytes());
        Ok(())
    }
    fn serialize_str(self, v: &str) -> Result<(), Unsupported> {
        self.cell(v.as_bytes());
        Ok(())
    }
    fn serialize_bytes(self, v: &[u8]) -> Result<(), Unsupported> {
        self.cell(v);
        Ok(())
    }
    fn serialize_none(self) -> Result<(), Unsupported> {
        self.cell(b"");
        Ok(())
    }
    fn serialize_some<T: ?Sized + Serialize>(self, value: &T) -> Result<(), Unsupported> {
        value.serialize(self)
    }
    fn serialize_unit(self) -> Result<(), Unsupported> {
        self.serialize_none()
    }
    fn serialize_unit_struct(self, name: &'static str) -> Result<(), Unsupported> {
        self.serialize_str(name)
    }
    fn serialize_unit_variant(
        self,
        _name: &'static str,
        _index: u32,
        variant: &'static str,
    ) -> Result<(), Unsupported> {
        self.serialize_str(variant)
    }
    fn serialize_newtype_struct<T: ?Sized + Serialize>(
        self,
        name: &'static str,
        value: &T,
    ) -> Result<(), Unsupported> {
        // A number in one of the run files' formats: its bytes, which never need quotes.
        if let (Some(format), Some(x)) = (NumberFormat::of_token(name), number_of(value)) {
            self.next_cell();
            format.write(x, self.out);
            return Ok(());
        }
        value.serialize(self)
    }
    fn serialize_newtype_variant<T: ?Sized + Serialize>(
        self,
        _name: &'static str,
        _index: u32,
        _variant: &'static str,
        _value: &T,
    ) -> Result<(), Unsupported> {
        Err(Unsupported)
    }
    fn serialize_seq(self, _len: Option<usize>) -> Result<Self::SerializeSeq, Unsupported> {
        Err(Unsupported)
    }
    fn serialize_tuple(self, _len: usize) -> Result<Self::SerializeTuple, Unsupported> {
        Err(Unsupported)
    }
    fn serialize_tuple_struct(
        self,
        _name: &'static str,
        _len: usize,
    ) -> Result<Self::SerializeTupleStruct, Unsupported> {
        Err(Unsupported)
    }
    fn serialize_tuple_variant(
        self,
        _name: &'static str,
        _index: u32,
        _variant: &'static str,
        _len: usize,
    ) -> Result<Self::SerializeTupleVariant, Unsupported> {
        Err(Unsupported)
    }
    fn serialize_map(self, _len: Option<usize>) -> Result<Self::SerializeMap, Unsupported> {
        Err(Unsupported)
    }
    fn serialize_struct(
        self,
        _name: &'static str,
        _len: usize,
    ) -> Result<Self::SerializeStruct, Unsupported> {
        // Only the row itself: a struct inside a cell is not a flat record.
        if self.in_row {
            return Err(Unsupported);
        }
        self.in_row = true;
        Ok(self)
    }
    fn serialize_struct_variant(
        self,
        _name: &'static str,
        _index: u32,
        _variant: &'static str,
        _len: usize,
    ) -> Result<Self::SerializeStructVariant, Unsupported> {
        Err(Unsupported)
    }
    fn collect_str<T: ?Sized + Display>(self, value: &T) -> Result<(), Unsupported> {
        let mut text = std::mem::take(&mut self.scratch);
        text.clear();
        let written = write!(text, "{value}");
        self.cell(text.as_bytes());
        self.scratch = text;
        written.map_err(|_| Unsupported)
    }
}

impl<'w> SerializeStruct for &mut RecordWriter<'w> {
    type Ok = ();
    type Error = Unsupported;

    fn serialize_field<T: ?Sized + Serialize>(
        &mut self,
        _key: &'static str,
        value: &T,
    ) -> Result<(), Unsupported> {
        let before = self.cells;
        value.serialize(&mut **self)?;
        // Every field is exactly one cell (a nested struct was refused above).
        if self.cells == before + 1 {
            Ok(())
        } else {
            Err(Unsupported)
        }
    }

    fn end(self) -> Result<(), Unsupported> {
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use serde::Serialize;

    /// Every kind of cell a run file's row holds, with the formats of `columns`.
    #[derive(Debug, Clone, Serialize)]
    struct Mixed {
        #[serde(serialize_with = "crate::runfile::columns::sci9")]
        a: f64,
        #[serde(serialize_with = "crate::runfile::columns::fixed6")]
        b: f64,
        #[serde(serialize_with = "crate::runfile::columns::sci9_opt")]
        c: Option<f64>,
        d: f64,
        e: Option<u32>,
        f: i64,
        g: String,
        h: bool,
        i: Kind,
        j: char,
        #[serde(serialize_with = "crate::runfile::columns::sci3")]
        k: f64,
        #[serde(serialize_with = "crate::runfile::columns::fixed9")]
        l: f64,
        #[serde(serialize_with = "crate::runfile::columns::fixed12")]
        m: f64,
        #[serde(serialize_with = "crate::runfile::columns::fixed3")]
        n: f64,
        #[serde(serialize_with = "crate::runfile::columns::fixed2")]
        o: f64,
    }

    #[derive(Debug, Clone, Copy, Serialize)]
    #[serde(rename_all = "snake_case")]
    enum Kind {
        Solved,
        FallbackZero,
    }

    /// The `csv` crate's writer as the run files configure it.
    fn csv_crate<T: Serialize>(rows: &[T]) -> Vec<u8> {
        let mut w = super::super::writer(Vec::new());
        for r in rows {
            w.serialize(r).unwrap();
        }
        w.into_inner().unwrap()
    }

    fn ours<T: Serialize>(rows: &[T]) -> Result<Vec<u8>, Unsupported> {
        let mut out = Vec::new();
        let mut w = RecordWriter::new(&mut out);
        for r in rows {
            w.row(r)?;
        }
        Ok(out)
    }

    fn any_f64() -> impl Strategy<Value = f64> {
        prop_oneof![
            any::<f64>(),
            -1e6..1e6f64,
            Just(0.0),
            Just(-0.0),
            Just(f64::NAN),
            Just(f64::INFINITY),
            Just(f64::NEG_INFINITY),
        ]
    }

    fn mixed() -> impl Strategy<Value = Mixed> {
        (
            (
                any_f64(),
                any_f64(),
                proptest::option::of(any_f64()),
                any_f64(),
            ),
            (proptest::option::of(any::<u32>()), any::<i64>()),
            // Text with the bytes that force quotes, and non-ASCII.
            "[a-z ,\"\r\n_é−]{0,12}",
            (any::<bool>(), any::<bool>(), any::<char>()),
            (any_f64(), any_f64(), any_f64(), any_f64(), any_f64()),
        )
            .prop_map(
                |((a, b, c, d), (e, f), g, (h, kind, j), (k, l, m, n, o))| Mixed {
                    a,
                    b,
                    c,
                    d,
                    e,
                    f,
                    g,
                    h,
                    i: if kind {
                        Kind::Solved
                    } else {
                        Kind::FallbackZero
                    },
                    j,
                    k,
                    l,
                    m,
                    n,
                    o,
                },
            )
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(2000))]

        /// The records are the `csv` crate's, byte for byte.
        #[test]
        fn records_are_the_csv_crates(rows in proptest::collection::vec(mixed(), 0..4)) {
            prop_assert_eq!(ours(&rows).unwrap(), csv_crate(&rows));
        }

        /// A record of one text cell, empty or not, is the `csv` crate's too.
        #[test]
        fn single_cells_are_the_csv_crates(s in "[a-z,\"\n]{0,3}") {
            #[derive(Serialize)]
            struct One {
                s: String,
            }
            let rows = [One { s: s.clone() }, One { s }];
            prop_assert_eq!(ours(&rows).unwrap(), csv_crate(&rows));
        }
    }

    /// `write_csv` writes the `csv` crate's bytes in chunks, and hands the rows to `csv` from
    /// the first one that `RecordWriter` refuses (here a newtype variant late in the table,
    /// after several chunks went out).
    #[test]
    fn write_csv_is_the_csv_crates_across_chunks_and_refused_rows() {
        #[derive(Debug, Clone, Serialize)]
        enum Tag {
            Plain,
            Wrapped(u32),
        }
        #[derive(Debug, Clone, Serialize)]
        struct Row {
            a: f64,
            t: Tag,
        }
        for refused_at in [None, Some(0), Some(7000)] {
            let rows: Vec<Row> = (0..8000)
                .map(|i| Row {
                    a: i as f64 / 7.0,
                    t: if Some(i) == refused_at || i == 7500 {
                        Tag::Wrapped(i)
                    } else {
                        Tag::Plain
                    },
                })
                .filter(|r| refused_at.is_some() || matches!(r.t, Tag::Plain))
                .collect();
            let mut got = Vec::new();
            crate::runfile::write_csv(&mut got, &["a", "t"], rows.iter()).unwrap();
            let mut want = b"a,t\n".to_vec();
            want.extend(csv_crate(&rows));
            assert!(got.len() > 2 * super::super::CSV_CHUNK_BYTES);
            assert!(got == want, "refused at {refused_at:?}");
        }
    }

    /// A cell that is not one value is refused, not written half.
    #[test]
    fn nested_values_are_refused() {
        #[derive(Serialize)]
        struct Inner {
            x: f64,
        }
        #[derive(Serialize)]
        struct Nested {
            a: f64,
            inner: Inner,
        }
        #[derive(Serialize)]
        struct NestedFirst {
            inner: Inner,
            a: f64,
        }
        #[derive(Serialize)]
        struct WithSeq {
            a: Vec<f64>,
        }
        assert!(ours(&[Nested {
            a: 1.0,
            inner: Inner { x: 2.0 }
        }])
        .is_err());
        assert!(ours(&[NestedFirst {
            inner: Inner { x: 2.0 },
            a: 1.0,
        }])
        .is_err());
        assert!(ours(&[WithSeq { a: vec![1.0] }]).is_err());
        // Integers at their extremes.
        let ints = [
            (i64::MIN, u64::MAX, i128::MIN),
            (0, 0, i128::MAX),
            (-7, 10, -1),
        ];
        assert_eq!(ours(&ints).unwrap_err().to_string(), "not a flat record");
        #[derive(Serialize)]
        struct Ints {
            a: i64,
            b: u64,
            c: i128,
            d: u128,
            e: i8,
        }
        let ints = [
            Ints {
                a: i64::MIN,
                b: u64::MAX,
                c: i128::MIN,
                d: u128::MAX,
                e: i8::MIN,
            },
            Ints {
                a: 0,
                b: 0,
                c: i128::MAX,
                d: 0,
                e: -1,
            },
        ];
        assert_eq!(ours(&ints).unwrap(), csv_crate(&ints));
        // A bare number is a one-cell record, as `csv` writes it.
        assert_eq!(ours(&[1.5f64]).unwrap(), csv_crate(&[1.5f64]));
    }
}
