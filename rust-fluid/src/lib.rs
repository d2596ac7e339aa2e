//! The pure-Rust FEM fluid solver of capsule-ib (Q2–P1disc and Taylor–Hood on the mapped quad mesh).
