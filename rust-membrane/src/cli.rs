//! The `capsule` subcommands, one module each.

pub mod run;
