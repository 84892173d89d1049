//! Fixed-length arrays that reject a wrong length in either direction.
//!
//! `toml` fills a `[f64; 3]` from the first three elements of a longer array and silently
//! drops the rest, so `initial_position_m = [1.0, 2.0, 3.0, 4.0]` would load as `[1, 2, 3]`.
//! These deserializers (used with `#[serde(deserialize_with = ...)]` in the schema) count
//! every element and report `invalid length 4, expected an array of 3 numbers`.

use serde::de::{self, Deserializer, IgnoredAny, SeqAccess, Visitor};
use serde::Deserialize;
use std::marker::PhantomData;

struct Exact<T>(PhantomData<T>);

impl<'de, T: Deserialize<'de> + Copy + Default> Visitor<'de> for Exact<T> {
    type Value = [T; 3];

    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("an array of 3 numbers")
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<[T; 3], A::Error> {
        let mut out = [T::default(); 3];
        for (i, slot) in out.iter_mut().enumerate() {
            *slot = seq
                .next_element()?
                .ok_or_else(|| de::Error::invalid_length(i, &self))?;
        }
        let mut n = 3;
        while seq.next_element::<IgnoredAny>()?.is_some() {
            n += 1;
        }
        if n != 3 {
            return Err(de::Error::invalid_length(n, &self));
        }
        Ok(out)
    }
}

/// A 3-vector of exactly three numbers.
pub fn vec3<'de, D: Deserializer<'de>>(d: D) -> Result<[f64; 3], D::Error> {
    d.deserialize_seq(Exact::<f64>(PhantomData))
}

/// An optional 3-vector (the field's absence is handled by `#[serde(default)]`).
pub fn opt_vec3<'de, D: Deserializer<'de>>(d: D) -> Result<Option<[f64; 3]>, D::Error> {
    vec3(d).map(Some)
}

#[derive(Clone, Copy, Default)]
struct Row([f64; 3]);

impl<'de> Deserialize<'de> for Row {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        vec3(d).map(Row)
    }
}

/// A 3×3 matrix of exactly three rows of three numbers.
pub fn mat3<'de, D: Deserializer<'de>>(d: D) -> Result<[[f64; 3]; 3], D::Error> {
    let rows = d.deserialize_seq(Exact::<Row>(PhantomData))?;
    Ok([rows[0].0, rows[1].0, rows[2].0])
}
