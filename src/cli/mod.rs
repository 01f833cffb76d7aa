//! The command line's parts, under the thin `main`: flags in, library options out
//! ([`args`]); `batch` and `report merge` ([`batch`]); refusals and warnings about a rig before it is written ([`checks`]);
//! pictures of a refused scan ([`pictures`]); `inspect`'s description ([`inspect`]);
//! and what reaches stderr besides errors — progress, warnings, timings and the one
//! summary line ([`ui`]).

pub mod args;
pub mod batch;
pub mod checks;
pub mod inspect;
pub mod pictures;
pub mod ui;
