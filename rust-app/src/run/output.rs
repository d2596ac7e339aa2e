//! The files of a run directory (docs/ARCHITECTURE.md, "Run directory") except the summary:
//! `timeseries.csv` (one row per accepted step, flushed each step), `coupling_log.csv` (one row
//! per coupling iteration, rejected attempts included), and the membrane snapshots
//! `membrane/membrane_NNNNNN.csv` and `.vtk` (legacy VTK polyline).
//!
//! Snapshot tension is per node: the mean of the node's two segments' tensions (the one
//! segment's at the ends), `Membrane::nodal_tensions`. Forces are the Eq. 18 point forces on
//! the fluid at the snapshot's positions (the contact repulsion included). With several
//! capsules the CSV has a last column `capsule` (1-based) and the VTK file one polyline per
//! capsule. Numbers are written in Rust's shortest round-trip
//! form, so reading them back gives the same f64.

use super::RunError;
use capsule_membrane::MembraneSet;
use nalgebra::Vector2;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

pub const TIMESERIES_HEADER: &str = "step,t_s,dt_s,inlet_pressure_pa,area_m2,perimeter_m,\
front_x_m,rear_x_m,max_tension_pa,coupling_iterations,residual,step_wall_s";

pub const COUPLING_LOG_HEADER: &str = "step,t_s,dt_s,attempt,accepted,iteration,residual";

pub const SNAPSHOT_HEADER: &str = "x_m,y_m,fx_n_per_m,fy_n_per_m,tension_pa";

pub(crate) fn io_error(path: &Path) -> impl FnOnce(std::io::Error) -> RunError + '_ {
    move |source| RunError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// A CSV file written row by row and flushed after each row.
pub struct CsvWriter {
    path: PathBuf,
    out: BufWriter<File>,
}

impl CsvWriter {
    pub fn create(path: &Path, header: &str) -> Result<Self, RunError> {
        let file = File::create(path).map_err(io_error(path))?;
        let mut w = CsvWriter {
            path: path.to_path_buf(),
            out: BufWriter::new(file),
        };
        w.row(header)?;
        Ok(w)
    }

    /// Open an existing file to append rows (a restart, after `checkpoint::truncate_csv`).
    pub fn append(path: &Path) -> Result<Self, RunError> {
        let file = std::fs::OpenOptions::new()
            .append(true)
            .open(path)
            .map_err(io_error(path))?;
        Ok(CsvWriter {
            path: path.to_path_buf(),
            out: BufWriter::new(file),
        })
    }

    /// Append one line and flush it to the file.
    pub fn row(&mut self, line: &str) -> Result<(), RunError> {
        writeln!(self.out, "{line}")
            .and_then(|_| self.out.flush())
            .map_err(io_error(&self.path))
    }
}

/// One row of `timeseries.csv`.
/// The global columns are of all the capsules together (areas and perimeters summed, the
/// foremost front, the rearmost rear, the largest tension): with one capsule, its own. With
/// several, or in the full channel (where the centroid's `y` is an answer), each capsule adds
/// its columns ([`super::capsules::header`]) after `step_wall_s`.
#[derive(Clone, Debug)]
pub struct TimeseriesRow {
    pub step: usize,
    pub t: f64,
    pub dt: f64,
    pub inlet_pressure: f64,
    pub area: f64,
    pub perimeter: f64,
    pub front_x: f64,
    pub rear_x: f64,
    pub max_tension: f64,
    pub coupling_iterations: usize,
    pub residual: f64,
    /// Wall time of the step's coupled solve (every attempt), s: not reproducible, so the
    /// comparisons of runs (restart, replay, cross-check) leave it out.
    pub step_wall: f64,
    /// Per capsule, written only when `per_capsule` ([`super::capsules::per_capsule_columns`]).
    pub capsules: Vec<super::capsules::CapsuleRow>,
    pub per_capsule: bool,
}

impl TimeseriesRow {
    pub fn csv(&self) -> String {
        format!(
            "{},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{},{:e},{:.3e}",
            self.step,
            self.t,
            self.dt,
            self.inlet_pressure,
            self.area,
            self.perimeter,
            self.front_x,
            self.rear_x,
            self.max_tension,
            self.coupling_iterations,
            self.residual,
            self.step_wall
        ) + &if self.per_capsule {
            super::capsules::csv(&self.capsules)
        } else {
            String::new()
        }
    }
}

/// Write `membrane/membrane_NNNNNN.csv` and `.vtk` for the state `x` at step `step`, time `t`.
pub fn write_snapshot(
    dir: &Path,
    step: usize,
    t: f64,
    membranes: &MembraneSet,
    x: &[Vector2<f64>],
) -> Result<(), RunError> {
    let forces = membranes.nodal_forces(x);
    let tension: Vec<f64> = membranes
        .rings
        .iter()
        .zip(membranes.split(x))
        .flat_map(|(m, xr)| m.nodal_tensions(xr))
        .collect();
    let several = membranes.rings.len() > 1;
    let closed = membranes.kind() == capsule_membrane::RingKind::Closed;
    let ring_of: Vec<usize> = membranes
        .ranges()
        .into_iter()
        .enumerate()
        .flat_map(|(k, r)| std::iter::repeat_n(k + 1, r.len()))
        .collect();
    let stem = dir.join(format!("membrane_{step:06}"));

    let csv_path = stem.with_extension("csv");
    let mut csv = String::with_capacity(80 * x.len());
    csv.push_str(SNAPSHOT_HEADER);
    if several {
        csv.push_str(",capsule");
    }
    csv.push('\n');
    for (((p, f), tn), k) in x.iter().zip(&forces).zip(&tension).zip(&ring_of) {
        csv.push_str(&format!("{:e},{:e},{:e},{:e},{:e}", p.x, p.y, f.x, f.y, tn));
        if several {
            csv.push_str(&format!(",{k}"));
        }
        csv.push('\n');
    }
    std::fs::write(&csv_path, csv).map_err(io_error(&csv_path))?;

    let vtk_path = stem.with_extension("vtk");
    let n = x.len();
    let mut vtk = String::with_capacity(120 * n);
    vtk.push_str("# vtk DataFile Version 3.0\n");
    vtk.push_str(&format!(
        "capsule membrane, step {step}, t = {t:e} s (SI units)\n"
    ));
    vtk.push_str("ASCII\nDATASET POLYDATA\n");
    vtk.push_str(&format!("POINTS {n} double\n"));
    for p in x {
        vtk.push_str(&format!("{:e} {:e} 0\n", p.x, p.y));
    }
    let ranges = membranes.ranges();
    // A closed ring's polyline ends at its first node again.
    let extra = if closed { ranges.len() } else { 0 };
    vtk.push_str(&format!(
        "LINES {} {}\n",
        ranges.len(),
        n + ranges.len() + extra
    ));
    for r in ranges {
        vtk.push_str(&(r.len() + usize::from(closed)).to_string());
        let first = r.start;
        for k in r {
            vtk.push_str(&format!(" {k}"));
        }
        if closed {
            vtk.push_str(&format!(" {first}"));
        }
        vtk.push('\n');
    }
    vtk.push_str(&format!("POINT_DATA {n}\nVECTORS force_n_per_m double\n"));
    for f in &forces {
        vtk.push_str(&format!("{:e} {:e} 0\n", f.x, f.y));
    }
    vtk.push_str("SCALARS tension_pa double 1\nLOOKUP_TABLE default\n");
    for tn in &tension {
        vtk.push_str(&format!("{tn:e}\n"));
    }
    std::fs::write(&vtk_path, vtk).map_err(io_error(&vtk_path))
}
