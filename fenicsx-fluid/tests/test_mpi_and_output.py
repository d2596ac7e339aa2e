"""Parallel runs give the serial numbers (2 ranks via mpirun as a subprocess), and the XDMF
fields are in SI on the mesh in metres, readable back."""

import json
import os
import subprocess

import numpy as np
import pytest

from conftest import PACKAGE

MPIRUN = ["mpirun", "--allow-run-as-root", "--oversubscribe"]
CAPSULE = {"radius": 0.35045e-3, "capillary_number": 0.06, "points": 238}


def run(ranks, *args):
    env = dict(os.environ, PYTHONPATH=str(PACKAGE))
    cmd = MPIRUN + ["-n", str(ranks), "/usr/bin/python3", "-m", *args]
    r = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=120)
    assert r.returncode == 0, r.stderr[-3000:]
    return json.loads([l for l in r.stdout.splitlines() if l.startswith("{")][-1])


@pytest.mark.parametrize("disc", ["q2-p1disc", "q2-q1"])
def test_two_ranks_give_the_serial_answers(make_mesh, disc):
    case, mesh_dir = make_mesh(mesh={"nx": 81, "ny": 9}, capsule=CAPSULE, fluid={"discretisation": disc})
    one = run(1, "fenicsx_fluid.solver", str(case), str(mesh_dir), "--step")
    two = run(2, "fenicsx_fluid.solver", str(case), str(mesh_dir), "--step")
    assert two["ranks"] == 2
    for key in ("single_phase_pressure_pa", "step_inlet_pressure_pa"):
        assert abs(two[key] / one[key] - 1) < 1e-10, (key, one[key], two[key])
    u1, u2 = np.array(one["velocities"]), np.array(two["velocities"])
    assert u1.shape == (238, 2)
    assert np.abs(u2 - u1).max() < 1e-10 * np.abs(u1).max()


def test_checksum_on_two_ranks(make_mesh):
    _, mesh_dir = make_mesh(mesh={"nx": 81, "ny": 9})
    out = run(2, "fenicsx_fluid.mesh", str(mesh_dir))
    assert out["differences"] == [] and out["ranks"] == 2


def test_fields_are_written_in_si(make_mesh, resolved, tmp_path):
    import h5py
    from fenicsx_fluid.solver import FluidSolver

    case, mesh_dir = make_mesh(mesh={"nx": 27, "ny": 3})
    s = FluidSolver(resolved(case), mesh_dir)
    s.initialise()
    x0 = s.cm.msh.geometry.x.copy()
    for step in (1, 2):
        s.solve_step(1e-3, np.zeros((0, 2)), np.zeros((0, 2)))
        s.commit()
        s.write_fields(tmp_path, step, step * 1e-3)
    assert np.array_equal(s.cm.msh.geometry.x, x0)  # the mm geometry is restored exactly
    xdmf = (tmp_path / "fields" / "fields.xdmf").read_text()
    for name in ("u", "p"):  # one temporal collection per field, both times, as ParaView reads
        assert f'<Grid Name="{name}" GridType="Collection" CollectionType="Temporal">' in xdmf
        assert xdmf.count(f"fields.h5:/Function/{name}/") == 2
    with h5py.File(tmp_path / "fields" / "fields.h5") as h5:
        points = h5["Mesh/channel/geometry"][:]
        u, p = h5["Function/u/0_002"][:], h5["Function/p/0_002"][:, 0]
    assert abs(points[:, 0].max() - 4.5e-3) < 1e-15 and abs(points[:, 1].max() - 0.5e-3) < 1e-15
    # the inlet profile 3/2 V̄ (1 − y²/Hs²) in m/s at the inlet vertices
    inlet = np.abs(points[:, 0]) < 1e-12
    exact = 1.5e-3 * (1 - (points[inlet, 1] / 0.5e-3) ** 2)
    assert np.abs(u[inlet, 0] - exact).max() < 1e-12
    # p in Pa: the inlet mean matches the solver's inlet pressure to the Q1 interpolation
    ys = points[inlet, 1]
    order = np.argsort(ys)
    mean = np.trapz(p[inlet][order], ys[order]) / 0.5e-3
    assert abs(mean / s.inlet_pressure(s.committed()) - 1) < 0.05


def test_a_restored_run_writes_a_new_series_and_keeps_the_old_one(make_mesh, resolved,
                                                                 tmp_path):
    from fenicsx_fluid.solver import FluidSolver

    case, mesh_dir = make_mesh(mesh={"nx": 27, "ny": 3})
    s = FluidSolver(resolved(case), mesh_dir)
    s.initialise()
    for step in (1, 2, 3):  # the interrupted run wrote 3 steps; its checkpoint is at step 2
        s.solve_step(1e-3, np.zeros((0, 2)), np.zeros((0, 2)))
        s.commit()
        if step == 2:
            saved = s.state()
        s.write_fields(tmp_path, step, step * 1e-3)
    before = (tmp_path / "fields" / "fields.xdmf").read_text()
    r = FluidSolver(resolved(case), mesh_dir)
    r.set_state(saved)
    r.solve_step(1e-3, np.zeros((0, 2)), np.zeros((0, 2)))
    r.commit()
    r.write_fields(tmp_path, 3, 3e-3)  # step 3 again: its datasets exist in fields.h5
    assert (tmp_path / "fields" / "fields.xdmf").read_text() == before
    new = (tmp_path / "fields" / "fields_restart_000002.xdmf").read_text()
    assert new.count("fields_restart_000002.h5:/Function/u/") == 1 and 'Value="0.003' in new
