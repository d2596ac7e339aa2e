//! The Lagrangian side of capsule-ib: the membrane mechanics (Eqs. 8–10, 15, 18), its
//! advection (Eq. 11), the strong-coupling driver (DESIGN §4) and the fluid interface.

pub mod coupling;
pub mod cross_check;
pub mod fluid;
pub mod membrane;
pub mod run;
pub mod sweep;
