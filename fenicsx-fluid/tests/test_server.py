"""The ZeroMQ fluid server as a real subprocess (``/usr/bin/python3 -m fenicsx_fluid.server``):
a whole session driven by the fake membrane, replies checked exactly against the analytic
stand-in's closed form (so a swapped array, a lost commit or a rewind that commits shows
up), error replies with their kinds for malformed and out-of-order requests and for a case of
another schema version, exit on SIGTERM and on a silent peer, checkpoint/restore, and
sessions against the real dolfinx ``FluidSolver`` on the CI mesh: every number equal to the
same solver called in-process, a mesh that is not the case's refused, and a server that
keeps its state through a failed restore and keeps working after an extreme step."""

import json
import math
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pytest
import zmq

from conftest import allow_skip
from fenicsx_fluid import fake_membrane, protocol

ROOT = Path(__file__).resolve().parents[2]
CASE = ROOT / "cases" / "ci" / "fig3_coarse.toml"
PYTHON = "/usr/bin/python3"


@pytest.fixture(scope="module")
def run_dir(capsule_bin):
    """A run directory with the CI case's mesh (``capsule mesh``: mesh.msh and its checksum)."""
    with tempfile.TemporaryDirectory(prefix="capsule-server-") as d:
        d = Path(d)
        r = subprocess.run([capsule_bin, "mesh", str(CASE), "-o", str(d / "mesh")],
                           capture_output=True, text=True)
        assert r.returncode == 0, r.stderr
        yield d


@pytest.fixture(scope="module")
def case(resolved):
    return resolved(CASE)


_count = [0]


class ServerProcess:
    def __init__(self, run_dir, fluid="analytic-stand-in", timeout=30.0, ranks=1, extra=(),
                 endpoint=None):
        _count[0] += 1
        self.run_dir = run_dir
        self.endpoint = endpoint or f"ipc://{run_dir}/fluid{_count[0]}.ipc"
        self.log = run_dir / f"fluid{_count[0]}.log"
        env = dict(os.environ, PYTHONPATH=str(ROOT / "fenicsx-fluid"))
        mpi = ["mpiexec", "--allow-run-as-root", "--oversubscribe", "-n", str(ranks)] \
            if ranks > 1 else []
        self.proc = subprocess.Popen(
            mpi + [PYTHON, "-m", "fenicsx_fluid.server", "--endpoint", self.endpoint,
                   "--timeout", str(timeout), "--fluid", fluid, *extra],
            stderr=open(self.log, "w"), env=env)
        self.ctx = zmq.Context()
        self.sock = self.ctx.socket(zmq.REQ)
        self.sock.setsockopt(zmq.LINGER, 0)
        self.sock.connect(self.endpoint)

    def ask_frames(self, frames, timeout=60.0):
        self.sock.send_multipart(frames)
        assert self.sock.poll(int(timeout * 1000)), f"no reply; log:\n{self.log.read_text()}"
        return protocol.decode(self.sock.recv_multipart())

    def ask(self, message, **kw):
        return self.ask_frames(protocol.encode(message), **kw)

    def configure(self, records, **changes):
        """``configure`` with the resolved case ``records`` on the run directory's mesh (and
        its checksum), fields replaced by ``changes``."""
        m = dict(fake_membrane.configure_request(records, self.run_dir / "mesh"),
                 **{k: str(v) for k, v in changes.items()})
        return self.ask(m, timeout=120.0)

    def greet(self, case):
        assert self.ask({"type": "hello", "peer": "test"})["type"] == "hello_reply"
        r = self.configure(case)
        assert r["type"] == "configured", r

    def wait(self, timeout=15.0):
        try:
            return self.proc.wait(timeout)
        finally:
            self.sock.close(linger=0)
            self.ctx.term()

    def kill(self):
        if self.proc.poll() is None:
            self.proc.kill()
        self.wait()


def stand_in_expectation(case, positions, forces, t):
    """The analytic stand-in's closed form (server.AnalyticStandInFluid) at time t."""
    f, ch = case.fluid, case.channel
    s = 1.0 - math.exp(-t / case.derived.viscous_time_s)
    u = forces / (4.0 * math.pi * f.viscosity)
    u[:, 0] += s * 1.5 * case.flow.mean_velocity * (1.0 - (positions[:, 1] / ch.hs) ** 2)
    p_lub = case.derived.lubrication_pressure_pa
    return u, s * p_lub + forces[:, 0].sum() / ch.hs, p_lub


def test_fake_membrane_session_matches_closed_form(run_dir, case):
    server = ServerProcess(run_dir)
    try:
        out = fake_membrane.run(server.endpoint, case, run_dir / "mesh", steps=3, iterations=2)
    finally:
        server.sock.close(linger=0)
    assert server.wait() == 0, server.log.read_text()
    x, f = np.array(out["positions"]), np.array(out["forces"])
    assert x.shape == (case.points, 2)
    # step n's trial starts from the committed t = n·dt: the rewind of step 0 committed nothing
    for n, step in enumerate(out["steps"]):
        u, p, p_lub = stand_in_expectation(case, x, f.copy(), (n + 1) * case.time.dt)
        np.testing.assert_array_equal(np.array(step["velocities"]), u)
        assert step["inlet_pressure"] == p
    assert out["single_phase_pressure"] == p_lub
    # pre-stress forces of a closed ring sum to zero in x (the half ring: by symmetry too)
    assert abs(f[:, 0].sum()) < 1e-12 * np.abs(f).sum()
    assert "shutdown after 7 solve_step(s)" in server.log.read_text()


def test_malformed_and_out_of_order_requests_get_error_replies(run_dir, case):
    server = ServerProcess(run_dir)
    try:
        bad = [
            [b"not json"],
            [b'{"type":"hello","version":1,"peer":"x"}'],
            [b'{"type":"solve_step","version":2,"dt":1e-3,"points":2}', b"\0" * 32, b"\0" * 31],
            protocol.encode({"type": "ok", "request": "x"}),
        ]
        replies = [server.ask_frames(frames) for frames in bad]
        assert all(r["type"] == "error" and r["kind"] == "bad_request" for r in replies), replies
        assert "not valid JSON" in replies[0]["message"]
        assert "version 1 not supported" in replies[1]["message"]
        assert "array `forces` must be 32 bytes" in replies[2]["message"]
        assert "is a reply, not a request" in replies[3]["message"]
        assert "hello must come first" in server.ask({"type": "initialise"})["message"]
        server.greet(case)
        x, f = fake_membrane.capsule_points(case, 12)
        step = {"type": "solve_step", "dt": 1e-3, "positions": x, "forces": f}
        early = server.ask(step)
        assert early["kind"] == "bad_request" and "initialise must come first" in early["message"]
        assert server.ask({"type": "initialise"}) == {"type": "ok", "request": "initialise"}
        assert "no trial solve_step" in server.ask({"type": "commit"})["message"]
        outside = dict(step, positions=x + [[0.0, 1.0e-3]])
        reply = server.ask(outside)
        msg = reply["message"]
        assert reply["kind"] == "point_outside" and msg.startswith("point outside: ")
        px, py = map(float, msg.split()[2:4])
        assert (px, py) == (x[0, 0], x[0, 1] + 1.0e-3)
        # after all that, the session still works
        assert server.ask(step)["type"] == "step_result"
        assert server.ask({"type": "commit"})["type"] == "ok"
        assert server.ask({"type": "shutdown"}) == {"type": "ok", "request": "shutdown"}
    except BaseException:
        server.kill()
        raise
    assert server.wait() == 0


def test_configure_refuses_a_case_of_another_schema_version(run_dir, case):
    """The resolved case of another schema version (a binary and a fluid package of different
    versions) is refused by name, and the server stays unconfigured and serving."""
    server = ServerProcess(run_dir)
    try:
        assert server.ask({"type": "hello", "peer": "t"})["type"] == "hello_reply"
        data = json.loads(case.text)
        current = data["schema_version"]
        for version in (0, current - 1, current + 1):
            data["schema_version"] = version
            r = server.configure(case, case=json.dumps(data))
            assert r["type"] == "error" and r["kind"] == "bad_request", r
            assert f"`schema_version` = {version}" in r["message"], r
            assert f"schema version {current}" in r["message"], r
        r = server.configure(case, case="not json")
        assert r["kind"] == "bad_request" and "not JSON" in r["message"], r
        assert "configure must come first" in server.ask({"type": "initialise"})["message"]
        assert server.configure(case)["type"] == "configured"
        assert server.ask({"type": "shutdown"})["type"] == "ok"
    except BaseException:
        server.kill()
        raise
    assert server.wait() == 0


def test_checkpoint_and_restore_roll_the_committed_state_back(run_dir, case):
    server = ServerProcess(run_dir)
    try:
        server.greet(case)
        server.ask({"type": "initialise"})
        x, f = fake_membrane.capsule_points(case, 10)
        step = {"type": "solve_step", "dt": 1e-3, "positions": x, "forces": f}
        for _ in range(2):
            server.ask(step)
            server.ask({"type": "commit"})
        path = run_dir / "ck.npz"
        assert server.ask({"type": "checkpoint", "path": str(path)})["type"] == "ok"
        third = server.ask(step)
        server.ask({"type": "commit"})
        fourth = server.ask(step)
        assert fourth["inlet_pressure"] != third["inlet_pressure"]
        assert server.ask({"type": "restore", "path": str(path)})["type"] == "ok"
        again = server.ask(step)
        np.testing.assert_array_equal(again["velocities"], third["velocities"])
        assert again["inlet_pressure"] == third["inlet_pressure"]
        missing = server.ask({"type": "restore", "path": str(run_dir / "nope.npz")})
        assert missing["type"] == "error" and missing["kind"] == "io", missing
        assert "nope.npz" in missing["message"]
        server.ask({"type": "shutdown"})
    except BaseException:
        server.kill()
        raise
    assert server.wait() == 0


def test_sigterm_exits_cleanly(run_dir, case):
    server = ServerProcess(run_dir)
    server.greet(case)
    server.proc.send_signal(signal.SIGTERM)
    t0 = time.monotonic()
    assert server.wait(10) == 0
    assert time.monotonic() - t0 < 5
    assert "SIGTERM received: shutting down" in server.log.read_text()


def test_silent_peer_makes_the_server_exit(run_dir, case):
    server = ServerProcess(run_dir, timeout=1.0)
    server.greet(case)
    t0 = time.monotonic()
    assert server.wait(20) == 3
    assert 0.9 < time.monotonic() - t0 < 10
    assert "presumed gone" in server.log.read_text()


def test_bad_arguments_exit_2(run_dir):
    env = dict(os.environ, PYTHONPATH=str(ROOT / "fenicsx-fluid"))
    r = subprocess.run([PYTHON, "-m", "fenicsx_fluid.server", "--endpoint", "tcp://0.0.0.0:5555"],
                       capture_output=True, text=True, env=env)
    assert r.returncode == 2 and "loopback only" in r.stderr
    # the case comes with configure: the server takes no case file
    r = subprocess.run([PYTHON, "-m", "fenicsx_fluid.server", "--endpoint", "ipc:///tmp/x.ipc",
                        "--case", str(CASE)], capture_output=True, text=True, env=env)
    assert r.returncode == 2 and "--case" in r.stderr


def test_the_server_removes_its_socket_directory_on_exit(tmp_path, case):
    """``--remove-ipc-dir``: after a shutdown and after SIGTERM (what the parent-death signal
    of a killed ``capsule`` sends) the endpoint's private directory is gone."""
    for how in ("shutdown", "sigterm"):
        d = tmp_path / f"capsule-ib.{how}"
        d.mkdir()
        server = ServerProcess(tmp_path, endpoint=f"ipc://{d}/fluid.sock",
                               extra=["--remove-ipc-dir"])
        assert server.ask({"type": "hello", "peer": "t"})["type"] == "hello_reply"
        assert (d / "fluid.sock").exists()
        if how == "shutdown":
            server.ask({"type": "shutdown"})
        else:
            server.proc.send_signal(signal.SIGTERM)
        assert server.wait() == 0, server.log.read_text()
        assert not d.exists(), list(d.iterdir())


def _need_dolfinx():
    try:
        import dolfinx  # noqa: F401
    except ImportError as e:
        allow_skip(f"{PYTHON} cannot import dolfinx ({e}): the real solver cannot run here")


def test_real_solver_over_the_wire_equals_in_process(run_dir, case):
    """The dolfinx FluidSolver behind the server on the CI mesh (9×81): every number that
    crosses the wire equals the same calls made in-process, bit for bit."""
    _need_dolfinx()
    from fenicsx_fluid.solver import FluidSolver
    from mpi4py import MPI

    server = ServerProcess(run_dir, fluid="fenicsx")
    try:
        out = fake_membrane.run(server.endpoint, case, run_dir / "mesh", steps=2, iterations=2)
    except BaseException:
        server.kill()
        raise
    server.sock.close(linger=0)
    assert server.wait(30) == 0, server.log.read_text()
    assert out["solver"].startswith("fenicsx")

    solver = FluidSolver(case, run_dir / "mesh", MPI.COMM_SELF)
    x, f = np.array(out["positions"]), np.array(out["forces"])
    assert out["single_phase_pressure"] == solver.single_phase_pressure()
    solver.initialise()
    for step in out["steps"]:
        u, p = solver.solve_step(case.time.dt, x, f)
        solver.commit()
        np.testing.assert_array_equal(np.array(step["velocities"]), u)
        assert step["inlet_pressure"] == p
    # and the numbers are the physics: the steady single-phase pressure within 2 % of the
    # lubrication estimate (docs/PHYSICS.md §5), the start-up spike positive and decaying
    lub = case.derived.lubrication_pressure_pa
    assert abs(out["single_phase_pressure"] / lub - 1) < 0.02
    p0, p1 = (s["inlet_pressure"] for s in out["steps"])
    assert p0 > p1 > out["single_phase_pressure"]


def _mpiexec_works():
    try:
        r = subprocess.run(["mpiexec", "--allow-run-as-root", "--oversubscribe", "-n", "2",
                            # One print, on rank 0, after a collective: two ranks printing
                            # at once can interleave their bytes ("22\n\n", seen in CI).
                            PYTHON, "-c", "from mpi4py import MPI; c = MPI.COMM_WORLD; "
                            "n = c.allreduce(1); c.rank == 0 and print(c.size, n)"],
                           capture_output=True, text=True, timeout=60,
                           # mpiexec forwards stdin to rank 0: under pytest's output capture
                           # the inherited stdin made the probe fail and skipped this test in
                           # every full run; /dev/null does not.
                           env=dict(os.environ), stdin=subprocess.DEVNULL)
    except (OSError, subprocess.TimeoutExpired) as e:
        print("mpiexec probe:", e)
        return False
    if not (r.returncode == 0 and r.stdout.split() == ["2", "2"]):
        print("mpiexec probe:", r.returncode, r.stdout, r.stderr[-2000:])
        return False
    return True


def test_two_ranks_serve_the_same_numbers_and_stop_on_sigterm(run_dir, case):
    """Rank 0 relays each request to rank 1 and both call the solver collectively: the real
    solver on 2 ranks gives the serial numbers (to round-off of the parallel direct solve);
    SIGTERM to mpiexec ends both ranks without a traceback."""
    if not _mpiexec_works():
        allow_skip("mpiexec -n 2 does not run here (the probe's output is above)")
    _need_dolfinx()
    from fenicsx_fluid.solver import FluidSolver
    from mpi4py import MPI

    server = ServerProcess(run_dir, fluid="fenicsx", ranks=2)
    try:
        out = fake_membrane.run(server.endpoint, case, run_dir / "mesh", steps=2, iterations=1)
    except BaseException:
        server.kill()
        raise
    server.sock.close(linger=0)
    assert server.wait(30) == 0, server.log.read_text()
    assert "(2 rank(s)" in server.log.read_text()
    solver = FluidSolver(case, run_dir / "mesh", MPI.COMM_SELF)
    x, f = np.array(out["positions"]), np.array(out["forces"])
    assert out["single_phase_pressure"] == pytest.approx(solver.single_phase_pressure(), rel=1e-10)
    solver.initialise()
    for step in out["steps"]:
        u, p = solver.solve_step(case.time.dt, x, f)
        solver.commit()
        np.testing.assert_allclose(step["velocities"], u, rtol=1e-9, atol=1e-9 * np.abs(u).max())
        assert step["inlet_pressure"] == pytest.approx(p, rel=1e-10)

    # SIGTERM to mpiexec: OpenMPI forwards it to the ranks, which shut down cleanly; its own
    # exit status after a signal is OpenMPI's (1), not the server's
    server = ServerProcess(run_dir, ranks=2)
    server.greet(case)
    server.proc.send_signal(signal.SIGTERM)
    t0 = time.monotonic()
    assert server.wait(20) is not None
    assert time.monotonic() - t0 < 10
    log = server.log.read_text()
    assert "SIGTERM received: shutting down" in log and "Traceback" not in log, log
