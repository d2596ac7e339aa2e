"""Fluid fields for ParaView: u (m/s) and p (Pa) in ``RUN_DIR/fields/fields.xdmf`` (+ ``.h5``),
on the mesh in metres (docs/ARCHITECTURE.md "Run directory": output files are SI).

XDMF wants vertex data on the geometry's degree, so u and p are interpolated into Q1 spaces
(vertex values: exact for the Lagrange fields, which have DOFs at the vertices; for the
discontinuous DPC pressure the value at a vertex is the one of one of its cells). The mesh is
written once, then ``write_function(·, t)`` each output step (as the dolfinx demos do).

A run restarted from a checkpoint writes a new series, ``fields/fields_restart_NNNNNN.xdmf``
(NNNNNN the checkpoint's step), so that the series written before the interruption stays as it
was and readable (it may hold steps past the checkpoint, superseded by the restarted run's).
Appending to it instead would fail on those steps: their HDF5 datasets already exist.
"""

from __future__ import annotations

from contextlib import contextmanager
from pathlib import Path

import ufl
from dolfinx import fem, io


class FieldWriter:
    """Appends u and p of the solver's mixed function to one XDMF time series."""

    def __init__(self, solver, out_dir: Path, restart_step=None):
        from .solver import UNITS

        self.solver, self.out_dir, self.units = solver, Path(out_dir), UNITS
        msh = solver.cm.msh
        name = "fields.xdmf" if restart_step is None else f"fields_restart_{restart_step:06d}.xdmf"
        self.path = self.out_dir / "fields" / name
        if msh.comm.rank == 0:
            self.path.parent.mkdir(parents=True, exist_ok=True)
        msh.comm.barrier()
        self.Vout = fem.FunctionSpace(msh, ufl.VectorElement("Lagrange", msh.ufl_cell(), 1))
        self.Qout = fem.FunctionSpace(msh, ("Lagrange", 1))
        self.u = fem.Function(self.Vout, name="u")
        self.p = fem.Function(self.Qout, name="p")
        with self._si_geometry(), io.XDMFFile(msh.comm, self.path, "w") as f:
            f.write_mesh(msh)

    @contextmanager
    def _si_geometry(self):
        """The geometry in metres while writing, restored bit for bit afterwards."""
        x = self.solver.cm.msh.geometry.x
        saved = x.copy()
        x[:] = x / self.units.length
        try:
            yield
        finally:
            x[:] = saved

    def write(self, w, step: int, t: float):
        msh = self.solver.cm.msh
        self.u.interpolate(w.sub(0).collapse())
        self.p.interpolate(w.sub(1).collapse())
        self.u.x.array[:] /= self.units.velocity
        self.p.x.array[:] /= self.units.pressure
        with self._si_geometry(), io.XDMFFile(msh.comm, self.path, "a") as f:
            f.write_function(self.u, t)
            f.write_function(self.p, t)
        return step
