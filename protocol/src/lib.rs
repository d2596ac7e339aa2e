//! The capsule-ib wire protocol between the membrane (Rust) and the fluid (FEniCSx).
