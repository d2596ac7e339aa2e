"""Timings of one fluid step's parts on the paper mesh (27×243), median of 5:

``/usr/bin/python3 -m fenicsx_fluid.bench [--case CASE] [--mesh DIR] [--discretisation NAME]``

- matrix assembly (with Dirichlet rows/columns), factorisation (MUMPS LDLᵀ or LU),
  back-solve, right-hand-side assembly (form + lifting + BCs);
- point sources for 238 membrane points: locate + pull back + tabulate, spread, sample;
- the whole ``solve_step``, and with the adjoint stream-function spreading the pressure
  gauge's load and solve, and a ``solve_step`` + ``commit`` (where the gauge is solved).

Without ``--mesh`` the mesh is written by ``target/debug/capsule mesh CASE -o TMP``. The case
defaults to ``cases/paper/fig3.toml`` (the paper's mesh); the membrane is the pre-stressed
seed capsule of docs/PHYSICS.md §2.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from mpi4py import MPI

from .case import CaseError, capsule_binary, load
from .mesh import MeshError
from .point_sources import pre_stressed_half_ring
from .solver import UNITS, FluidSolver

REPO = Path(__file__).resolve().parents[2]


def median_time(fn, repeats=5):
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return float(np.median(times))


def bench(solver: FluidSolver, dt: float, points: int) -> dict:
    s = solver
    s.initialise()
    x, f = pre_stressed_half_ring(0.75e-3, 0.35045e-3, 6.65e-6, points)
    xm, fi = x * UNITS.length, f * UNITS.line_force
    s._prepare(dt)

    def assemble_matrix():
        s.A.zeroEntries()
        from dolfinx.fem import petsc as fem_petsc

        fem_petsc.assemble_matrix(s.A, s.a_step, bcs=s.bcs)
        s.A.assemble()

    def factorise():
        """A fresh KSP: ordering, symbolic and numeric factorisation."""
        from petsc4py import PETSc

        from .solver import _set_direct_solver

        ksp = PETSc.KSP().create(s.comm)
        ksp.setOptionsPrefix("bench_factorise_")
        _set_direct_solver(ksp, s.symmetric)
        ksp.setOperators(s.A)
        ksp.setUp()
        ksp.destroy()

    out = {"unknowns": s.W.dofmap.index_map.size_global, "points": points}
    out["matrix_assembly_s"] = median_time(assemble_matrix)
    assemble_matrix()
    s.ksp.setOperators(s.A)
    out["factorisation_s"] = median_time(factorise)
    s._matrix_key = None
    s._prepare(dt)
    s.points.set_points(xm)
    s._x_mm = xm
    out["rhs_assembly_s"] = median_time(lambda: s._assemble_rhs(fi))
    out["back_solve_s"] = median_time(lambda: s._solve(s.w))
    out["locate_and_tabulate_s"] = median_time(lambda: s.points.set_points(xm))
    work = np.zeros_like(s.w.x.array)
    out["spread_s"] = median_time(lambda: s.points.spread(fi, work))
    out["sample_s"] = median_time(lambda: s.points.sample(s.w.x.array))
    if s.transfer.stream is not None:
        out["stream_sample_s"] = median_time(lambda: s.transfer.sample(s.points, xm, s.w.x.array))
        out["stream_spread_s"] = median_time(lambda: s.transfer.spread(s.points, xm, fi, work))
    out["solve_step_s"] = median_time(lambda: s.solve_step(dt, x, f))
    if s.transfer.adjoint_stream_function:
        gauge = s._gauge()
        load = gauge.load(s.transfer, s.points, xm, fi)
        out["gauge_load_s"] = median_time(lambda: gauge.load(s.transfer, s.points, xm, fi))
        out["gauge_solve_s"] = median_time(lambda: gauge.solve(load))
        out["commit_s"] = median_time(lambda: (s.solve_step(dt, x, f), s.commit()))
    out["factorisation"] = "MUMPS " + ("LDLᵀ" if s.ksp.getPC().getType() == "cholesky" else "LU")
    out["load_average_1min"] = __import__("os").getloadavg()[0]
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--case", default=str(REPO / "cases" / "paper" / "fig3.toml"))
    ap.add_argument("--mesh", default=None, help="directory with mesh.msh (default: capsule mesh)")
    ap.add_argument("--discretisation", default=None)
    ap.add_argument("--points", type=int, default=238)
    ap.add_argument("--sampling", default=None, choices=["basis", "stream-function"])
    args = ap.parse_args(argv)
    try:
        case = load(args.case)
        if args.discretisation:
            case = dataclasses.replace(
                case, fluid=dataclasses.replace(case.fluid, discretisation=args.discretisation)
            )
        if args.sampling:
            case = dataclasses.replace(
                case, coupling=dataclasses.replace(case.coupling, sampling=args.sampling)
            )
        mesh_dir = args.mesh
        if mesh_dir is None:
            mesh_dir = tempfile.mkdtemp(prefix="capsule-bench-")
            if MPI.COMM_WORLD.rank == 0:
                binary = capsule_binary()
                subprocess.run(
                    [str(binary), "mesh", args.case, "-o", mesh_dir],
                    check=True, stdout=subprocess.DEVNULL,
                )
            mesh_dir = MPI.COMM_WORLD.bcast(mesh_dir, root=0)
        solver = FluidSolver(case, mesh_dir)
    except (CaseError, MeshError, subprocess.CalledProcessError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    out = bench(solver, case.time.dt, args.points)
    out.update(discretisation=case.fluid.discretisation, mesh=f"{case.mesh.ny}x{case.mesh.nx}",
               ranks=MPI.COMM_WORLD.size)
    if MPI.COMM_WORLD.rank == 0:
        print(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
