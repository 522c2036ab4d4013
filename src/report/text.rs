//! Printed tables: columns sized to their widest cell, and numbers at engineering precision.
//! The CSV files keep [`super::csv_out::DIGITS`] digits; what a person reads shows
//! [`SIGNIFICANT`] and prints round-off as 0.

use std::fmt::Write;

/// Significant digits of a number in a printed table or a report page.
pub const SIGNIFICANT: usize = 5;

/// Magnitudes below this, in the quantity's own unit, are round-off of a solution whose Newton
/// iterations stop at a residual of 10⁻¹⁰ (a settled overshoot of 7.5·10⁻¹⁴ pu, an initial
/// speed deviation of 10⁻¹⁵ pu) and print as `0` (docs/metrics.md, "Printed precision").
pub const ROUND_OFF: f64 = 1e-9;

/// `v` to [`SIGNIFICANT`] significant digits: fixed notation from 10⁻³ to 10⁶, scientific
/// outside; `0` below [`ROUND_OFF`]; `n/a` for NaN.
pub fn eng(v: f64) -> String {
    eng_digits(v, SIGNIFICANT)
}

/// [`eng`] with `digits` significant digits.
pub fn eng_digits(v: f64, digits: usize) -> String {
    if v.is_nan() {
        return "n/a".into();
    }
    if v.is_infinite() {
        return if v > 0.0 { "∞".into() } else { "−∞".into() };
    }
    let mag = v.abs();
    if mag < ROUND_OFF {
        return "0".into();
    }
    let digits = digits.max(1);
    if (1e-3..1e6).contains(&mag) {
        let exponent = mag.log10().floor() as i32;
        let decimals = (digits as i32 - 1 - exponent).max(0) as usize;
        // Rounding can carry into a new digit (9.99996 → 10.0000); one decimal fewer then.
        let s = format!("{v:.decimals$}");
        let shown = s.chars().filter(char::is_ascii_digit).count() - leading_zeros(&s);
        if shown > digits && decimals > 0 { format!("{v:.*}", decimals - 1) } else { s }
    } else {
        format!("{v:.*e}", digits - 1)
    }
}

/// `a` and `b` at engineering precision, with more digits (up to ten) when five would print
/// two different numbers alike — a failed `expect` must not show a value equal to its bound.
pub fn eng_pair(a: f64, b: f64) -> (String, String) {
    let mut digits = SIGNIFICANT;
    while digits < 10 && a != b && eng_digits(a, digits) == eng_digits(b, digits) {
        digits += 1;
    }
    (eng_digits(a, digits), eng_digits(b, digits))
}

/// The zeros before the first significant digit of a fixed-notation number (`0.0049` has 3).
fn leading_zeros(s: &str) -> usize {
    s.chars().filter(char::is_ascii_digit).take_while(|&c| c == '0').count()
}

/// How a column's cells line up.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Align {
    /// Names.
    Left,
    /// Numbers.
    Right,
}

/// One printed line of a table: cells under the columns, or a note under the row before it.
#[derive(Debug, Clone)]
enum Line {
    Cells(Vec<String>),
    Note(String),
}

/// A table whose columns are as wide as their widest cell, header included.
#[derive(Debug, Clone)]
pub struct Table {
    headers: Vec<String>,
    align: Vec<Align>,
    lines: Vec<Line>,
    indent: String,
}

impl Table {
    /// A table with these columns (header with its unit, alignment).
    pub fn new(columns: &[(&str, Align)]) -> Self {
        Table {
            headers: columns.iter().map(|(h, _)| (*h).to_string()).collect(),
            align: columns.iter().map(|(_, a)| *a).collect(),
            lines: Vec::new(),
            indent: String::new(),
        }
    }

    /// Every line starts with `indent`.
    #[must_use]
    pub fn indented(mut self, indent: &str) -> Self {
        self.indent = indent.to_string();
        self
    }

    /// Adds a row; missing cells are empty.
    pub fn row(&mut self, cells: Vec<String>) {
        self.lines.push(Line::Cells(cells));
    }

    /// Adds a note, printed under the last row from the second column on (it does not widen
    /// the columns).
    pub fn note(&mut self, text: String) {
        self.lines.push(Line::Note(text));
    }

    /// True when no row has been added.
    pub fn is_empty(&self) -> bool {
        self.lines.is_empty()
    }

    /// The table, one line per row, no trailing spaces.
    pub fn render(&self) -> String {
        let width = |s: &str| s.chars().count();
        let mut widths: Vec<usize> = self.headers.iter().map(|h| width(h)).collect();
        for line in &self.lines {
            if let Line::Cells(cells) = line {
                for (w, c) in widths.iter_mut().zip(cells) {
                    *w = (*w).max(width(c));
                }
            }
        }
        let mut s = String::new();
        self.push_line(&mut s, &self.headers, &widths);
        for line in &self.lines {
            match line {
                Line::Cells(cells) => self.push_line(&mut s, cells, &widths),
                Line::Note(text) => {
                    let pad = widths.first().map_or(0, |w| w + 2);
                    let _ = writeln!(s, "{}{:pad$}{text}", self.indent, "");
                }
            }
        }
        s
    }

    /// The table in GitHub markdown: a header row, the alignment row, one row per line (a
    /// note becomes a row whose second cell holds it); `|` in a cell is escaped.
    pub fn markdown(&self) -> String {
        let row = |cells: &[String]| {
            let escaped: Vec<String> = (0..self.headers.len())
                .map(|k| cells.get(k).map_or(String::new(), |c| c.replace('|', "\\|")))
                .collect();
            format!("| {} |\n", escaped.join(" | "))
        };
        let mut s = row(&self.headers);
        let rule: Vec<&str> = self.align.iter().map(|a| if *a == Align::Right { "---:" } else { "---" }).collect();
        s.push_str(&format!("|{}|\n", rule.join("|")));
        for line in &self.lines {
            match line {
                Line::Cells(cells) => s.push_str(&row(cells)),
                Line::Note(text) => s.push_str(&row(&[String::new(), text.clone()])),
            }
        }
        s
    }

    /// The table as an HTML `<table>`: numbers right-aligned as in the report pages' style,
    /// names left-aligned by the class `text`.
    pub fn html(&self) -> String {
        use super::html::escape;
        let cell = |tag: &str, k: usize, text: &str| {
            let class = if self.align.get(k) == Some(&Align::Left) { " class=\"text\"" } else { "" };
            format!("<{tag}{class}>{}</{tag}>", escape(text))
        };
        let mut s = String::from("<table><thead><tr>");
        for (k, h) in self.headers.iter().enumerate() {
            s.push_str(&cell("th", k, h));
        }
        s.push_str("</tr></thead><tbody>\n");
        for line in &self.lines {
            s.push_str("<tr>");
            match line {
                Line::Cells(cells) => {
                    for k in 0..self.headers.len() {
                        s.push_str(&cell("td", k, cells.get(k).map_or("", String::as_str)));
                    }
                }
                Line::Note(text) => {
                    let _ = write!(
                        s,
                        "<td></td><td colspan=\"{}\">{}</td>",
                        self.headers.len().saturating_sub(1),
                        escape(text)
                    );
                }
            }
            s.push_str("</tr>\n");
        }
        s.push_str("</tbody></table>\n");
        s
    }

    fn push_line(&self, s: &mut String, cells: &[String], widths: &[usize]) {
        let mut line = self.indent.clone();
        for (k, (w, a)) in widths.iter().zip(&self.align).enumerate() {
            let cell = cells.get(k).map_or("", String::as_str);
            let pad = w.saturating_sub(cell.chars().count());
            if k > 0 {
                line.push_str("  ");
            }
            match a {
                Align::Left => {
                    line.push_str(cell);
                    line.extend(std::iter::repeat_n(' ', pad));
                }
                Align::Right => {
                    line.extend(std::iter::repeat_n(' ', pad));
                    line.push_str(cell);
                }
            }
        }
        s.push_str(line.trim_end());
        s.push('\n');
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_keep_five_significant_digits_and_round_off_prints_as_zero() {
        assert_eq!(eng(-0.029_451_234), "-0.029451");
        assert_eq!(eng(-0.004_959_986), "-0.0049600");
        assert_eq!(eng(0.795_064_615), "0.79506");
        assert_eq!(eng(49.123_456), "49.123");
        assert_eq!(eng(8.695_977_644), "8.6960");
        assert_eq!(eng(9.999_996), "10.000");
        assert_eq!(eng(123_456.7), "123457");
        assert_eq!(eng(7.496_607_501e-14), "0");
        assert_eq!(eng(-1e-15), "0");
        assert_eq!(eng(2.5e-5), "2.5000e-5");
        assert_eq!(eng(3.2e7), "3.2000e7");
        assert_eq!(eng(f64::NAN), "n/a");
        assert_eq!(eng(0.0), "0");
        assert_eq!(eng_pair(-0.032_000_4, -0.032), ("-0.0320004".into(), "-0.0320000".into()));
        assert_eq!(eng_pair(0.5, 0.5), ("0.50000".into(), "0.50000".into()));
    }

    #[test]
    fn columns_are_as_wide_as_their_widest_cell_header_included() {
        let mut t = Table::new(&[("case", Align::Left), ("nadir (pu)", Align::Right)]);
        t.row(vec!["a_long_case_name".into(), "-0.03".into()]);
        t.note("a note".into());
        t.row(vec!["b".into(), "1".into()]);
        let text = t.render();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines[0], "case              nadir (pu)");
        assert_eq!(lines[1], "a_long_case_name       -0.03");
        assert_eq!(lines[2], "                  a note");
        assert_eq!(lines[3], "b                          1");
    }
}
