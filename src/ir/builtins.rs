//! Built-in functions usable as parameter values (`Tr kundur_tr(Tw)`).
//!
//! Kundur's tuning formulas for the temporary-droop governor of a hydro unit, from Dandeno,
//! Kundur and Bayne, "Hydraulic unit dynamic performance under normal and islanding conditions
//! — analysis and validation", IEEE Trans. PAS-97 (1978), as quoted by the seed thesis (its
//! eqs. 9 and 10) and Kundur's *Power System Stability and Control* (1994, §9.2):
//!
//! ```text
//! TR = [5.0 − (TW − 1.0)·0.5]·TW
//! RT = [2.3 − (TW − 1.0)·0.15]·TW/TM
//! ```
//!
//! `TW` is the effective water starting time and `TM = 2H` the mechanical starting time of the
//! unit, both in seconds; `TR` comes out in seconds, `RT` in per unit. On HYGOV they map to
//! `Tr = TR` and `r = RT`.

use super::units::Dim;

/// A built-in function.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum Builtin {
    /// `kundur_tr(TW)`: Kundur's dashpot reset time.
    KundurTr,
    /// `kundur_rt(TW, TM)`: Kundur's temporary droop.
    KundurRt,
}

/// What a built-in takes and gives.
#[derive(Debug, Clone, Copy)]
pub struct Signature {
    /// Name as written.
    pub name: &'static str,
    /// The function.
    pub builtin: Builtin,
    /// Argument names (for messages) and what each measures.
    pub args: &'static [(&'static str, Dim)],
    /// What the result measures.
    pub result: Dim,
    /// One line for the reference.
    pub doc: &'static str,
}

/// Every built-in.
pub const BUILTINS: &[Signature] = &[
    Signature {
        name: "kundur_tr",
        builtin: Builtin::KundurTr,
        args: &[("TW", Dim::Time)],
        result: Dim::Time,
        doc: "Kundur's dashpot reset time TR = (5 − (TW − 1)·0.5)·TW",
    },
    Signature {
        name: "kundur_rt",
        builtin: Builtin::KundurRt,
        args: &[("TW", Dim::Time), ("TM", Dim::Time)],
        result: Dim::PerUnit,
        doc: "Kundur's temporary droop RT = (2.3 − (TW − 1)·0.15)·TW/TM",
    },
];

/// The signature of a built-in by name.
pub fn lookup(name: &str) -> Option<&'static Signature> {
    BUILTINS.iter().find(|b| b.name == name)
}

/// Kundur's dashpot reset time, s, for an effective water starting time `tw` (s).
pub fn kundur_tr(tw: f64) -> f64 {
    (5.0 - (tw - 1.0) * 0.5) * tw
}

/// Kundur's temporary droop, pu, for water and mechanical starting times `tw`, `tm` (s).
pub fn kundur_rt(tw: f64, tm: f64) -> f64 {
    (2.3 - (tw - 1.0) * 0.15) * tw / tm
}

impl Builtin {
    /// Evaluates with arguments in IR units (already checked for count).
    pub fn eval(self, args: &[f64]) -> f64 {
        match (self, args) {
            (Builtin::KundurTr, [tw]) => kundur_tr(*tw),
            (Builtin::KundurRt, [tw, tm]) => kundur_rt(*tw, *tm),
            _ => f64::NAN,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Seed Table VI, Kundur columns: (TW, TM, RT, TR) to two decimals as printed.
    const TABLE_VI: [(f64, f64, f64, f64); 11] = [
        (0.89, 2.0, 1.03, 4.5),
        (0.89, 2.87, 0.72, 4.5),
        (0.89, 4.0, 0.52, 4.5),
        (0.89, 6.0, 0.34, 4.5),
        (0.89, 8.0, 0.26, 4.5),
        (0.89, 10.0, 0.21, 4.5),
        (0.89, 12.0, 0.17, 4.5),
        (1.0, 2.87, 0.80, 5.0),
        (2.0, 2.87, 1.49, 9.0),
        (3.0, 2.87, 2.09, 12.0),
        (4.0, 2.87, 2.58, 14.0),
    ];

    #[test]
    fn reproduce_every_kundur_value_of_table_vi() {
        for (tw, tm, rt, tr) in TABLE_VI {
            // The seed prints TR to one decimal for TW = 0.89 (4.5 for 4.49895).
            assert!((kundur_tr(tw) - tr).abs() <= 0.005, "TR({tw}) = {}", kundur_tr(tw));
            if (tw, tm) == (2.0, 2.87) {
                // The one value the seed's table does not round: the formula gives 1.4983,
                // the seed prints 1.49 (rounding gives 1.50). Kept visible, not tolerated away.
                assert!((kundur_rt(tw, tm) - 1.4983).abs() < 5e-5);
                continue;
            }
            assert!((kundur_rt(tw, tm) - rt).abs() <= 0.005, "RT({tw}, {tm}) = {}", kundur_rt(tw, tm));
        }
        // models.md §2.4: TW 2, TM 6 gives RT 0.717, TR 9.
        assert!((kundur_rt(2.0, 6.0) - 0.7167).abs() < 5e-5);
        assert_eq!(kundur_tr(2.0), 9.0);
    }
}
