//! `{:.9e}` without the formatting machinery: the run files' most common cell.
//!
//! A trajectory row holds about sixty `{:.9e}` numbers, and the standard library's exact
//! formatting of each (a correctly rounded 10-digit decimal) costs more than a thousand
//! instructions: writing `trajectory.csv` took a fifth of a paper run. [`sci9`] writes the
//! same bytes from the shortest round-trip decimal `d` of `x` (`ryu`), rounded to 10 digits:
//!
//! - `d` with at most 10 significant digits: `|x − d| ≤ ulp/2 < 10^(E−9)/2` for a normal
//!   `x` (`2⁻⁵³ ≪ 10⁻¹⁰`), so `x` rounds to `d` itself, padded with zeros;
//! - `d` with 12 or more: a 10-digit rounding boundary (an 11-digit decimal ending in 5)
//!   between `x` and `d` would lie in `x`'s rounding interval and be a shorter decimal than
//!   `d` there, so none does, and `d` rounds as `x` does (round half up on `d`'s eleventh
//!   digit and beyond, which is never exactly a half);
//! - zero: written out;
//! - exactly 11 digits, a subnormal, an infinity or NaN: the standard formatting.
//!
//! Before all this, for `10⁻¹⁰ ≤ |x| < 10¹⁰` (nearly every cell of a run),
//! [`decimal_significand`] rounds `|x| · 10^(9−E)` to an integer exactly in 128-bit
//! arithmetic: `x = m 2^q` with `m < 2⁵³` and `q < 0` there, so `m 10^(9−E)` fits and the
//! shift by `−q` leaves the exact remainder to round by (an exact tie, where the formatting's
//! own rule would decide, goes the general way).
//!
//! The property test below holds it to the standard library's output, byte for byte.

use std::fmt::Write;

/// A formatted cell on the stack.
pub(crate) struct Cell {
    bytes: [u8; 32],
    len: usize,
}

impl Cell {
    fn new() -> Self {
        Self {
            bytes: [0; 32],
            len: 0,
        }
    }

    fn push(&mut self, b: u8) {
        self.bytes[self.len] = b;
        self.len += 1;
    }

    /// The cell's bytes (ASCII).
    pub(crate) fn as_bytes(&self) -> &[u8] {
        &self.bytes[..self.len]
    }

    /// The cell's text.
    pub(crate) fn as_str(&self) -> &str {
        // Only ASCII is ever written.
        std::str::from_utf8(&self.bytes[..self.len]).unwrap_or_default()
    }
}

impl Write for Cell {
    fn write_str(&mut self, s: &str) -> std::fmt::Result {
        let end = self.len + s.len();
        if end > self.bytes.len() {
            return Err(std::fmt::Error);
        }
        self.bytes[self.len..end].copy_from_slice(s.as_bytes());
        self.len = end;
        Ok(())
    }
}

/// `format!("{:.9e}", x)`, byte for byte.
pub(crate) fn sci9(x: f64) -> Cell {
    let mut cell = Cell::new();
    if x == 0.0 {
        let text = if x.is_sign_negative() {
            "-0.000000000e0"
        } else {
            "0.000000000e0"
        };
        let _ = cell.write_str(text);
        return cell;
    }
    if !x.is_normal() {
        // Subnormal, infinite or NaN; at most 17 bytes, which the cell holds.
        let _ = write!(cell, "{x:.9e}");
        return cell;
    }
    if let Some((n, e)) = decimal_significand(x, 10) {
        // `[-]d.ddddddddde[-]E` straight into the cell (at most 17 bytes): the leading digit,
        // then the other nine from the back.
        let b = &mut cell.bytes;
        let mut at = usize::from(x < 0.0);
        b[0] = b'-'; // the leading digit's place when x > 0
        let (lead, mut rest) = (n / 1_000_000_000, (n % 1_000_000_000) as u32);
        b[at] = b'0' + lead as u8;
        b[at + 1] = b'.';
        for k in (at + 2..at + 11).rev() {
            b[k] = b'0' + (rest % 10) as u8;
            rest /= 10;
        }
        at += 11;
        b[at] = b'e';
        at += 1;
        if e < 0 {
            b[at] = b'-';
            at += 1;
        }
        let m = e.unsigned_abs();
        for (p, d) in [(100, m / 100), (10, m / 10 % 10)] {
            if m >= p {
                b[at] = b'0' + d as u8;
                at += 1;
            }
        }
        b[at] = b'0' + (m % 10) as u8;
        cell.len = at + 1;
        return cell;
    }
    let mut buf = ryu::Buffer::new();
    let text = buf.format_finite(x.abs()).as_bytes();
    // The significant digits of `d`, and `d = digits · 10^scale`.
    let mut digits = [0u8; 24];
    let mut nd = 0;
    let mut frac = 0i32;
    let mut exp10 = 0i32;
    let mut after_point = false;
    let mut i = 0;
    while i < text.len() {
        match text[i] {
            c @ b'0'..=b'9' => {
                if c != b'0' || nd > 0 {
                    digits[nd] = c - b'0';
                    nd += 1;
                }
                if after_point {
                    frac += 1;
                }
            }
            b'.' => after_point = true,
            b'e' | b'E' => {
                let (neg, rest) = match text.get(i + 1) {
                    Some(b'-') => (true, &text[i + 2..]),
                    _ => (false, &text[i + 1..]),
                };
                let e = rest.iter().fold(0i32, |e, c| e * 10 + i32::from(c - b'0'));
                exp10 = if neg { -e } else { e };
                break;
            }
            _ => {}
        }
        i += 1;
    }
    let mut scale = exp10 - frac;
    while nd > 1 && digits[nd - 1] == 0 {
        nd -= 1;
        scale += 1;
    }
    if nd == 11 {
        let _ = write!(cell, "{x:.9e}");
        return cell;
    }
    // The exponent of the leading digit.
    let mut e = scale + nd as i32 - 1;
    if nd > 11 && digits[10] >= 5 {
        let mut k = 10;
        loop {
            if k == 0 {
                // 9.999999999|5… → 1.000000000e(E+1).
                digits[0] = 1;
                e += 1;
                break;
            }
            k -= 1;
            if digits[k] == 9 {
                digits[k] = 0;
            } else {
                digits[k] += 1;
                break;
            }
        }
    }
    write_digits(&mut cell, x < 0.0, &digits[..10], e);
    cell
}

/// `10^k`, `k = 0 … 19`.
const POW10: [u64; 20] = {
    let mut p = [1u64; 20];
    let mut k = 1;
    while k < 20 {
        p[k] = p[k - 1] * 10;
        k += 1;
    }
    p
};

/// `|x|` rounded to `digits` significant decimal digits (1 … 19), as `(n, E)` with
/// `10^(digits−1) ≤ n < 10^digits` and `|x| ≈ n 10^(E − digits + 1)`, by exact integer
/// arithmetic (module docs). `None` when `x` is not normal, outside
/// `10^(digits−20) ≤ |x| < min(10^digits, 2⁵³)` (for 10 digits: `10⁻¹⁰ … 10¹⁰`), and on an
/// exact tie, which a caller rounds by its own rule.
pub fn decimal_significand(x: f64, digits: u32) -> Option<(u64, i32)> {
    if !x.is_normal() || !(1..=19).contains(&digits) {
        return None;
    }
    let (lo, hi) = (POW10[digits as usize - 1], POW10[digits as usize - 1] * 10);
    let bits = x.to_bits();
    let biased = ((bits >> 52) & 0x7ff) as i32;
    // |x| = m 2^q, 2^b ≤ |x| < 2^(b+1).
    let m = (bits & ((1u64 << 52) - 1)) | (1u64 << 52);
    let q = biased - 1075;
    let b = biased - 1023;
    // ⌊b log₁₀2⌋ (78913 / 2¹⁸ just below log₁₀2): E or E − 1.
    let mut e = (b * 78913) >> 18;
    for _ in 0..2 {
        let k = digits as i32 - 1 - e;
        if !(0..20).contains(&k) || !(-127..0).contains(&q) {
            return None;
        }
        let s = q.unsigned_abs();
        let a = u128::from(m) * u128::from(POW10[k as usize]);
        let n = a >> s;
        if n >= u128::from(hi) {
            e += 1;
            continue;
        }
        if n < u128::from(lo) {
            return None;
        }
        let rem = a - (n << s);
        let half = 1u128 << (s - 1);
        let n = match rem.cmp(&half) {
            std::cmp::Ordering::Less => n as u64,
            std::cmp::Ordering::Greater => n as u64 + 1,
            std::cmp::Ordering::Equal => return None,
        };
        return Some(if n == hi { (lo, e + 1) } else { (n, e) });
    }
    None
}

/// `format!("{:.p$e}", x)` for `p = 1 … 18`, byte for byte, when [`decimal_significand`]
/// rounds `x` to `p + 1` digits (`None` otherwise: the caller formats it the standard way).
pub(crate) fn sci(x: f64, p: u32) -> Option<Cell> {
    if !(1..=18).contains(&p) {
        return None;
    }
    let (n, e) = decimal_significand(x, p + 1)?;
    let mut digits = [0u8; 20];
    let mut rest = n;
    for k in (0..=p as usize).rev() {
        digits[k] = (rest % 10) as u8;
        rest /= 10;
    }
    let mut cell = Cell::new();
    write_sci(&mut cell, x < 0.0, &digits[..=p as usize], e);
    Some(cell)
}

/// `format!("{:.d$}", x)` for `d = 0 … 12`, byte for byte, by exact integer arithmetic:
/// `|x| = m 2^q` with `m < 2⁵³`, so for `|x| < 2⁵³` (`q ≤ 0`) `m 10^d < 2⁹³` is exact in 128
/// bits and `⌊m 10^d / 2^−q⌋` with its remainder rounds `|x| 10^d` to the nearest integer.
/// The sign is kept (`-0.000` for a small negative `x`, as the standard formatting writes it).
/// `None` on an exact tie (which the standard formatting rounds to even) and for a zero, a
/// subnormal, an `|x| ≥ 2⁵³`, an infinity or NaN: the caller formats those the standard way.
pub(crate) fn fixed(x: f64, d: u32) -> Option<Cell> {
    if !x.is_normal() || x.abs() >= 9007199254740992.0 || d > 12 {
        return None;
    }
    let bits = x.to_bits();
    let m = (bits & ((1u64 << 52) - 1)) | (1u64 << 52);
    // `|x| < 2⁵³`: the exponent is at most 52, so `q = −shift ≤ 0`.
    let shift = (1075 - ((bits >> 52) & 0x7ff) as i32) as u32;
    let a = u128::from(m) * u128::from(POW10[d as usize]);
    // `a < 2⁹³`: beyond a shift of 94 the value is below ½ and rounds to 0.
    let n = if shift == 0 {
        a
    } else if shift > 94 {
        0
    } else {
        let n = a >> shift;
        let rem = a - (n << shift);
        let half = 1u128 << (shift - 1);
        match rem.cmp(&half) {
            std::cmp::Ordering::Less => n,
            std::cmp::Ordering::Greater => n + 1,
            std::cmp::Ordering::Equal => return None,
        }
    };
    // `n < 2⁵³ 10^d + 1`: the integer part is below 2⁵⁴, and 64-bit division is far cheaper.
    let scale = POW10[d as usize];
    let (int, frac) = match u64::try_from(n) {
        Ok(n) => (n / scale, n % scale),
        Err(_) => (
            (n / u128::from(scale)) as u64,
            (n % u128::from(scale)) as u64,
        ),
    };
    let mut cell = Cell::new();
    if x < 0.0 {
        cell.push(b'-');
    }
    // The integer part, at most 16 digits (|x| < 2⁵³ rounds to at most 2⁵³).
    let mut ibuf = [0u8; 20];
    let mut k = ibuf.len();
    let mut v = int;
    loop {
        k -= 1;
        ibuf[k] = b'0' + (v % 10) as u8;
        v /= 10;
        if v == 0 {
            break;
        }
    }
    for &b in &ibuf[k..] {
        cell.push(b);
    }
    if d > 0 {
        cell.push(b'.');
        let mut fbuf = [b'0'; 12];
        let mut v = frac;
        for i in (0..d as usize).rev() {
            fbuf[i] = b'0' + (v % 10) as u8;
            v /= 10;
        }
        for &b in &fbuf[..d as usize] {
            cell.push(b);
        }
    }
    Some(cell)
}

/// `[-]d.ddddddddde[-]E` from the ten digits (values 0 … 9) of the significand.
fn write_digits(cell: &mut Cell, negative: bool, digits: &[u8], e: i32) {
    write_sci(cell, negative, &digits[..10], e);
}

/// `[-]d.d…de[-]E` from the digits (values 0 … 9) of the significand, at least two.
fn write_sci(cell: &mut Cell, negative: bool, digits: &[u8], e: i32) {
    if negative {
        cell.push(b'-');
    }
    cell.push(b'0' + digits[0]);
    cell.push(b'.');
    for &d in &digits[1..] {
        cell.push(b'0' + d);
    }
    cell.push(b'e');
    if e < 0 {
        cell.push(b'-');
    }
    let mut ebuf = [0u8; 4];
    let mut n = 0;
    let mut m = e.unsigned_abs();
    loop {
        ebuf[n] = b'0' + (m % 10) as u8;
        n += 1;
        m /= 10;
        if m == 0 {
            break;
        }
    }
    for k in (0..n).rev() {
        cell.push(ebuf[k]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn same(x: f64) {
        assert_eq!(
            sci9(x).as_str(),
            format!("{x:.9e}"),
            "bits {:#x}",
            x.to_bits()
        );
    }

    /// Edge cases: zeros, subnormals, the extremes, carries, ties of the 10th digit, powers
    /// of ten and their neighbours.
    #[test]
    fn edge_cases_are_the_standard_formatting() {
        for x in [
            0.0,
            -0.0,
            1.0,
            -1.0,
            5e-324,
            2.2250738585072014e-308,
            2.225073858507201e-308,
            f64::MAX,
            f64::MIN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            9.9999999995,
            9.99999999949999,
            9.9999999996e-3,
            1.23456789015,
            1.23456789025,
            0.1,
            0.3,
            123456.0,
            1e22,
            1e23,
            1e-7,
            299792458.0,
            6.02214076e23,
        ] {
            same(x);
            same(x * 1.0000000000000002);
            same(x / 1.0000000000000002);
        }
        for k in -300..300 {
            let p = 10f64.powi(k);
            same(p);
            same(f64::from_bits(p.to_bits() + 1));
            same(f64::from_bits(p.to_bits() - 1));
        }
    }

    /// The integer path takes the common cells (it is not only a fallback that agrees).
    #[test]
    fn common_values_take_the_integer_path() {
        assert_eq!(
            decimal_significand(24.207340671, 10),
            Some((2_420_734_067, 1))
        );
        assert_eq!(decimal_significand(-1.5e-3, 10), Some((1_500_000_000, -3)));
        assert_eq!(decimal_significand(2997924.58, 7), Some((2_997_925, 6)));
        assert_eq!(decimal_significand(299792458.0, 7), None, "beyond 10^7");
        assert_eq!(
            decimal_significand(9.9999999996, 10),
            Some((1_000_000_000, 1))
        );
        assert_eq!(decimal_significand(1e-11, 10), None);
        assert_eq!(decimal_significand(1000000000.5, 10), None, "an exact tie");
        assert_eq!(decimal_significand(0.0, 10), None);
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(20000))]

        /// Any bit pattern.
        #[test]
        fn any_double_is_the_standard_formatting(bits in any::<u64>()) {
            let x = f64::from_bits(bits);
            let cell = sci9(x);
            prop_assert_eq!(cell.as_str(), format!("{x:.9e}"));
        }

        /// Any double of the integer path's range (`2⁻³⁵ … 2³⁵`, a little beyond
        /// `10⁻¹⁰ … 10¹⁰`), either sign.
        #[test]
        fn doubles_of_the_integer_range_are_the_standard_formatting(
            mantissa in any::<u64>(),
            b in -35i64..35,
        ) {
            let bits = (((b + 1023) as u64) << 52) | (mantissa & ((1u64 << 52) - 1));
            let x = f64::from_bits(bits);
            let (pos, neg) = (sci9(x), sci9(-x));
            prop_assert_eq!(pos.as_str(), format!("{x:.9e}"));
            prop_assert_eq!(neg.as_str(), format!("{:.9e}", -x));
        }

        /// At every digit count, the significand of the standard `{:.(d−1)e}` formatting.
        #[test]
        fn significands_at_every_digit_count_are_the_standard_formatting(
            mantissa in any::<u64>(),
            b in -60i64..60,
            digits in 1u32..=19,
        ) {
            let bits = (((b + 1023) as u64) << 52) | (mantissa & ((1u64 << 52) - 1));
            let x = f64::from_bits(bits);
            if let Some((n, e)) = decimal_significand(x, digits) {
                let want = format!("{:.*e}", digits as usize - 1, x);
                let (mant, exp) = want.split_once('e').unwrap();
                prop_assert_eq!(mant.replace('.', "").parse::<u64>().unwrap(), n);
                prop_assert_eq!(exp.parse::<i32>().unwrap(), e);
            }
        }

        /// Doubles next to a 10-digit rounding boundary `m = d₁.d₂…d₁₀5 · 10^e`, half of them
        /// in the integer path's range.
        #[test]
        fn doubles_next_to_a_rounding_boundary_are_the_standard_formatting(
            mantissa in 1_000_000_000u64..10_000_000_000u64,
            e in prop_oneof![-11i32..11, -300i32..300],
            step in -3i64..=3,
        ) {
            let m: f64 = format!("{mantissa}5e{}", e - 10).parse().unwrap();
            let x = f64::from_bits((m.to_bits() as i64 + step) as u64);
            let (pos, neg) = (sci9(x), sci9(-x));
            prop_assert_eq!(pos.as_str(), format!("{x:.9e}"));
            prop_assert_eq!(neg.as_str(), format!("{:.9e}", -x));
        }

        /// `fixed` is the standard `{:.d$}` wherever it answers, and it answers for every
        /// normal double below 2⁵³ that is not an exact tie.
        #[test]
        fn fixed_is_the_standard_formatting(
            mantissa in any::<u64>(),
            b in prop_oneof![-40i64..54, -1022i64..54],
            d in 0u32..=12,
            negative in any::<bool>(),
        ) {
            let bits = (((b + 1023) as u64) << 52) | (mantissa & ((1u64 << 52) - 1));
            let x = f64::from_bits(bits) * if negative { -1.0 } else { 1.0 };
            let want = format!("{:.*}", d as usize, x);
            match fixed(x, d) {
                Some(cell) => prop_assert_eq!(cell.as_str(), want),
                None => {
                    // Only from 2⁵³ on, or on an exact tie: the exact decimal expansion of |x|
                    // (1100 places hold every double's) is `….ddd5000…` after d places.
                    let exact = format!("{:.1100}", x.abs());
                    let after = &exact[exact.find('.').unwrap() + 1 + d as usize..];
                    prop_assert!(
                        x.abs() >= 9007199254740992.0
                            || (after.starts_with('5') && after[1..].bytes().all(|c| c == b'0')),
                        "{x:e} {d}"
                    );
                }
            }
        }

        /// Decimals next to a rounding boundary of `{:.d$}` (`k / 10^d + ½ 10^−d`), and the
        /// times, ages and wall times the run files hold.
        #[test]
        fn fixed_near_its_rounding_boundaries_is_the_standard_formatting(
            k in 0u64..100_000_000,
            d in 0u32..=12,
            step in -3i64..=3,
        ) {
            let m: f64 = format!("{k}.5e-{d}").parse().unwrap();
            let x = f64::from_bits((m.to_bits() as i64 + step).max(1) as u64);
            for x in [x, -x, k as f64 * 0.01, k as f64 * 1e-3 + 0.1] {
                if let Some(cell) = fixed(x, d) {
                    prop_assert_eq!(cell.as_str(), format!("{:.*}", d as usize, x));
                }
            }
        }

        /// `sci` is the standard `{:.p$e}` wherever it answers.
        #[test]
        fn short_scientific_is_the_standard_formatting(bits in any::<u64>(), p in 0u32..=20) {
            let x = f64::from_bits(bits);
            if let Some(cell) = sci(x, p) {
                prop_assert_eq!(cell.as_str(), format!("{:.*e}", p as usize, x));
            }
        }
    }
}
