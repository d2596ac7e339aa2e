"""A fake membrane peer (like preCICE's ``fluid-fake``): drives a fluid server through a
whole short session over the wire protocol (``protocol/README.md``) with no membrane
mechanics: each capsule is a rigid circle of points (the half membrane, both ends on the axis)
loaded with its pre-stress forces, and it does not move.

    /usr/bin/python3 -m fenicsx_fluid.fake_membrane --endpoint EP --case CASE --mesh-dir DIR \\
        [--steps 3] [--iterations 2] [--timeout 60]

CASE is a case file (resolved by the capsule binary, :func:`.case.resolve`) or a resolved case
JSON; ``configure`` carries the resolved case and ``DIR/mesh_checksum.json`` (written by
``capsule mesh``). Sequence: hello, configure, single_phase_pressure, initialise, then per step
``--iterations`` × solve_step, rewind once on the first step (to exercise it), commit, and
finally shutdown. Prints one JSON object (the replies' numbers) on stdout; exit 1 on an
``error`` reply or a timeout.

Forces (Eq. 18 with a uniform tension, docs/PHYSICS.md §3): a ring of line tension ``T0·h`` pulls node
j inward with ``2 T0 h sin(Δθ/2)``, the end nodes on the symmetry plane carry half. In the full
channel (``derived.domain = "full"``) each capsule is the closed ring the Rust side sends: the
half ring's ``N`` nodes and the mirror images of its ``N − 2`` interior ones (``2(N − 1)``
nodes, the same spacing), moved to ``centre_y``, every node carrying the full pull.
"""

import argparse
import json
import sys

import numpy as np
import zmq

from . import protocol
from .case import load


def half_ring(centre, radius, line_tension, n):
    """Positions (m) and pre-stress forces (N/m) of one half membrane at rest."""
    theta = np.linspace(0.0, np.pi, n)
    normal = np.c_[np.cos(theta), np.sin(theta)]
    magnitude = np.full(n, 2.0 * line_tension * np.sin(0.5 * np.pi / (n - 1)))
    magnitude[[0, -1]] *= 0.5
    return np.c_[centre, 0.0] + radius * normal, -magnitude[:, None] * normal


def closed_ring(centre, radius, line_tension, n):
    """Positions (m) and pre-stress forces (N/m) of the closed ring of a capsule of ``n``
    half-ring points centred at ``centre = (x, y)``: ``2(n − 1)`` nodes counter-clockwise
    from the front, the half ring's then their mirror images (``capsule_membrane::FullRing``,
    "Points"), every node pulled inward with ``2 T0 h sin(Δθ/2)``."""
    x, f = half_ring(centre[0], radius, line_tension, n)
    x[[0, -1], 1] = 0.0
    f[[0, -1]] *= 2.0
    x = np.vstack([x, x[-2:0:-1] * [1.0, -1.0]])
    f = np.vstack([f, f[-2:0:-1] * [1.0, -1.0]])
    return x + [0.0, centre[1]], f


def capsule_points(case, n=None):
    """Positions (m) and pre-stress forces (N/m) of the membranes at rest: every capsule of
    the case (``n`` half-ring points each if given), concatenated in the case's order as the
    Rust side sends them — half rings in the half channel, closed rings in the full one; a
    default ring for a single-phase case."""
    if not case.capsules:
        return half_ring(case.channel.length / 6, 0.35e-3, 6.65e-6, n or 40)
    if case.domain == "full":
        rings = [closed_ring((c.centre_x, c.centre_y), c.radius, c.pre_stress * c.thickness,
                             n or c.points) for c in case.capsules]
    else:
        rings = [half_ring(c.centre_x, c.radius, c.pre_stress * c.thickness, n or c.points)
                 for c in case.capsules]
    return np.vstack([x for x, _ in rings]), np.vstack([f for _, f in rings])


class Peer:
    def __init__(self, endpoint, timeout):
        self.ctx = zmq.Context()
        self.sock = self.ctx.socket(zmq.REQ)
        self.sock.setsockopt(zmq.LINGER, 0)
        self.sock.connect(endpoint)
        self.timeout = timeout

    def ask(self, message):
        self.sock.send_multipart(protocol.encode(message))
        if not self.sock.poll(int(self.timeout * 1000), zmq.POLLIN):
            raise TimeoutError(f"no reply to {message['type']} within {self.timeout} s")
        reply = protocol.decode(self.sock.recv_multipart())
        if reply["type"] == "error":
            raise RuntimeError(f"{message['type']}: error reply: {reply['message']}")
        return reply

    def close(self):
        self.sock.close(linger=0)
        self.ctx.term()


def configure_request(case, mesh_dir):
    """The ``configure`` request for a resolved case (records of :mod:`.case`) on the mesh
    that ``capsule mesh`` wrote into ``mesh_dir`` (with its ``mesh_checksum.json``)."""
    from pathlib import Path

    checksum = (Path(mesh_dir) / "mesh_checksum.json").read_text()
    return {"type": "configure", "case": case.text, "mesh_dir": str(mesh_dir),
            "mesh_checksum": checksum}


def run(endpoint, case, mesh_dir, steps=3, iterations=2, dt=None, timeout=60.0, points=None):
    """The session of the module docs; ``case`` is a resolved case (:mod:`.case`) or a path."""
    if not hasattr(case, "text"):
        case = load(case)
    dt = dt or case.time.dt
    positions, forces = capsule_points(case, points)
    peer = Peer(endpoint, timeout)
    out = {"steps": []}
    try:
        out["server"] = peer.ask({"type": "hello", "peer": "fenicsx_fluid.fake_membrane"})["peer"]
        out["solver"] = peer.ask(configure_request(case, mesh_dir))["solver"]
        out["single_phase_pressure"] = peer.ask(
            {"type": "single_phase_pressure"})["inlet_pressure"]
        peer.ask({"type": "initialise"})
        for step in range(steps):
            for _ in range(iterations):
                r = peer.ask({"type": "solve_step", "dt": dt,
                              "positions": positions, "forces": forces})
            if step == 0:
                peer.ask({"type": "rewind"})
                r = peer.ask({"type": "solve_step", "dt": dt,
                              "positions": positions, "forces": forces})
            peer.ask({"type": "commit"})
            out["steps"].append({"inlet_pressure": r["inlet_pressure"],
                                 "velocities": r["velocities"].tolist()})
        peer.ask({"type": "shutdown"})
    finally:
        peer.close()
    out["positions"], out["forces"] = positions.tolist(), forces.tolist()
    return out


def main(argv=None):
    p = argparse.ArgumentParser(prog="python3 -m fenicsx_fluid.fake_membrane")
    p.add_argument("--endpoint", required=True)
    p.add_argument("--case", required=True)
    p.add_argument("--mesh-dir", required=True)
    p.add_argument("--steps", type=int, default=3)
    p.add_argument("--iterations", type=int, default=2)
    p.add_argument("--timeout", type=float, default=60.0)
    a = p.parse_args(argv)
    try:
        out = run(a.endpoint, a.case, a.mesh_dir, a.steps, a.iterations, timeout=a.timeout)
    except (RuntimeError, TimeoutError, protocol.ProtocolError, ValueError, OSError) as e:
        print(f"fake_membrane: {e}", file=sys.stderr)
        return 1
    json.dump(out, sys.stdout)
    print()
    return 0


if __name__ == "__main__":
    sys.exit(main())
