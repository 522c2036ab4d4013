//! Unit conversions of PSS/E transformer data into the study language's transformer
//! (docs/language.md, "Networks"; models.md §10.1): an ideal transformer `t:1` (t = τ∠φ) at the
//! from bus, the series impedance between it and the to bus, the magnetising admittance at the
//! from bus.
//!
//! PSS/E's two-winding model is `bus I — t1:1 — Z — 1:t2 — bus J` with `t1`, `t2` the winding
//! ratios in pu of the bus base voltages and `Z` the impedance between the windings, in pu on
//! the system base (CZ = 1; CZ = 2 and 3 are converted to it by the MVA ratio: the winding
//! voltage base is the one the ratios already refer to). Moving `t2` to the from side gives
//! `t = t1/t2` and a series impedance `Z·t2²` referred to bus J. The study writes r and x in pu
//! on the transformer's rating `S = SBASE1-2`: `r + jx = Z·t2²·S/SBASE`.
//!
//! A three-winding transformer is three windings `bus k — tk:1 — Zk — star` with the star
//! impedances `Z1 = (Z12 + Z31 − Z23)/2` and so on (the pairs on the system base), and the
//! magnetising admittance at winding 1.

/// Winding ratio in pu of the bus base voltage, from WINDV by the CW code (1: already in pu of
/// the bus base; 2: WINDV in kV; 3: WINDV in pu of the nominal winding voltage NOMV, which is
/// the bus base when 0). `None` when the bus base voltage needed is not positive.
pub(crate) fn winding_ratio(cw: i64, windv: f64, nomv: f64, bus_kv: f64) -> Option<f64> {
    match cw {
        1 => Some(windv),
        2 => (bus_kv > 0.0).then(|| windv / bus_kv),
        _ => {
            if nomv == 0.0 {
                Some(windv)
            } else {
                (bus_kv > 0.0).then(|| windv * nomv / bus_kv)
            }
        }
    }
}

/// An impedance between two windings in pu on the system base `sbase`, from R, X and the
/// winding pair's base `sbase_w` by the CZ code (1: pu on the system base; 2: pu on `sbase_w`;
/// 3: R is the load loss in W, X the impedance magnitude in pu on `sbase_w`). The flag is set
/// when CZ = 3 gives |Z| < R (X is then taken as 0).
pub(crate) fn pair_impedance(cz: i64, r: f64, x: f64, sbase_w: f64, sbase: f64) -> (f64, f64, bool) {
    match cz {
        1 => (r, x, false),
        2 => (r * sbase / sbase_w, x * sbase / sbase_w, false),
        _ => {
            // Load loss at rated current: P = R·I², I = 1 pu on sbase_w, so R = P / sbase_w.
            let r_w = r / 1e6 / sbase_w;
            let sq = x * x - r_w * r_w;
            let x_w = sq.max(0.0).sqrt() * x.signum();
            (r_w * sbase / sbase_w, x_w * sbase / sbase_w, sq < 0.0)
        }
    }
}

/// Magnetising admittance `(g, b)` at winding 1's bus, in pu on the system base, by the CM
/// code (1: MAG1, MAG2 as written; 2: MAG1 the no-load loss in W, MAG2 the exciting current in
/// pu on SBASE1-2 at the nominal voltage NOMV1, b then inductive, negative). The no-load data
/// refer to NOMV1; the bus base voltage differs from it by `(bus_kv/NOMV1)²` in admittance.
pub(crate) fn magnetising(
    cm: i64,
    mag1: f64,
    mag2: f64,
    sbase12: f64,
    sbase: f64,
    nomv1: f64,
    bus_kv1: f64,
) -> (f64, f64) {
    if cm == 1 {
        return (mag1, mag2);
    }
    let k = if nomv1 > 0.0 && bus_kv1 > 0.0 { (bus_kv1 / nomv1).powi(2) } else { 1.0 };
    let g = mag1 / 1e6 / sbase * k;
    let y = mag2 * sbase12 / sbase * k;
    let b = -(y * y - g * g).max(0.0).sqrt();
    (g, b)
}

/// One two-winding transformer of the study language.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Xfmr {
    /// Rating, the base of r and x (MVA).
    pub rating: f64,
    /// Series resistance, pu on `rating`.
    pub r: f64,
    /// Series reactance, pu on `rating`.
    pub x: f64,
    /// Off-nominal ratio at the from side, pu of the bus base voltages.
    pub tap: f64,
    /// Phase shift (deg), positive when the from side leads.
    pub shift: f64,
    /// Magnetising conductance at the from bus, pu on the system base.
    pub gm: f64,
    /// Magnetising susceptance at the from bus, pu on the system base.
    pub bm: f64,
}

/// PSS/E data of one winding with its bus base voltage.
#[derive(Debug, Clone, Copy)]
pub(crate) struct WindingIn {
    pub windv: f64,
    pub nomv: f64,
    pub ang: f64,
    pub bus_kv: f64,
}

/// What cannot be converted.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum XfmrError {
    /// Winding `n` (1-based) needs its bus base voltage (CW = 2 or 3) and the bus has none.
    NoBaseVoltage(usize),
}

/// The codes and data of a transformer record, converted.
pub(crate) struct XfmrIn<'a> {
    pub cw: i64,
    pub cz: i64,
    pub cm: i64,
    pub mag1: f64,
    pub mag2: f64,
    /// (R, X, SBASE) of the pairs 1-2, 2-3, 3-1.
    pub z: &'a [(f64, f64, f64)],
    pub windings: &'a [WindingIn],
    pub sbase: f64,
}

fn ratio(x: &XfmrIn<'_>, k: usize) -> Result<f64, XfmrError> {
    let w = &x.windings[k];
    // CW = 2 with WINDV left out: the bus base voltage, i.e. ratio 1.
    let windv = if w.windv.is_nan() { w.bus_kv } else { w.windv };
    winding_ratio(x.cw, windv, w.nomv, w.bus_kv).ok_or(XfmrError::NoBaseVoltage(k + 1))
}

fn base(s: f64, sbase: f64) -> f64 {
    if s > 0.0 { s } else { sbase }
}

/// Converts a two-winding transformer. The flag reports CZ = 3 data with |Z| < R.
pub(crate) fn two_winding(x: &XfmrIn<'_>) -> Result<(Xfmr, bool), XfmrError> {
    let t1 = ratio(x, 0)?;
    let t2 = ratio(x, 1)?;
    let (r12, x12, s12) = x.z[0];
    let s12 = base(s12, x.sbase);
    let (r, xx, bad) = pair_impedance(x.cz, r12, x12, s12, x.sbase);
    let to_rating = t2 * t2 * s12 / x.sbase;
    let (gm, bm) = magnetising(x.cm, x.mag1, x.mag2, s12, x.sbase, x.windings[0].nomv, x.windings[0].bus_kv);
    let xf = Xfmr { rating: s12, r: r * to_rating, x: xx * to_rating, tap: t1 / t2, shift: x.windings[0].ang, gm, bm };
    Ok((xf, bad))
}

/// Converts a three-winding transformer into its three windings (bus k → star).
pub(crate) fn three_winding(x: &XfmrIn<'_>) -> Result<([Xfmr; 3], bool), XfmrError> {
    let mut pairs = [(0.0, 0.0); 3];
    let mut bad = false;
    let mut bases = [0.0; 3];
    for k in 0..3 {
        let (r, xx, s) = x.z[k];
        bases[k] = base(s, x.sbase);
        let (rs, xs, b) = pair_impedance(x.cz, r, xx, bases[k], x.sbase);
        pairs[k] = (rs, xs);
        bad |= b;
    }
    let [(r12, x12), (r23, x23), (r31, x31)] = pairs;
    let star = [
        ((r12 + r31 - r23) / 2.0, (x12 + x31 - x23) / 2.0),
        ((r12 + r23 - r31) / 2.0, (x12 + x23 - x31) / 2.0),
        ((r23 + r31 - r12) / 2.0, (x23 + x31 - x12) / 2.0),
    ];
    // Winding k's rating: the larger base of the two pairs it belongs to.
    let ratings = [bases[0].max(bases[2]), bases[0].max(bases[1]), bases[1].max(bases[2])];
    let (gm, bm) = magnetising(x.cm, x.mag1, x.mag2, bases[0], x.sbase, x.windings[0].nomv, x.windings[0].bus_kv);
    let mut out = [Xfmr { rating: 0.0, r: 0.0, x: 0.0, tap: 1.0, shift: 0.0, gm: 0.0, bm: 0.0 }; 3];
    for k in 0..3 {
        let t = ratio(x, k)?;
        let s = ratings[k] / x.sbase;
        out[k] = Xfmr {
            rating: ratings[k],
            r: star[k].0 * s,
            x: star[k].1 * s,
            tap: t,
            shift: x.windings[k].ang,
            gm: if k == 0 { gm } else { 0.0 },
            bm: if k == 0 { bm } else { 0.0 },
        };
    }
    Ok((out, bad))
}
