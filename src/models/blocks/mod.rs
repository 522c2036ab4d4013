//! Control blocks several models share, none a model of its own: a signal's side of two
//! breakpoints as a hybrid mode (`breakpoints`), a stabiliser's output cutoff by terminal
//! voltage (`cutoff`), the PSS2A/PSS2B path with its ramp-tracking filter (`ramp_tracking`) and
//! a stabiliser's input codes (`input_code`), a governor's rate- and position-limited gate
//! (`gate`).

pub mod breakpoints;
pub mod cutoff;
pub mod gate;
pub mod input_code;
pub mod ramp_tracking;
