//! How a case's lines are drawn: `case NAME "label" colour C dashed` (docs/language.md,
//! "Cases"). The colour follows the case through every plot of its study.

use crate::diagnostic::{Diag, unknown_help};
use crate::syntax::ast::CaseDecl;
use serde::Serialize;

/// The named colours, the default order first: a case without `colour` takes the colour of its
/// place in the study (the first case the first colour, and so on, cycling through the first
/// ten: the Tableau 10 palette, chosen to stay apart).
pub const COLOURS: [(&str, [u8; 3]); 13] = [
    ("blue", [31, 119, 180]),
    ("red", [214, 39, 40]),
    ("green", [44, 160, 44]),
    ("orange", [255, 127, 14]),
    ("purple", [148, 103, 189]),
    ("cyan", [23, 190, 207]),
    ("brown", [140, 86, 75]),
    ("pink", [227, 119, 194]),
    ("grey", [127, 127, 127]),
    ("olive", [188, 189, 34]),
    ("light_blue", [93, 173, 226]),
    ("dark_blue", [20, 50, 120]),
    ("black", [0, 0, 0]),
];

/// How many of [`COLOURS`] the default order cycles through.
pub const DEFAULT_CYCLE: usize = 10;

/// A case's line style.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct CaseStyle {
    /// `colour …` as RGB; `None`: the colour of the case's place in the study.
    pub colour: Option<[u8; 3]>,
    /// `dashed`.
    pub dashed: bool,
}

impl CaseStyle {
    /// The colour the case's lines are drawn in, `index` being its place in the study.
    pub fn rgb(&self, index: usize) -> [u8; 3] {
        self.colour.unwrap_or(COLOURS[index % DEFAULT_CYCLE].1)
    }
}

/// The style a `case` statement writes; a diagnostic for a colour that is neither a name of
/// [`COLOURS`] nor `"#rrggbb"`.
pub fn case_style(decl: &CaseDecl) -> Result<CaseStyle, Diag> {
    let colour = match &decl.colour {
        None => None,
        Some(c) => Some(parse_colour(&c.node).ok_or_else(|| {
            let names: Vec<&str> = COLOURS.iter().map(|(n, _)| *n).collect();
            let accepted = format!("a colour is one of {} or \"#rrggbb\"", names.join(", "));
            let help = unknown_help(&c.node, names.iter().copied(), accepted);
            Diag::error("freqstudy::unknown_name", format!("`{}` is not a colour", c.node))
                .label(c.span, "not a colour")
                .help(help)
        })?),
    };
    Ok(CaseStyle { colour, dashed: decl.dashed })
}

/// A named colour or `#rrggbb`.
fn parse_colour(s: &str) -> Option<[u8; 3]> {
    if let Some(hex) = s.strip_prefix('#') {
        if hex.len() != 6 || !hex.chars().all(|c| c.is_ascii_hexdigit()) {
            return None;
        }
        let byte = |k: usize| u8::from_str_radix(&hex[k..k + 2], 16).ok();
        return Some([byte(0)?, byte(2)?, byte(4)?]);
    }
    COLOURS.iter().find(|(n, _)| *n == s).map(|(_, rgb)| *rgb)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn colours_are_named_or_hex() {
        assert_eq!(parse_colour("light_blue"), Some([93, 173, 226]));
        assert_eq!(parse_colour("#4fa3e0"), Some([0x4f, 0xa3, 0xe0]));
        assert_eq!(parse_colour("#4fa3e"), None);
        assert_eq!(parse_colour("#4fa3eg"), None);
        assert_eq!(parse_colour("mauve"), None);
        assert_eq!(CaseStyle::default().rgb(11), COLOURS[1].1);
    }
}
