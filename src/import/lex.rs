//! Splitting PSS/E text into fields with byte spans.
//!
//! PSS/E records are free format: fields are separated by a comma or by blanks (a comma with
//! blanks around it is one separator, two commas in a row leave the field between them empty,
//! which means "the default"), strings are enclosed in single quotes (v35 system-wide records
//! also use double quotes), and `/` outside a string starts a comment that runs to the end of
//! the line. A string whose closing quote is missing runs to the end of the line and is marked
//! `unclosed`, for the reader to refuse.

use crate::source::{FileId, Span};

/// One field of a record.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Field<'a> {
    /// The text, without the quotes of a string; empty for a defaulted field.
    pub text: &'a str,
    /// Where it was written (the quotes included).
    pub span: Span,
    /// True for a quoted string.
    pub quoted: bool,
    /// True for a string whose closing quote is missing: it then runs to the end of the line.
    pub unclosed: bool,
}

impl Field<'_> {
    /// The text without surrounding blanks.
    pub fn trimmed(&self) -> &str {
        self.text.trim()
    }

    /// True when the field was left empty (two separators in a row).
    pub fn is_empty(&self) -> bool {
        !self.quoted && self.text.trim().is_empty()
    }
}

/// One line of a file.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Line<'a> {
    /// The text without the line terminator.
    pub text: &'a str,
    /// Byte offset of the first character.
    pub start: usize,
}

impl<'a> Line<'a> {
    /// The span of the whole line (trailing blanks and a `\r` left out).
    pub fn span(&self, file: FileId) -> Span {
        let end = self.start + self.text.trim_end().len();
        let lead = self.text.len() - self.text.trim_start().len();
        let start = (self.start + lead).min(end);
        Span::new(file, start, end)
    }

    /// The fields of the line up to a comment.
    pub fn fields(&self, file: FileId) -> Vec<Field<'a>> {
        split_fields(self.text, self.start, file).0
    }

    /// The comment after the first `/` outside a string, if any.
    pub fn comment(&self, file: FileId) -> Option<&'a str> {
        split_fields(self.text, self.start, file).1
    }
}

/// All lines of a text with their offsets (`\n` and `\r\n` endings).
pub(crate) fn lines(text: &str) -> Vec<Line<'_>> {
    let mut out = Vec::new();
    let mut start = 0;
    for piece in text.split_inclusive('\n') {
        let body = piece.strip_suffix('\n').unwrap_or(piece);
        let body = body.strip_suffix('\r').unwrap_or(body);
        out.push(Line { text: body, start });
        start += piece.len();
    }
    out
}

fn is_blank(c: u8) -> bool {
    c == b' ' || c == b'\t' || c == b'\r' || c == 0x0c
}

/// Splits one line into fields; returns them and the comment text after `/`.
pub(crate) fn split_fields(text: &str, offset: usize, file: FileId) -> (Vec<Field<'_>>, Option<&str>) {
    let bytes = text.as_bytes();
    let mut fields = Vec::new();
    let mut i = 0;
    // True at the start and after a comma: a second comma then leaves an empty field.
    let mut after_separator = true;
    while i < bytes.len() {
        let c = bytes[i];
        if is_blank(c) {
            i += 1;
            continue;
        }
        if c == b'/' {
            return (fields, Some(&text[i + 1..]));
        }
        if c == b',' {
            if after_separator {
                fields.push(Field {
                    text: "",
                    span: Span::new(file, offset + i, offset + i),
                    quoted: false,
                    unclosed: false,
                });
            }
            after_separator = true;
            i += 1;
            continue;
        }
        if c == b'\'' || c == b'"' {
            let quote = c;
            let begin = i;
            i += 1;
            let inner_start = i;
            while i < bytes.len() && bytes[i] != quote {
                i += 1;
            }
            let unclosed = i == bytes.len();
            // An unclosed string is shown up to the last character of the line.
            let inner_end = if unclosed { inner_start + text[inner_start..].trim_end().len() } else { i };
            if !unclosed {
                i += 1; // closing quote
            }
            let end = if unclosed { inner_end } else { i };
            fields.push(Field {
                text: &text[inner_start..inner_end],
                span: Span::new(file, offset + begin, offset + end),
                quoted: true,
                unclosed,
            });
        } else {
            let begin = i;
            while i < bytes.len() && !is_blank(bytes[i]) && !matches!(bytes[i], b',' | b'/' | b'\'' | b'"') {
                i += 1;
            }
            fields.push(Field {
                text: &text[begin..i],
                span: Span::new(file, offset + begin, offset + i),
                quoted: false,
                unclosed: false,
            });
        }
        after_separator = false;
    }
    (fields, None)
}

/// Parses a PSS/E number: Fortran `D` exponents are accepted, blanks around are ignored.
pub(crate) fn parse_f64(text: &str) -> Option<f64> {
    let t = text.trim();
    if t.is_empty() {
        return None;
    }
    let v = if t.contains(['d', 'D']) { t.replace(['d', 'D'], "e").parse::<f64>().ok() } else { t.parse::<f64>().ok() };
    v.filter(|v| v.is_finite())
}

/// Parses an integer; a float with an integral value (`3.0`, as some exporters write) is
/// accepted too.
pub(crate) fn parse_i64(text: &str) -> Option<i64> {
    let t = text.trim();
    if let Ok(v) = t.parse::<i64>() {
        return Some(v);
    }
    let f = parse_f64(t)?;
    if f.fract() == 0.0 && f.abs() < 1e15 { Some(f as i64) } else { None }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn texts(line: &str) -> Vec<String> {
        split_fields(line, 0, FileId(0)).0.iter().map(|f| f.text.to_string()).collect()
    }

    #[test]
    fn commas_blanks_quotes_and_comments() {
        assert_eq!(texts("101,'BUS 1', 138.0,3"), ["101", "BUS 1", "138.0", "3"]);
        assert_eq!(texts("  1  2 'A B'  3 / comment, 'x'"), ["1", "2", "A B", "3"]);
        assert_eq!(texts("1,,3"), ["1", "", "3"]);
        assert_eq!(texts("1, ,3"), ["1", "", "3"]);
        assert_eq!(texts(",2"), ["", "2"]);
        assert_eq!(texts("1,2,"), ["1", "2"]);
        assert_eq!(texts("1 'a/b' 2/x"), ["1", "a/b", "2"]);
        assert_eq!(texts("RATING, 1, \"RATE1 \""), ["RATING", "1", "RATE1 "]);
        let (_, comment) = split_fields(" 0 /End of Bus data, Begin Load data", 0, FileId(0));
        assert_eq!(comment, Some("End of Bus data, Begin Load data"));
    }

    #[test]
    fn an_unclosed_string_runs_to_the_end_of_the_line() {
        let line = "202,'HV 2 , 138.0 / x  ";
        let f = split_fields(line, 0, FileId(0)).0;
        assert_eq!(f.len(), 2);
        assert!(f[1].unclosed && !f[0].unclosed);
        assert_eq!(f[1].text, "HV 2 , 138.0 / x");
        assert_eq!((f[1].span.start, f[1].span.end), (4, 21));
        assert!(!split_fields("1,'A',2", 0, FileId(0)).0.iter().any(|f| f.unclosed));
    }

    #[test]
    fn spans_point_at_the_field() {
        let line = "  12, 'AB' ,3.5";
        let f = split_fields(line, 100, FileId(0)).0;
        assert_eq!((f[0].span.start, f[0].span.end), (102, 104));
        assert_eq!((f[1].span.start, f[1].span.end), (106, 110));
        assert_eq!((f[2].span.start, f[2].span.end), (112, 115));
    }

    #[test]
    fn numbers() {
        assert_eq!(parse_f64(" 1.00000E-5"), Some(1e-5));
        assert_eq!(parse_f64("2.5D+01"), Some(25.0));
        assert_eq!(parse_f64("abc"), None);
        assert_eq!(parse_f64("nan"), None);
        assert_eq!(parse_i64("3.0"), Some(3));
        assert_eq!(parse_i64("3.5"), None);
        assert_eq!(parse_i64("-7"), Some(-7));
    }

    #[test]
    fn lines_keep_offsets() {
        let l = lines("a\r\nbc\nd");
        assert_eq!(l.len(), 3);
        assert_eq!((l[1].text, l[1].start), ("bc", 3));
        assert_eq!((l[2].text, l[2].start), ("d", 6));
    }
}
