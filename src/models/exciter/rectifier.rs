//! The rectifier regulation `FEX(I_N)` of an exciter fed through a rectifier (reference
//! models.md §5.3; IEEE 421.5 annex D): the output `VE·FEX(KC·ifd/VE)` as a function of the
//! source voltage `VE` and the commutating load `KC·ifd`, in five branches that are hybrid
//! modes, each written without division by `VE`; and its inverse for the initialisation.

use crate::models::{Scalar, c};

/// Branch of the rectifier regulation `FEX(I_N)` (models.md §5.3), `I_N = KC·ifd/VE`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Fex {
    /// `I_N ≤ 0`: `FEX = 1`, `Efd = VE`.
    NoLoad,
    /// `0 < I_N ≤ 0.433`: `FEX = 1 − 0.577·I_N`, `Efd = VE − 0.577·KC·ifd`.
    Mode1,
    /// `0.433 < I_N < 0.75`: `FEX = √(0.75 − I_N²)`, `Efd = √(0.75·VE² − (KC·ifd)²)`.
    Mode2,
    /// `0.75 ≤ I_N ≤ 1`: `FEX = 1.732(1 − I_N)`, `Efd = 1.732(VE − KC·ifd)`.
    Mode3,
    /// `I_N > 1` (includes `VE → 0` under load): `FEX = 0`, `Efd = 0`.
    Blocked,
}

impl Fex {
    pub const ALL: [Fex; 5] = [Fex::NoLoad, Fex::Mode1, Fex::Mode2, Fex::Mode3, Fex::Blocked];

    pub fn index(self) -> usize {
        self as usize
    }

    /// The branch one step down (guard 6) or up (guard 7) in `I_N`.
    #[must_use]
    pub fn step(self, up: bool) -> Fex {
        let i = self.index();
        let j = if up { (i + 1).min(4) } else { i.saturating_sub(1) };
        Fex::ALL[j]
    }

    /// `Efd = VE·FEX(q/VE)` with `q = KC·ifd`, each branch multiplied out so that nothing
    /// divides by `VE` (models.md §5.3 eq. 9, and the compound-source VB of §5). In `Mode2` the radicand is ≥ 0.1875·VE² inside the branch; a
    /// negative one (only off the branch, in a Newton iterate) gives 0, continuous with the
    /// radicand's zero, instead of NaN.
    #[inline]
    pub fn efd<T: Scalar>(self, ve: T, q: T) -> T {
        match self {
            Fex::NoLoad => ve,
            Fex::Mode1 => ve - q * 0.577,
            Fex::Mode2 => {
                let s = ve * ve * 0.75 - q * q;
                if s.re() > 0.0 { s.sqrt() } else { c(0.0) }
            }
            Fex::Mode3 => (ve - q) * 1.732,
            Fex::Blocked => c(0.0),
        }
    }

    /// Guards `[down, up]`: the branch conditions on `I_N` multiplied by `VE ≥ 0`; positive
    /// while the branch holds. `KC = 0` (`q ≡ 0`) never leaves `NoLoad`.
    pub fn guards(self, ve: f64, q: f64) -> [f64; 2] {
        let inf = f64::INFINITY;
        match self {
            Fex::NoLoad => [inf, -q],
            Fex::Mode1 => [q, 0.433 * ve - q],
            Fex::Mode2 => [q - 0.433 * ve, 0.75 * ve - q],
            Fex::Mode3 => [q - 0.75 * ve, ve - q],
            Fex::Blocked => [q - ve, inf],
        }
    }

    /// The branch at `I_N = q/VE` (an initialisation: a run follows the guards).
    pub fn at(ve: f64, q: f64) -> Fex {
        if q <= 0.0 {
            return Fex::NoLoad;
        }
        match q / ve {
            i if i <= 0.433 => Fex::Mode1,
            i if i < 0.75 => Fex::Mode2,
            i if i <= 1.0 => Fex::Mode3,
            _ => Fex::Blocked,
        }
    }

    /// The `I_N` range of the branch, for logs.
    pub fn name(self) -> &'static str {
        FEX_NAMES[self.index()]
    }
}

pub const FEX_NAMES: [&str; 5] = ["I_N ≤ 0", "0 < I_N ≤ 0.433", "0.433 < I_N < 0.75", "0.75 ≤ I_N ≤ 1", "I_N > 1"];

/// `VE0` and the `FEX` branch that give `Efd0` with `q = KC·Ifd0`: the inverse of eq. 9 branch
/// by branch (models.md §5.3, "Initialisation"), the first branch whose `I_N` lies in its
/// range. PSS/E's rounded constants leave two narrow gaps of `Efd` that no branch reaches
/// exactly (`Efd0/q ∈ (1.73214, 1.73247)` at 0.433, a relative 3·10⁻⁵ band at 0.75); there the
/// branch whose `I_N` misses its range by the least is taken, its formula extended (zero
/// residuals; its guard is then slightly negative, so the solver moves to the neighbouring
/// branch at `t = 0`, an `Efd` step below 1.5·10⁻⁴·VE).
pub fn invert_fex(efd0: f64, q: f64) -> (f64, Fex) {
    if q <= 0.0 {
        return (efd0, Fex::NoLoad);
    }
    let candidates = [
        (Fex::Mode1, efd0 + 0.577 * q, 0.0, 0.433),
        (Fex::Mode2, ((efd0 * efd0 + q * q) / 0.75).sqrt(), 0.433, 0.75),
        (Fex::Mode3, efd0 / 1.732 + q, 0.75, 1.0),
    ];
    let miss = |ve: f64, lo: f64, hi: f64| {
        let i_n = q / ve;
        (lo - i_n).max(i_n - hi).max(0.0)
    };
    let mut best = (efd0 + 0.577 * q, Fex::Mode1, f64::INFINITY);
    for (fex, ve, lo, hi) in candidates {
        let m = miss(ve, lo, hi);
        if m < best.2 {
            best = (ve, fex, m);
        }
    }
    (best.0, best.1)
}
