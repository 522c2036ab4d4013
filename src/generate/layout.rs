//! The synthetic grid as plain data: buses on a lattice, the lines that mesh them, the loads
//! and the units, all drawn from one seeded generator so that a seed gives one grid.
//!
//! * **Buses** `0..n` sit on a lattice `width = ⌈√n⌉` wide, row by row.
//! * **Lines**: a random spanning tree of the lattice's edges (Kruskal on a shuffled edge list),
//!   so the grid is one island; every other lattice edge with probability [`EXTRA_EDGE`]; and
//!   `n / CHORD_EVERY` chords from a bus to one up to two rows further on (a few columns to
//!   either side), the longer ties of a real grid. A lattice edge is 10–40 km long, a chord as
//!   long as the lattice steps it spans.
//! * **Units**: the buses are cut into `max(3, round(n/5))` consecutive blocks (a block is a
//!   few neighbouring buses of a row) and one bus near the middle of each has a unit; the
//!   others have a load. The slack is the unit with the most lines.
//! * **Loads** 5–30 MW at a power factor of 0.90–0.98.
//! * **Regions**: each bus belongs to one unit's region, grown from all units at once one bus
//!   each in turn along the lines, so that regions are connected and of about one size.
//! * **Dispatch**: each unit carries the load of its region; its rating leaves it loaded to a
//!   drawn fraction between `f − 0.15` and `f`, `f = min(0.75, 1 − 1.3/units)`, so that after
//!   the loss of the largest unit the others' governors can take up its power.

use super::units::{self, Blocks, UnitKind};

/// The probability that a lattice edge outside the spanning tree is a line.
pub const EXTRA_EDGE: f64 = 0.5;
/// One chord per this many buses.
pub const CHORD_EVERY: usize = 20;
/// A load's active power is drawn in this range, MW.
pub const LOAD_MW: (f64, f64) = (5.0, 30.0);
/// A lattice edge's length is drawn in this range, km.
pub const LINE_KM: (f64, f64) = (10.0, 40.0);
/// Every unit's voltage set-point, pu: one value, as set-points that differ between units a
/// few kilometres apart on a stiff grid drive reactive power around it.
pub const VOLTAGE: f64 = 1.02;
/// The least a unit is dispatched, MW.
pub const MIN_UNIT_MW: f64 = 10.0;
/// The side of a tile of the first power flow's islands, in buses.
pub const TILE: usize = 10;
/// Buses per unit, on average.
pub const BUSES_PER_UNIT: usize = 5;
/// The fewest units a grid has.
pub const MIN_UNITS: usize = 3;

/// SplitMix64 (Steele, Lea and Flood, 2014): a tiny generator whose stream is fixed by its
/// definition, so a seed gives the same grid on every machine and in every version.
#[derive(Debug, Clone)]
pub struct Rng(u64);

impl Rng {
    /// The generator for `seed`.
    pub fn new(seed: u64) -> Self {
        Rng(seed)
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in `[0, 1)` (53 bits).
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in `[lo, hi)`.
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }

    /// Uniform in `0..n` (`n > 0`).
    pub fn below(&mut self, n: usize) -> usize {
        ((u128::from(self.next_u64() >> 11) * n as u128) >> 53) as usize
    }
}

/// `x` rounded to `digits` decimals, so that what is written reads back as what was meant.
pub fn round(x: f64, digits: i32) -> f64 {
    let k = 10f64.powi(digits);
    (x * k).round() / k
}

/// A line between two buses (indices from 0, `from < to`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Line {
    pub from: usize,
    pub to: usize,
    /// Length, km.
    pub km: f64,
}

/// A constant-power load, MW and Mvar.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Load {
    pub bus: usize,
    pub p: f64,
    pub q: f64,
}

/// A generating unit.
#[derive(Debug, Clone)]
pub struct Unit {
    pub bus: usize,
    pub kind: UnitKind,
    /// MVA.
    pub rating: f64,
    /// The load of its region, MW: its dispatch before the losses.
    pub p: f64,
    /// Voltage set-point, pu.
    pub v: f64,
    /// Its machine, exciter and governor.
    pub blocks: Blocks,
}

/// The grid.
#[derive(Debug, Clone)]
pub struct Plan {
    pub buses: usize,
    pub width: usize,
    pub lines: Vec<Line>,
    pub loads: Vec<Load>,
    pub units: Vec<Unit>,
    /// The slack: the unit with the most lines.
    pub slack: usize,
    /// The unit that trips in the study: the largest other than the slack.
    pub trip: usize,
    /// The islands of the first power flows.
    pub islands: Islands,
}

/// Draws the grid of `buses` buses (at least [`MIN_UNITS`] + 1) for `seed`.
pub fn plan(buses: usize, seed: u64) -> Plan {
    let mut rng = Rng::new(seed);
    let width = (buses as f64).sqrt().ceil() as usize;
    let lines = lines(buses, width, &mut rng);
    let n_units = MIN_UNITS.max((buses + BUSES_PER_UNIT / 2) / BUSES_PER_UNIT);
    // One unit near the middle of each block, so that no load is many lines from a unit.
    let unit_buses: Vec<usize> = (0..n_units)
        .map(|u| {
            let (start, end) = (u * buses / n_units, (u + 1) * buses / n_units);
            (start + (end - start) / 2 + rng.below(3)).saturating_sub(1).clamp(start, end - 1)
        })
        .collect();
    let mut is_unit = vec![false; buses];
    for &b in &unit_buses {
        is_unit[b] = true;
    }
    let mut loads = Vec::new();
    for bus in (0..buses).filter(|&b| !is_unit[b]) {
        let p = round(rng.uniform(LOAD_MW.0, LOAD_MW.1), 1);
        let pf = rng.uniform(0.90, 0.98);
        let q = round(p * (1.0 / (pf * pf) - 1.0).sqrt(), 1);
        loads.push(Load { bus, p, q });
    }
    let mut islands = tiles(buses, width, &lines, &unit_buses);
    // A unit's load: its region's within its island, so that each island's units carry its
    // load; at least MIN_UNIT_MW, so that no unit idles.
    let kept: Vec<Line> = lines.iter().zip(&islands.line_on).filter(|(_, on)| **on).map(|(l, _)| *l).collect();
    let region = regions(buses, &kept, &unit_buses);
    let mut region_load = vec![0.0; n_units];
    for l in &loads {
        region_load[region[l.bus]] += l.p;
    }
    for p in &mut region_load {
        *p = round(p.max(MIN_UNIT_MW), 1);
    }
    // The slack: the unit with the largest load (of those, the one with the most lines), so
    // that what it takes up is small beside it and has many ways out.
    let mut degree = vec![0usize; buses];
    for l in &lines {
        degree[l.from] += 1;
        degree[l.to] += 1;
    }
    let slack = (0..n_units)
        .max_by(|&a, &b| {
            region_load[a]
                .total_cmp(&region_load[b])
                .then(degree[unit_buses[a]].cmp(&degree[unit_buses[b]]))
                .then(b.cmp(&a))
        })
        .unwrap_or(0);
    islands.slack[islands.island[slack]] = slack;
    let f_hi = (1.0 - 1.3 / n_units as f64).min(0.75);
    let mut units = Vec::new();
    for (u, &bus) in unit_buses.iter().enumerate() {
        let kind = if u == slack { UnitKind::Steam } else { UnitKind::draw(&mut rng) };
        let loading = rng.uniform(f_hi - 0.15, f_hi);
        let rating = (region_load[u] / loading).ceil().max(10.0);
        let v = VOLTAGE;
        let blocks = units::blocks(kind, rating, &mut rng);
        units.push(Unit { bus, kind, rating, p: region_load[u], v, blocks });
    }
    let trip = (0..units.len())
        .filter(|&u| u != slack)
        .max_by(|&a, &b| units[a].rating.total_cmp(&units[b].rating).then(b.cmp(&a)))
        .unwrap_or(0);
    Plan { buses, width, lines, loads, units, slack, trip, islands }
}

/// Islands for the first power flows, which share out the losses: the lattice cut into tiles
/// of [`TILE`] × [`TILE`] buses, the lines inside a tile kept, and as many others as it takes
/// for every island to hold a unit and a load. A unit carries the load nearest to it in its
/// island.
#[derive(Debug, Clone)]
pub struct Islands {
    /// Each line's state.
    pub line_on: Vec<bool>,
    /// Each unit's island.
    pub island: Vec<usize>,
    /// Each island's slack: the grid's slack in its island, else the island's first unit.
    pub slack: Vec<usize>,
}

/// The islands of [`Islands`] (`unit_buses`: each unit's bus), each island's first unit its
/// slack.
fn tiles(buses: usize, width: usize, lines: &[Line], unit_buses: &[usize]) -> Islands {
    let tile = |b: usize| ((b % width) / TILE, (b / width) / TILE);
    let mut parent: Vec<usize> = (0..buses).collect();
    let mut line_on: Vec<bool> = lines.iter().map(|l| tile(l.from) == tile(l.to)).collect();
    for (l, _) in lines.iter().zip(&line_on).filter(|(_, on)| **on) {
        let (a, b) = (find(&mut parent, l.from), find(&mut parent, l.to));
        parent[a] = b;
    }
    // Whether an island holds a unit, and a load (every other bus has one).
    let mut has = vec![(false, true); buses];
    for &u in unit_buses {
        has[u] = (true, false);
    }
    for b in 0..buses {
        let r = find(&mut parent, b);
        if r != b {
            has[r] = (has[r].0 || has[b].0, has[r].1 || has[b].1);
        }
    }
    let whole = |h: (bool, bool)| h.0 && h.1;
    loop {
        let mut changed = false;
        for (k, l) in lines.iter().enumerate() {
            let (a, b) = (find(&mut parent, l.from), find(&mut parent, l.to));
            if a != b && !(whole(has[a]) && whole(has[b])) {
                parent[a] = b;
                has[b] = (has[b].0 || has[a].0, has[b].1 || has[a].1);
                line_on[k] = true;
                changed = true;
            }
        }
        if !changed {
            break;
        }
    }
    let mut index_of_root = std::collections::HashMap::new();
    let mut slack = Vec::new();
    let mut island = vec![0; unit_buses.len()];
    for (k, &b) in unit_buses.iter().enumerate() {
        let r = find(&mut parent, b);
        island[k] = *index_of_root.entry(r).or_insert_with(|| {
            slack.push(k);
            slack.len() - 1
        });
    }
    Islands { line_on, island, slack }
}

/// Each bus's region: grown from every unit at once, one bus each in turn (a breadth-first
/// search per unit, round robin in unit order), so that regions are connected, hold their
/// unit and are of about one size where the lines allow.
fn regions(buses: usize, lines: &[Line], unit_buses: &[usize]) -> Vec<usize> {
    let mut next: Vec<Vec<usize>> = vec![Vec::new(); buses];
    for l in lines {
        next[l.from].push(l.to);
        next[l.to].push(l.from);
    }
    let mut region = vec![usize::MAX; buses];
    let mut fronts: Vec<std::collections::VecDeque<usize>> = Vec::new();
    for (u, &b) in unit_buses.iter().enumerate() {
        region[b] = u;
        fronts.push(next[b].iter().copied().collect());
    }
    let mut growing = true;
    while growing {
        growing = false;
        for (u, front) in fronts.iter_mut().enumerate() {
            while let Some(b) = front.pop_front() {
                if region[b] == usize::MAX {
                    region[b] = u;
                    front.extend(next[b].iter().copied().filter(|&n| region[n] == usize::MAX));
                    growing = true;
                    break;
                }
            }
        }
    }
    region
}

/// The lattice's edges (right and down neighbours).
fn lattice(buses: usize, width: usize) -> Vec<(usize, usize)> {
    let mut edges = Vec::new();
    for i in 0..buses {
        if (i + 1) % width != 0 && i + 1 < buses {
            edges.push((i, i + 1));
        }
        if i + width < buses {
            edges.push((i, i + width));
        }
    }
    edges
}

fn find(parent: &mut [usize], mut i: usize) -> usize {
    while parent[i] != i {
        parent[i] = parent[parent[i]];
        i = parent[i];
    }
    i
}

fn lines(buses: usize, width: usize, rng: &mut Rng) -> Vec<Line> {
    let mut edges = lattice(buses, width);
    for k in (1..edges.len()).rev() {
        let j = rng.below(k + 1);
        edges.swap(k, j);
    }
    let mut parent: Vec<usize> = (0..buses).collect();
    let mut kept = Vec::new();
    for &(a, b) in &edges {
        let (ra, rb) = (find(&mut parent, a), find(&mut parent, b));
        let in_tree = ra != rb;
        if in_tree {
            parent[ra] = rb;
        }
        // One draw per edge whether or not it is in the tree: the stream does not depend on
        // the order of the union–find's answers.
        let extra = rng.unit() < EXTRA_EDGE;
        if in_tree || extra {
            kept.push((a, b));
        }
    }
    kept.sort_unstable();
    let mut out: Vec<Line> =
        kept.iter().map(|&(from, to)| Line { from, to, km: round(rng.uniform(LINE_KM.0, LINE_KM.1), 1) }).collect();
    for _ in 0..buses / CHORD_EVERY {
        let a = rng.below(buses);
        let rows = 1 + rng.below(2);
        let shift = rng.below(5) as isize - 2;
        let b = (a + rows * width) as isize + shift;
        let Ok(b) = usize::try_from(b) else { continue };
        if b >= buses || b == a {
            continue;
        }
        let (from, to) = (a.min(b), a.max(b));
        if out.iter().any(|l| l.from == from && l.to == to) {
            continue;
        }
        let steps = (from % width).abs_diff(to % width) + (to / width - from / width);
        out.push(Line { from, to, km: round(rng.uniform(LINE_KM.0, LINE_KM.1) * steps as f64, 1) });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splitmix_gives_its_published_stream() {
        // The first outputs for seed 1234567 (the reference C implementation's test vector).
        let mut r = Rng::new(1_234_567);
        assert_eq!(r.next_u64(), 6_457_827_717_110_365_317);
        assert_eq!(r.next_u64(), 3_203_168_211_198_807_973);
        assert_eq!(r.next_u64(), 9_817_491_932_198_370_423);
    }

    #[test]
    fn draws_stay_in_their_ranges() {
        let mut r = Rng::new(7);
        for _ in 0..10_000 {
            let u = r.unit();
            assert!((0.0..1.0).contains(&u));
            assert!(r.below(3) < 3);
        }
    }

    #[test]
    fn the_lines_connect_every_bus() {
        for (n, seed) in [(5, 1), (10, 2), (37, 3), (400, 4)] {
            let width = (n as f64).sqrt().ceil() as usize;
            let lines = lines(n, width, &mut Rng::new(seed));
            let mut parent: Vec<usize> = (0..n).collect();
            for l in &lines {
                assert!(l.from < l.to && l.to < n);
                let (a, b) = (find(&mut parent, l.from), find(&mut parent, l.to));
                parent[a] = b;
            }
            let root = find(&mut parent, 0);
            assert!((0..n).all(|i| find(&mut parent, i) == root), "{n} buses, seed {seed}: not one island");
            assert!(lines.len() >= n - 1);
        }
    }
}
