//! What the self-contained pages share: escaping text into HTML, embedding scripts and JSON
//! inside `<script>` elements, data URIs, and writing a page atomically.

use std::borrow::Cow;
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};

use base64::Engine as _;

/// Why a page could not be written.
#[derive(Debug, thiserror::Error)]
#[error("{}: {reason}", path.display())]
pub struct PageWriteError {
    /// The file.
    pub path: PathBuf,
    /// The operating system's reason.
    pub reason: String,
}

/// `text` with `& < > " '` as character references, for element content and quoted attributes.
pub(crate) fn escape(text: &str) -> String {
    let mut s = String::with_capacity(text.len() + 8);
    for c in text.chars() {
        match c {
            '&' => s.push_str("&amp;"),
            '<' => s.push_str("&lt;"),
            '>' => s.push_str("&gt;"),
            '"' => s.push_str("&quot;"),
            '\'' => s.push_str("&#39;"),
            c => s.push(c),
        }
    }
    s
}

/// JSON text made safe inside a `<script type="application/json">` element: every `<` becomes
/// the JSON escape `\u003c` (it can only occur inside strings), so that neither `</script` nor
/// `<!--` can end or change the element. `JSON.parse` gives back the same value.
pub(crate) fn json_in_script(json: &str) -> Cow<'_, str> {
    if json.contains('<') {
        Cow::Owned(json.replace('<', "\\u003c"))
    } else {
        Cow::Borrowed(json)
    }
}

/// JavaScript source made safe inside a `<script>` element: `</script` becomes `<\/script`
/// (the same string in a JavaScript string, template or regular expression literal), and `<!--`
/// becomes `<\!--`. The vendored and own scripts contain neither (a test checks it); this is
/// the guard for a future edit.
pub(crate) fn js_in_script(js: &str) -> Cow<'_, str> {
    if !js.contains("</") && !js.contains("<!--") {
        return Cow::Borrowed(js);
    }
    let mut out = String::with_capacity(js.len() + 16);
    let bytes = js.as_bytes();
    let mut k = 0;
    while k < js.len() {
        let rest = &js[k..];
        if rest.len() >= 8 && bytes[k] == b'<' && rest[..8].eq_ignore_ascii_case("</script") {
            out.push_str("<\\/");
            k += 2;
        } else if rest.starts_with("<!--") {
            out.push_str("<\\!--");
            k += 4;
        } else {
            let c = rest.chars().next().unwrap_or('\u{fffd}');
            out.push(c);
            k += c.len_utf8().max(1);
        }
    }
    Cow::Owned(out)
}

/// A `data:` URI of `bytes` with media type `mime`, base64-encoded.
pub(crate) fn data_uri(mime: &str, bytes: &[u8]) -> String {
    let mut s = String::with_capacity(bytes.len() * 4 / 3 + 32);
    let _ = write!(s, "data:{mime};base64,");
    base64::engine::general_purpose::STANDARD.encode_string(bytes, &mut s);
    s
}

/// Write `text` to `path` through a fresh temporary file in the same directory, renamed into
/// place, so that a reader never sees half a page.
pub(crate) fn write_page(path: &Path, text: &str) -> Result<(), PageWriteError> {
    write_page_pieces(path, &[text])
}

/// [`write_page`] of the text that `pieces` make one after the other, written as they are
/// (a large page is not joined into one string first).
pub(crate) fn write_page_pieces(path: &Path, pieces: &[&str]) -> Result<(), PageWriteError> {
    let err = |e: std::io::Error| PageWriteError {
        path: path.to_path_buf(),
        reason: e.to_string(),
    };
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = path.with_file_name(format!(".{name}.tmp-{}", std::process::id()));
    let written = (|| {
        let _ = std::fs::remove_file(&tmp);
        let mut f = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp)?;
        for piece in pieces {
            f.write_all(piece.as_bytes())?;
        }
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if written.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    written.map_err(err)
}

/// `x` rounded to `digits` significant digits (non-finite values unchanged), so that the JSON
/// the pages embed prints short numbers: the double nearest to `x` formatted with `digits`
/// significant digits.
///
/// Most values take an exact path: the rounded significand `n` and exponent `E` in integer
/// arithmetic ([`rvdock::runfile::decimal_significand`]), then one correctly rounded product
/// or quotient `n · 10^k` of two exact doubles (`n < 2⁵³`, `|k| ≤ 22`), which is the nearest
/// double to the decimal, as parsing it gives. The others are formatted and parsed.
pub(crate) fn round_sig(x: f64, digits: usize) -> f64 {
    if !x.is_finite() || x == 0.0 {
        return x;
    }
    let d = u32::try_from(digits.max(1)).unwrap_or(u32::MAX);
    if let Some((n, e)) = rvdock::runfile::decimal_significand(x, d) {
        let k = e - (d as i32 - 1);
        let exact_n = n < 1 << 53;
        if let (true, Some(&p)) = (exact_n, EXACT_POW10.get(k.unsigned_abs() as usize)) {
            let v = if k >= 0 { n as f64 * p } else { n as f64 / p };
            return if x < 0.0 { -v } else { v };
        }
    }
    format!("{:.*e}", digits.saturating_sub(1), x)
        .parse()
        .unwrap_or(x)
}

/// `10^k` for `k = 0 … 22`, each exactly a double.
const EXACT_POW10: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn json_escape_round_trips_and_hides_script_ends() {
        let v = serde_json::json!({"a": "</script><!-- x", "b": [1, 2]});
        let json = serde_json::to_string(&v).unwrap();
        let text = json_in_script(&json);
        assert!(!text.contains('<'));
        let back: serde_json::Value = serde_json::from_str(&text).unwrap();
        assert_eq!(back, v);
        // Text without a `<` is used as it is.
        assert!(matches!(json_in_script("[1,2]"), Cow::Borrowed("[1,2]")));
        assert!(matches!(js_in_script("f(1)"), Cow::Borrowed("f(1)")));
    }

    #[test]
    fn js_escape_replaces_only_the_dangerous_sequences() {
        assert_eq!(js_in_script("a</b"), "a</b");
        assert_eq!(js_in_script("x='</SCRIPT>'"), "x='<\\/SCRIPT>'");
        assert_eq!(js_in_script("y='<!--é'"), "y='<\\!--é'");
        assert_eq!(js_in_script("plain é"), "plain é");
    }

    #[test]
    fn html_escape() {
        assert_eq!(
            escape("a<b & \"c\" 'd'>"),
            "a&lt;b &amp; &quot;c&quot; &#39;d&#39;&gt;"
        );
    }

    #[test]
    fn base64_of_known_text() {
        // RFC 4648 §10 test vector.
        assert_eq!(
            data_uri("text/plain", b"foobar"),
            "data:text/plain;base64,Zm9vYmFy"
        );
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(20000))]

        /// The exact path is the formatting and parsing it replaces, for any double of the
        /// pages' ranges and any digit count.
        #[test]
        fn rounding_is_formatting_then_parsing(
            mantissa in proptest::prelude::any::<u64>(),
            b in -70i64..40,
            digits in 1usize..=17,
            negative in proptest::prelude::any::<bool>(),
        ) {
            let bits = (((b + 1023) as u64) << 52) | (mantissa & ((1u64 << 52) - 1));
            let x = f64::from_bits(bits) * if negative { -1.0 } else { 1.0 };
            let want: f64 = format!("{:.*e}", digits - 1, x).parse().unwrap();
            proptest::prop_assert_eq!(round_sig(x, digits).to_bits(), want.to_bits());
        }
    }

    #[test]
    fn significant_digits() {
        assert_eq!(round_sig(24.207340671, 7), 24.20734);
        assert_eq!(round_sig(-1.818370448e-18, 7), -1.81837e-18);
        assert!(round_sig(f64::NAN, 7).is_nan());
        for &x in &[1.0e-9, 3.3, -17.25, 1234567.89] {
            let r = round_sig(x, 7);
            assert!((r - x).abs() <= 5e-7 * x.abs(), "{x} -> {r}");
        }
    }
}
