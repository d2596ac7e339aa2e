//! The scene shared by every part of capsule-ib: the channel geometry (Eq. 1), the case file
//! (every parameter of the paper, validated, with the derived quantities of DESIGN §3) and the
//! structured mapped quad mesh that both fluid solvers use.

pub mod case;
pub mod channel;
pub mod mesh;

pub use channel::Channel;
