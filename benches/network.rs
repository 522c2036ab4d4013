//! Benchmarks of network studies (docs/performance.md): the PSS/E benchmark cases, compile
//! (power flow, initialisation) and integration; the study is parsed and checked once, outside
//! the timed loop. One thread. The ANDES cases are timed by validation/andes/compare.py.

use freqstudy::ir::Ir;
use freqstudy::study;
use std::path::Path;

fn main() {
    divan::main();
}

fn load(path: &str) -> Ir {
    let c = study::check(Path::new(path));
    c.ir.unwrap_or_else(|| panic!("{path} does not check"))
}

fn run_first_case(path: &str, b: divan::Bencher) {
    let ir = load(path);
    let st = &ir.studies[0];
    let case = &st.cases[0];
    b.bench(|| study::run_case(st, divan::black_box(case)).map_or(0, |o| o.trace.len()));
}

/// GENROU + ESAC1A + TGOV1 against an infinite bus, line trip: 20 s at 5 ms.
#[divan::bench]
fn psse_tgov1(b: divan::Bencher) {
    run_first_case("scenarios/validation/psse_tgov1.study", b);
}

/// GENROU + SEXS + HYGOV against an infinite bus, line trip: 20 s at 5 ms.
#[divan::bench]
fn psse_hygov(b: divan::Bencher) {
    run_first_case("scenarios/validation/psse_hygov.study", b);
}

/// The four-bus island example (hydro + HYGOV, two diesels + DEGOV1, two pump motors, a wind
/// park, a four-stage UFLS relay), diesel trip, case A (shedding on): 50 s at 5 ms.
#[divan::bench]
fn island_4bus(b: divan::Bencher) {
    run_first_case("scenarios/examples/island_4bus.study", b);
}

/// The São Miguel grid (48 buses, 15 machines, 21 five-stage relays), the seed's V.B1: Pico
/// Vermelho trip in Summer Peak, case A (HYGOV, shedding on): 55 s at 5 ms.
#[divan::bench(sample_count = 3)]
fn sao_miguel_v_b1(b: divan::Bencher) {
    run_first_case("scenarios/sao-miguel/v_b1.study", b);
}

/// GENCLS against an infinite bus through two lines, one lost: PSS/E Test01.
#[divan::bench]
fn psse_test01(b: divan::Bencher) {
    run_first_case("scenarios/validation/psse_test01.study", b);
}
