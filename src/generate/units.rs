//! The units of a synthetic grid: three kinds, each a machine, an SEXS exciter and a governor
//! with typical data (the validated PSS/E benchmark cases and the São Miguel grid's units
//! give the forms), time constants and inertia drawn within ±10 % so that no two units are
//! alike.
//!
//! | kind | share | machine | governor | H (s) |
//! |---|---|---|---|---|
//! | steam | 55 % (and the slack) | GENROU | TGOV1 (R 5 %, reheat T2/T3 2.1/7 s) | 4–6, larger units higher |
//! | hydro | 30 % | GENSAL | HYGOV (R 5 %, r 0.5, Tr 6 s, Tw 1.2–1.8 s) | 2.5–4 |
//! | diesel | 15 % | GENSAL | DEGOV1 (droop 5 % on the electrical power, dead time 40 ms) | 1.5–2.5 |
//!
//! This is the one source file outside the models that names them: the blocks are built by
//! parameter name from each model's declaration, so a parameter left out or misspelt is a
//! test failure here, not a wrong file.

use super::layout::{Rng, round};
use crate::models::registry;
use crate::models::spec::{Kind, ModelSpec};

/// What drives a unit.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum UnitKind {
    Steam,
    Hydro,
    Diesel,
}

impl UnitKind {
    /// Every kind, in the table's order.
    pub const ALL: [UnitKind; 3] = [UnitKind::Steam, UnitKind::Hydro, UnitKind::Diesel];

    /// A kind in the shares of the table above.
    pub fn draw(rng: &mut Rng) -> Self {
        let u = rng.unit();
        if u < 0.55 {
            UnitKind::Steam
        } else if u < 0.85 {
            UnitKind::Hydro
        } else {
            UnitKind::Diesel
        }
    }

    /// In words, for the generator's comment.
    pub fn describe(self) -> &'static str {
        match self {
            UnitKind::Steam => "steam unit: GENROU, SEXS, TGOV1",
            UnitKind::Hydro => "hydro unit: GENSAL, SEXS, HYGOV",
            UnitKind::Diesel => "diesel unit: GENSAL, SEXS, DEGOV1",
        }
    }
}

/// One block: its kind, the model's declaration and the values in the declaration's order.
#[derive(Debug, Clone)]
pub struct Block {
    pub kind: Kind,
    pub spec: &'static ModelSpec,
    pub values: Vec<f64>,
}

/// A unit's blocks and its source reactance (the machine's X''d, pu on its rating).
#[derive(Debug, Clone)]
pub struct Blocks {
    pub blocks: Vec<Block>,
    pub xs: f64,
}

/// A block of `model` from `(name, value)` pairs, in the declaration's order, its CONs only (no
/// optional extension). A parameter the pairs do not give is NaN, which the module's own check
/// refuses.
fn block(model: &str, pairs: &[(&str, f64)]) -> Option<Block> {
    let spec = registry::by_name(model)?;
    let values = spec
        .dyr_params()
        .iter()
        .map(|p| pairs.iter().find(|(n, _)| p.is_called(n)).map_or(f64::NAN, |(_, v)| *v))
        .collect();
    Some(Block { kind: spec.kind, spec, values })
}

/// `x` within ±10 %, rounded to three significant decimals of its own size.
fn jitter(rng: &mut Rng, x: f64) -> f64 {
    round(x * rng.uniform(0.9, 1.1), 3)
}

/// The blocks of a unit of `kind` rated `rating` MVA.
pub fn blocks(kind: UnitKind, rating: f64, rng: &mut Rng) -> Blocks {
    let exciter =
        block("sexs", &[("TA_TB", 0.1), ("TB", 10.0), ("K", 100.0), ("TE", 0.1), ("EMIN", 0.0), ("EMAX", 6.0)]);
    let (machine, governor, xs) = match kind {
        UnitKind::Steam => steam(rating, rng),
        UnitKind::Hydro => hydro(rng),
        UnitKind::Diesel => diesel(rng),
    };
    Blocks { blocks: [machine, exciter, governor].into_iter().flatten().collect(), xs }
}

/// GENROU and TGOV1; H from 4 s at 100 MVA up to 6 s at 1 000 MVA and above.
fn steam(rating: f64, rng: &mut Rng) -> (Option<Block>, Option<Block>, f64) {
    let h = round((4.0 + 2.0 * (rating / 100.0).log10()).clamp(4.0, 6.0) * rng.uniform(0.9, 1.1), 3);
    let xs = 0.25;
    let machine = block(
        "genrou",
        &[
            ("Tdo'", jitter(rng, 7.0)),
            ("Tdo''", 0.03),
            ("Tqo'", jitter(rng, 0.75)),
            ("Tqo''", 0.05),
            ("H", h),
            ("D", 0.0),
            ("Xd", 1.8),
            ("Xq", 1.7),
            ("Xd'", 0.3),
            ("Xq'", 0.55),
            ("Xd''", xs),
            ("Xl", 0.15),
            ("S10", 0.1),
            ("S12", 0.4),
        ],
    );
    let governor = block(
        "tgov1",
        &[
            ("R", 0.05),
            ("T1", jitter(rng, 0.5)),
            ("VMAX", 1.0),
            ("VMIN", 0.0),
            ("T2", jitter(rng, 2.1)),
            ("T3", jitter(rng, 7.0)),
            ("Dt", 0.0),
        ],
    );
    (machine, governor, xs)
}

/// GENSAL and HYGOV.
fn hydro(rng: &mut Rng) -> (Option<Block>, Option<Block>, f64) {
    let xs = 0.2;
    let machine = block(
        "gensal",
        &[
            ("Tdo'", jitter(rng, 5.0)),
            ("Tdo''", 0.05),
            ("Tqo''", 0.08),
            ("H", round(rng.uniform(2.5, 4.0), 3)),
            ("D", 0.0),
            ("Xd", 1.1),
            ("Xq", 0.7),
            ("Xd'", 0.3),
            ("Xd''", xs),
            ("Xl", 0.12),
            ("S10", 0.1),
            ("S12", 0.3),
        ],
    );
    let governor = block(
        "hygov",
        &[
            ("R", 0.05),
            ("r", 0.5),
            ("Tr", jitter(rng, 6.0)),
            ("Tf", 0.05),
            ("Tg", 0.5),
            ("VELM", 0.2),
            ("Gmax", 1.0),
            ("Gmin", 0.0),
            ("Tw", round(rng.uniform(1.2, 1.8), 3)),
            ("At", 1.15),
            ("Dturb", 0.5),
            ("qNL", 0.08),
        ],
    );
    (machine, governor, xs)
}

/// GENSAL and DEGOV1 (droop on the electrical power, a 40 ms dead time).
fn diesel(rng: &mut Rng) -> (Option<Block>, Option<Block>, f64) {
    let xs = 0.17;
    let machine = block(
        "gensal",
        &[
            ("Tdo'", jitter(rng, 4.5)),
            ("Tdo''", 0.04),
            ("Tqo''", 0.07),
            ("H", round(rng.uniform(1.5, 2.5), 3)),
            ("D", 0.0),
            ("Xd", 2.0),
            ("Xq", 1.0),
            ("Xd'", 0.27),
            ("Xd''", xs),
            ("Xl", 0.12),
            ("S10", 0.1),
            ("S12", 0.35),
        ],
    );
    let governor = block(
        "degov1",
        &[
            ("M", 1.0),
            ("T1", 0.1),
            ("T2", 0.05),
            ("T3", 0.2),
            ("K", 8.0),
            ("T4", 1.0),
            ("T5", 0.1),
            ("T6", 0.1),
            ("TD", 0.04),
            ("TMAX", 1.0),
            ("TMIN", 0.0),
            ("DROOP", 0.05),
            ("TE", jitter(rng, 0.2)),
        ],
    );
    (machine, governor, xs)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_block_names_every_parameter_of_its_model() {
        let mut rng = Rng::new(3);
        for kind in [UnitKind::Steam, UnitKind::Hydro, UnitKind::Diesel] {
            let b = blocks(kind, 150.0, &mut rng);
            assert_eq!(b.blocks.len(), 3, "{kind:?}: machine, exciter, governor");
            for blk in &b.blocks {
                for (p, v) in blk.spec.params.iter().zip(&blk.values) {
                    assert!(v.is_finite(), "{kind:?}: {} has no {}", blk.spec.name, p.name);
                }
            }
            assert_eq!(
                b.blocks.iter().map(|x| x.kind).collect::<Vec<_>>(),
                [Kind::Machine, Kind::Exciter, Kind::Governor]
            );
        }
    }
}
