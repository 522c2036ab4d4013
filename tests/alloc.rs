//! No heap allocation inside the step loop (docs/solver.md, "Per-step work"). A counting
//! allocator, per thread so that other tests do not disturb the count, counts what one
//! integration allocates; the same case integrated twice as long takes twice the steps, and
//! must allocate no more. What setting up a run allocates (buffers sized once, the symbolic
//! analysis, the trace's rows reserved up front) is the same for both lengths, so the
//! difference is what the steps themselves allocate.

use freqstudy::{compile, solver, study};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::path::Path;

struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

fn count() {
    // `try_with`: the thread's counter may be gone while the thread shuts down.
    let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
}

// SAFETY: every call is passed to the system allocator unchanged; counting touches only a
// thread-local `Cell`, which never allocates.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        // SAFETY: the caller's contract is the system allocator's.
        unsafe { System.alloc(layout) }
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        count();
        // SAFETY: as above.
        unsafe { System.alloc_zeroed(layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        // SAFETY: as above.
        unsafe { System.realloc(ptr, layout, new_size) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: as above.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static COUNTING: Counting = Counting;

fn allocations() -> usize {
    ALLOCATIONS.with(Cell::get)
}

/// `(steps, allocations)` of integrating case `case` (`""`: the only one) of the first study
/// in `file` to `end`.
fn integrate(file: &str, case: &str, end: f64) -> (usize, usize) {
    let text = std::fs::read_to_string(file).expect("scenario");
    let (dir, name) = (Path::new(file).parent().expect("a directory"), Path::new(file).file_name().expect("a name"));
    let ir = study::check_str(&name.to_string_lossy(), &text, dir).ir.unwrap_or_else(|| panic!("{file} checks"));
    let st = &ir.studies[0];
    let c =
        st.cases.iter().find(|c| case.is_empty() || c.name == case).unwrap_or_else(|| panic!("{file}: case {case}"));
    let mut compiled = compile::compile(st, c).expect("compiles");
    compiled.options.end = end;
    let before = allocations();
    let out =
        solver::simulate(&mut compiled.dae, &compiled.z0, &compiled.schedule, &compiled.channels, compiled.options)
            .unwrap_or_else(|f| panic!("{file} case {case} runs to {end} s: {f:?}"));
    let spent = allocations() - before;
    assert!(out.trace.t.last().is_some_and(|t| (t - end).abs() < 1e-9), "{file} ran to the end");
    (out.stats.steps, spent)
}

/// The step loop allocates nothing: twice the steps, no more allocations.
fn steps_allocate_nothing(file: &str, case: &str, (end, longer): (f64, f64)) {
    let (steps, short) = integrate(file, case, end);
    let (more_steps, long) = integrate(file, case, longer);
    eprintln!("{file} {case}: {steps} steps {short} allocations, {more_steps} steps {long} allocations");
    assert!(more_steps > steps + 500, "{file}: the longer run takes more steps ({steps} → {more_steps})");
    assert!(long <= short, "{file}: {} more steps allocate {} more times", more_steps - steps, long - short);
}

/// A GENROU unit with ESAC1A and TGOV1 against an infinite bus, a line trip at 1 s: smooth
/// after the event.
#[test]
fn the_steps_of_a_network_case_allocate_nothing() {
    steps_allocate_nothing("scenarios/validation/psse_tgov1.study", "", (10.0, 20.0));
}

/// The São Miguel grid (442 unknowns, DEGOV1 dead times in delay histories, relays, pumps)
/// after the Pico Vermelho trip, once its relays have settled.
#[test]
fn the_steps_of_the_island_grid_allocate_nothing() {
    steps_allocate_nothing("scenarios/sao-miguel/v_b1.study", "A", (30.0, 55.0));
}
