//! Line and token scanning shared by the text readers (OBJ, OFF, ASCII PLY), on raw bytes so
//! that files that are not UTF-8 give errors, not panics.

/// Lines of a byte slice with their 1-based numbers, without the `\n` or `\r\n` terminator.
#[derive(Debug, Clone)]
pub(crate) struct Lines<'a> {
    rest: &'a [u8],
    line: usize,
}

impl<'a> Lines<'a> {
    pub(crate) fn new(bytes: &'a [u8]) -> Self {
        Self { rest: bytes, line: 0 }
    }

    /// What has not been returned yet.
    pub(crate) fn rest(&self) -> &'a [u8] {
        self.rest
    }
}

impl<'a> Iterator for Lines<'a> {
    type Item = (usize, &'a [u8]);

    fn next(&mut self) -> Option<Self::Item> {
        if self.rest.is_empty() {
            return None;
        }
        let (mut line, rest) = match self.rest.iter().position(|&byte| byte == b'\n') {
            Some(end) => (&self.rest[..end], &self.rest[end + 1..]),
            None => (self.rest, &self.rest[self.rest.len()..]),
        };
        if let [head @ .., b'\r'] = line {
            line = head;
        }
        self.rest = rest;
        self.line += 1;
        Some((self.line, line))
    }
}

/// Whitespace-separated tokens of a line.
pub(crate) fn tokens(line: &[u8]) -> impl Iterator<Item = &[u8]> {
    line.split(|byte| byte.is_ascii_whitespace()).filter(|token| !token.is_empty())
}

/// A finite `f64`, or a reason why the token is not one.
pub(crate) fn parse_coordinate(token: &[u8]) -> Result<f64, String> {
    let value: f64 = std::str::from_utf8(token)
        .ok()
        .and_then(|text| text.parse().ok())
        .ok_or_else(|| format!("expected a number, found {}", quote(token)))?;
    if value.is_finite() {
        Ok(value)
    } else {
        Err(format!("non-finite coordinate {}", quote(token)))
    }
}

/// A signed integer, or a reason why the token is not one.
pub(crate) fn parse_integer(token: &[u8]) -> Result<i64, String> {
    std::str::from_utf8(token)
        .ok()
        .and_then(|text| text.parse().ok())
        .ok_or_else(|| format!("expected an integer, found {}", quote(token)))
}

/// A token quoted for an error message, shortened when long.
pub(crate) fn quote(token: &[u8]) -> String {
    const MAX_SHOWN: usize = 40;
    let shown = String::from_utf8_lossy(&token[..token.len().min(MAX_SHOWN)]);
    if token.len() > MAX_SHOWN { format!("\"{shown}...\"") } else { format!("\"{shown}\"") }
}

/// Appends `value` in Rust's shortest representation that parses back to the same bits.
pub(crate) fn push_f64(out: &mut String, value: f64) {
    use std::fmt::Write;
    // `{:?}` is the shortest round-trip form, with an exponent for very large or small
    // magnitudes (`1e-7`, `1e300`), which every C `strtod` also reads.
    let _ = write!(out, "{value:?}");
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lines_strip_terminators_and_count_from_one() {
        let lines: Vec<_> = Lines::new(b"a\r\nb\n\nc").collect();
        assert_eq!(lines, vec![(1, &b"a"[..]), (2, &b"b"[..]), (3, &b""[..]), (4, &b"c"[..])]);
    }

    #[test]
    fn shortest_representation_round_trips() {
        for value in [0.1, -1.0 / 3.0, 1e-300, 6.02e23, f64::MIN_POSITIVE, 5e-324, -0.0] {
            let mut text = String::new();
            push_f64(&mut text, value);
            let back: f64 = text.parse().unwrap();
            assert_eq!(back.to_bits(), value.to_bits(), "{text}");
        }
    }

    #[test]
    fn non_finite_coordinates_are_rejected() {
        assert!(parse_coordinate(b"nan").is_err());
        assert!(parse_coordinate(b"inf").is_err());
        assert!(parse_coordinate(b"1e400").is_err(), "overflows to infinity");
        assert_eq!(parse_coordinate(b"-2.5e-3"), Ok(-2.5e-3));
    }
}
