//! What the user typed: the case file (TOML) mirrored field by field, before any check.
//!
//! Every table denies unknown keys, so a typo is an error and never a silently ignored
//! setting. A key with a default is an `Option` here; the defaults and every check live in
//! `case::validate`, which turns a [`CaseFile`] into a validated [`crate::case::Case`].
//! Counts are read as signed integers so that a negative count gets the project's own
//! message (naming the key and the value) rather than a serde type error. The reference of
//! every key, its unit and its default is `docs/CASE_FORMAT.md`.

use crate::case::{
    ContactModel, CouplingScheme, Discretisation, Inertia, InitialFlow, KinkCorrection,
    MembraneLaw, Predictor, Sampling, Spreading, StreamSpline, TimeScheme, ViscousForm,
};
use crate::channel::Domain;
use serde::Deserialize;
use std::path::PathBuf;

/// The whole file.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CaseFile {
    pub name: Option<String>,
    pub channel: Option<ChannelFile>,
    pub mesh: MeshFile,
    pub fluid: FluidFile,
    pub flow: FlowFile,
    /// `[capsule]` (one capsule) or `[[capsule]]` (an array of tables, one per capsule).
    pub capsule: Option<CapsuleTables>,
    /// `[contact]`: the repulsion between membranes and between a membrane and the wall.
    pub contact: Option<ContactFile>,
    pub time: TimeFile,
    #[serde(default)]
    pub coupling: CouplingFile,
    #[serde(default)]
    pub output: OutputFile,
}

/// `[channel]`. Absent: the paper's channel. The cosine wall (Eq. 1, the default profile)
/// needs `hs`, `h0` and `length`; a wall from a file takes `H` from the file.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChannelFile {
    /// m, `Hs`.
    pub hs: Option<f64>,
    /// m, `H0`.
    pub h0: Option<f64>,
    /// m, `L`.
    pub length: Option<f64>,
    pub profile: Option<WallProfile>,
    /// Periods of the cosine over `L`.
    pub throats: Option<i64>,
    /// CSV of `x, H` (m), relative to the case file.
    pub profile_file: Option<PathBuf>,
    /// `"auto"` (default), `"half"` or `"full"`.
    pub domain: Option<Domain>,
}

/// `channel.profile`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum WallProfile {
    /// Eq. 1, repeated `channel.throats` times.
    Cosine,
    /// `channel.profile_file`.
    File,
}

/// `[mesh]`.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeshFile {
    pub nx: i64,
    pub ny: i64,
}

/// `[fluid]`.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FluidFile {
    /// kg/m³.
    pub density: f64,
    /// Pa·s.
    pub viscosity: f64,
    pub discretisation: Option<Discretisation>,
    pub viscous_form: Option<ViscousForm>,
    pub inertia: Option<Inertia>,
    pub time_scheme: Option<TimeScheme>,
}

/// `[flow]`: exactly one of `reynolds` and `mean_velocity`.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FlowFile {
    pub reynolds: Option<f64>,
    /// m/s.
    pub mean_velocity: Option<f64>,
    pub initial: Option<InitialFlow>,
}

/// `[capsule]`: exactly one of `radius_ratio` and `radius`, exactly one of
/// `capillary_number` and `youngs_modulus`.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CapsuleFile {
    pub radius_ratio: Option<f64>,
    /// m.
    pub radius: Option<f64>,
    pub capillary_number: Option<f64>,
    /// Pa.
    pub youngs_modulus: Option<f64>,
    pub poisson_ratio: Option<f64>,
    /// m.
    pub thickness: Option<f64>,
    pub pre_inflation: Option<f64>,
    pub points: Option<i64>,
    /// m.
    pub centre_x: Option<f64>,
    /// m; only 0 (on the axis) until the full channel exists.
    pub centre_y: Option<f64>,
    pub area_correction: Option<bool>,
    pub law: Option<MembraneLaw>,
    pub skalak_c: Option<f64>,
    /// N·m.
    pub bending_modulus: Option<f64>,
}

/// The `capsule` key: one `[capsule]` table or an array of `[[capsule]]` tables. Read with
/// the tables' own deserializer, so an unknown or mistyped key inside keeps toml's message.
#[derive(Clone, Debug)]
pub enum CapsuleTables {
    /// `[capsule]`: keys named `capsule.KEY` in messages.
    One(CapsuleFile),
    /// `[[capsule]]`: keys named `capsule[k].KEY` (k from 1) in messages.
    Many(Vec<CapsuleFile>),
}

impl<'de> Deserialize<'de> for CapsuleTables {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Visitor;
        impl<'de> serde::de::Visitor<'de> for Visitor {
            type Value = CapsuleTables;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a [capsule] table or an array of [[capsule]] tables")
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(
                self,
                map: A,
            ) -> Result<Self::Value, A::Error> {
                CapsuleFile::deserialize(serde::de::value::MapAccessDeserializer::new(map))
                    .map(CapsuleTables::One)
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(
                self,
                seq: A,
            ) -> Result<Self::Value, A::Error> {
                Vec::<CapsuleFile>::deserialize(serde::de::value::SeqAccessDeserializer::new(seq))
                    .map(CapsuleTables::Many)
            }
        }
        d.deserialize_any(Visitor)
    }
}

/// `[contact]`: the short-range repulsion (docs/PHYSICS.md §10). Every key optional.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactFile {
    pub model: Option<ContactModel>,
    /// m.
    pub range: Option<f64>,
    /// N/m².
    pub strength: Option<f64>,
}

/// `[time]`.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TimeFile {
    /// s.
    pub dt: f64,
    /// s.
    pub end: f64,
}

/// `[coupling]`.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CouplingFile {
    pub scheme: Option<CouplingScheme>,
    pub tolerance: Option<f64>,
    pub max_iterations: Option<i64>,
    pub relaxation: Option<f64>,
    pub reuse: Option<i64>,
    pub filter: Option<f64>,
    pub max_retries: Option<i64>,
    pub sampling: Option<Sampling>,
    pub stream_spline: Option<StreamSpline>,
    pub spreading: Option<Spreading>,
    pub kink_correction: Option<KinkCorrection>,
    pub predictor: Option<Predictor>,
}

/// `[output]`.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputFile {
    pub dir: Option<PathBuf>,
    pub fields_every: Option<i64>,
    pub fields_at: Option<Vec<f64>>,
    pub snapshots_every: Option<i64>,
    pub checkpoint_every: Option<i64>,
}
