//! Shared generators (re-exported from the library so the runner and the campaign use the same ones).
#![allow(unused_imports)]
pub use qsr_sched::generators::instances::*;
