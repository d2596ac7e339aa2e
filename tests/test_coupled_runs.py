"""End to end: ``./launch`` with the FEniCSx server, its teardown on success, failure and
Ctrl-C, a fluid server that dies or hangs mid-run, and ``capsule cross-check`` on the CI case.

Every test runs real processes (the capsule binary, ``/usr/bin/python3 -m
fenicsx_fluid.server`` with dolfinx) on ``cases/ci/fig3_coarse.toml`` variants in tmp dirs.
"Orphan" is checked with ``pgrep -f`` on the test's private TMPDIR, where the launcher puts
the server's socket directory (so the server's command line names it).
"""

import json
import os
import signal
import subprocess
import time

import pytest

from conftest import (REPO, CI_CASE, env_for, kill_group, processes_mentioning, read_summary,
                      read_timeseries, rows_written, wait_for, write_case)

LAUNCH = str(REPO / "launch")

# A run long enough to be interrupted: 2000 steps of the CI case (~1 minute), stopped early.
LONG = {"end": 2.0, "fields_every": 0, "snapshots_every": 100}


def launch(args, env, **kw):
    return subprocess.Popen([LAUNCH, *map(str, args)], cwd=REPO, env=env, text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            start_new_session=True, **kw)


def assert_no_orphans(private_tmp):
    left = processes_mentioning(private_tmp)
    assert not left, f"processes left behind: {left}"
    # the launcher's socket directory (OpenMPI's own session dir ompi.* may stay)
    sockets = list(private_tmp.glob("capsule-ib.*"))
    assert not sockets, f"socket directories left behind: {sockets}"


def server_pid(private_tmp):
    pids = [p for p in processes_mentioning(private_tmp)
            if b"fenicsx_fluid.server" in open(f"/proc/{p}/cmdline", "rb").read()]
    return pids[0] if pids else None


def test_launch_runs_the_ci_case_like_the_rust_run_and_tears_the_server_down(
        capsule_bin, private_tmp, tmp_path):
    env = env_for(capsule_bin, private_tmp)
    out_f, out_r = tmp_path / "fenicsx", tmp_path / "rust"
    proc = launch([CI_CASE, "--out", out_f], env)
    stdout, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 0, stderr
    subprocess.run([capsule_bin, "run", CI_CASE, "--fluid", "rust", "--out", out_r, "--quiet"],
                   check=True, capture_output=True)
    assert_no_orphans(private_tmp)

    sf, sr = read_summary(out_f), read_summary(out_r)
    assert sf["complete"] and sr["complete"] and sf["error"] is None
    assert sf["fluid"].startswith("fenicsx") and sr["fluid"].startswith("rust")
    assert sf["steps"] == sr["steps"] == 30
    tf, tr = read_timeseries(out_f), read_timeseries(out_r)
    assert len(tf) == len(tr) == 31 and [r["step"] for r in tf] == list(range(31))
    # the same physics: the inlet pressure of every row to 1e-9 (cross-check tightens it)
    for a, b in zip(tf, tr):
        assert abs(a["inlet_pressure_pa"] - b["inlet_pressure_pa"]) <= 1e-9 * abs(b["inlet_pressure_pa"]) + 1e-15
    names = lambda d: sorted(p.name for p in (d / "membrane").iterdir())
    assert names(out_f) == names(out_r) and "membrane_000030.csv" in names(out_f)
    assert any((out_f / "fields").iterdir()) and any((out_r / "fields").iterdir())
    log = (out_f / "fluid.log").read_text()
    assert "shutdown after" in log, log


def test_launch_tears_the_server_down_after_a_run_that_fails(capsule_bin, private_tmp, tmp_path):
    # One fixed-point iteration to a tolerance it cannot reach, no retries: step 1 fails,
    # after the steady solve, the start-up probe and the initialisation went through.
    case = write_case(tmp_path / "fails.toml", append=(
        "\n[coupling]\nscheme = \"constant\"\ntolerance = 1.0e-14\nmax_iterations = 1\n"
        "relaxation = 0.5\nmax_retries = 0\n"))
    out = tmp_path / "run"
    proc = launch([case, "--out", out], env_for(capsule_bin, private_tmp))
    _, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 2, stderr
    summary = read_summary(out)
    assert summary["complete"] is False and summary["error"], summary
    assert summary["error_kind"] == "not_converged" and summary["error_attempts"] == 1, summary
    assert summary["single_phase_pressure_pa"] > 0
    read_timeseries(out)
    assert_no_orphans(private_tmp)


def test_sigint_to_the_launcher_stops_everything(capsule_bin, private_tmp, tmp_path):
    case = write_case(tmp_path / "long.toml", **LONG)
    out = tmp_path / "run"
    proc = launch([case, "--out", out], env_for(capsule_bin, private_tmp))
    try:
        wait_for(lambda: rows_written(out) >= 3, 90, "the run to start")
        assert server_pid(private_tmp), "no fluid server running"
        os.killpg(proc.pid, signal.SIGINT)  # what Ctrl-C on the terminal does
        proc.communicate(timeout=20)
    finally:
        kill_group(proc)
    assert proc.returncode == 130
    assert_no_orphans(private_tmp)
    assert read_summary(out)["complete"] is False
    assert len(read_timeseries(out)) >= 3


def test_a_killed_fluid_server_stops_the_run_within_10_s(capsule_bin, private_tmp, tmp_path):
    case = write_case(tmp_path / "long.toml", **LONG)
    out = tmp_path / "run"
    proc = launch([case, "--out", out], env_for(capsule_bin, private_tmp))
    try:
        wait_for(lambda: rows_written(out) >= 3, 90, "the run to start")
        os.kill(server_pid(private_tmp), signal.SIGKILL)
        killed = time.monotonic()
        _, stderr = proc.communicate(timeout=30)
        elapsed = time.monotonic() - killed
    finally:
        kill_group(proc)
    assert elapsed < 10, elapsed
    assert proc.returncode == 2, stderr
    assert str(out / "fluid.log") in stderr, stderr
    assert "fluid server" in stderr and ("exited" in stderr or "gone" in stderr or "closed" in stderr), stderr
    summary = read_summary(out)
    assert summary["complete"] is False and "fluid" in summary["error"], summary
    assert summary["error_kind"] == "peer_gone", summary
    rows = read_timeseries(out)
    assert len(rows) >= 3 and rows[-1]["step"] == len(rows) - 1
    assert_no_orphans(private_tmp)


def test_a_stopped_fluid_server_stops_the_run_within_the_stall_limit(
        capsule_bin, private_tmp, tmp_path):
    # No --fluid-timeout (600 s): a server none of whose processes runs while it owes a
    # reply is reported as hung after the client's stall limit (10 s), not after the timeout;
    # a server that works is never cut short (rust-fenicsx-client's module docs).
    case = write_case(tmp_path / "long.toml", **LONG)
    out = tmp_path / "run"
    proc = launch([case, "--out", out], env_for(capsule_bin, private_tmp))
    try:
        wait_for(lambda: rows_written(out) >= 5, 90, "the run to start")
        os.kill(server_pid(private_tmp), signal.SIGSTOP)  # alive, but never answers
        stopped = time.monotonic()
        _, stderr = proc.communicate(timeout=60)
        elapsed = time.monotonic() - stopped
    finally:
        kill_group(proc)
    assert proc.returncode == 2, stderr
    assert 9 < elapsed < 20, elapsed
    assert "has not run for" in stderr and "stopped" in stderr, stderr
    assert str(out / "fluid.log") in stderr, stderr
    summary = read_summary(out)
    assert summary["complete"] is False and summary["error_kind"] == "peer_gone", summary
    read_timeseries(out)
    assert_no_orphans(private_tmp)


def test_kill_9_of_capsule_leaves_no_socket_directory(capsule_bin, private_tmp, tmp_path):
    """``kill -9`` of ``capsule run``: no destructor runs, the kernel's parent-death signal
    ends the server, and the server removes its private socket directory itself."""
    case = write_case(tmp_path / "long.toml", **LONG)
    out = tmp_path / "run"
    proc = subprocess.Popen([capsule_bin, "run", case, "--fluid", "fenicsx", "--out", out,
                             "--quiet"], env=env_for(capsule_bin, private_tmp),
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            start_new_session=True)
    try:
        wait_for(lambda: rows_written(out) >= 3, 90, "the run to start")
        assert list(private_tmp.glob("capsule-ib.*")), "no socket directory while running"
        proc.kill()
        proc.wait(10)
        wait_for(lambda: not processes_mentioning(private_tmp), 20, "the server to exit")
    finally:
        kill_group(proc)
    assert_no_orphans(private_tmp)


@pytest.mark.parametrize("discretisation", ["q2-p1disc", "q2-q1"])
def test_cross_check_of_the_ci_case(capsule_bin, private_tmp, tmp_path, discretisation):
    case = write_case(tmp_path / f"{discretisation}.toml", discretisation=discretisation)
    out = tmp_path / "cc"
    run = subprocess.run([capsule_bin, "cross-check", case, "--out", out, "--quiet"],
                         capture_output=True, text=True, env=env_for(capsule_bin, private_tmp),
                         timeout=180)
    assert run.returncode == 0, run.stdout + run.stderr
    assert "cross-check passed" in run.stdout
    report = json.loads((out / "cross_check.json").read_text())
    got = {c["quantity"]: c["relative_difference"] for c in report["comparisons"]}
    assert got["single-phase ΔP"] <= 1e-8
    assert got["peak ΔP"] <= 1e-6 and got["ΔP(t)"] <= 1e-6
    assert set(got) >= {"area", "front x", "rear x", "peak time", "membrane positions"}
    assert all(c["passed"] for c in report["comparisons"]) and report["passed"]
    # the two runs really used the two fluids and this discretisation
    for which in ("rust", "fenicsx"):
        assert read_summary(out / which)["fluid"] == f"{which} {discretisation}"
    assert_no_orphans(private_tmp)


def passed_cross_check(capsule_bin, private_tmp, case, out):
    """`capsule cross-check CASE --out OUT` must exit 0; its report and the relative
    difference of each compared quantity."""
    run = subprocess.run([capsule_bin, "cross-check", case, "--out", out, "--quiet"],
                         capture_output=True, text=True, env=env_for(capsule_bin, private_tmp),
                         timeout=180)
    assert run.returncode == 0, run.stdout + run.stderr
    report = json.loads((out / "cross_check.json").read_text())
    return report, {c["quantity"]: c["relative_difference"] for c in report["comparisons"]}


@pytest.mark.parametrize("name, shift", [("fig3_coarse", -1.96e-3), ("capsule_full", -1.42e-3)])
def test_cross_check_with_the_kink_correction(capsule_bin, private_tmp, tmp_path, name, shift):
    """``coupling.kink_correction = "local"`` lives in the coupling, so both fluids get the
    same corrected membrane velocity, on a half ring (the CI case) and on a closed one (the
    full-channel CI case): the cross-check passes at its tolerances while the correction moves
    the final ΔP by ``shift`` (−0.196 %, −0.142 % with `c` from the cells' shape: a thousand
    times the tolerance) against the uncorrected run."""
    plain_case = REPO / "cases" / "ci" / f"{name}.toml"
    case = tmp_path / "kink.toml"
    case.write_text(plain_case.read_text() + '\n[coupling]\nkink_correction = "local"\n')
    out = tmp_path / "cc"
    report, got = passed_cross_check(capsule_bin, private_tmp, case, out)
    assert got["peak ΔP"] <= 1e-6 and got["ΔP(t)"] <= 1e-6 and got["membrane positions"] <= 1e-6
    assert report["passed"]
    plain = tmp_path / "plain"
    subprocess.run([capsule_bin, "run", plain_case, "--fluid", "rust", "--out", plain, "--quiet"],
                   check=True, capture_output=True)
    p_plain = read_timeseries(plain)[-1]["inlet_pressure_pa"]
    for which in ("rust", "fenicsx"):
        assert read_summary(out / which)["settings"]["coupling"]["kink_correction"] == "local"
        p = read_timeseries(out / which)[-1]["inlet_pressure_pa"]
        assert abs(p / p_plain - 1 - shift) < 0.2 * abs(shift), (which, p, p_plain)
    assert_no_orphans(private_tmp)


@pytest.mark.parametrize("name, shift", [("fig3_coarse", 2.31e-3), ("capsule_full", 2.29e-4)])
def test_cross_check_with_the_quasi_interpolating_spline(capsule_bin, private_tmp, tmp_path, name,
                                                         shift):
    """``coupling.stream_spline = "quasi-interpolating"`` (with the kink correction, whose
    ``c`` is the spline's own): both fluids build the same B-spline operators, on the half
    channel's odd axis and on the full channel's two walls, so the cross-check passes at its
    tolerances (4e-13 seen), while the spline moves the final ΔP by ``shift`` (+0.231 %,
    +0.023 %: over two hundred times the tolerance) against the interpolating spline."""
    plain = (REPO / "cases" / "ci" / f"{name}.toml").read_text()
    interpolating = tmp_path / "interpolating.toml"
    interpolating.write_text(plain + '\n[coupling]\nkink_correction = "local"\n')
    case = tmp_path / "quasi.toml"
    case.write_text(plain + '\n[coupling]\nkink_correction = "local"\n'
                    'stream_spline = "quasi-interpolating"\n')
    out = tmp_path / "cc"
    report, got = passed_cross_check(capsule_bin, private_tmp, case, out)
    assert got["peak ΔP"] <= 1e-6 and got["ΔP(t)"] <= 1e-6 and got["membrane positions"] <= 1e-6
    assert report["passed"]
    base = tmp_path / "base"
    subprocess.run([capsule_bin, "run", interpolating, "--fluid", "rust", "--out", base,
                    "--quiet"], check=True, capture_output=True)
    p_base = read_timeseries(base)[-1]["inlet_pressure_pa"]
    for which in ("rust", "fenicsx"):
        coupling = read_summary(out / which)["settings"]["coupling"]
        assert coupling["stream_spline"] == "quasi-interpolating"
        p = read_timeseries(out / which)[-1]["inlet_pressure_pa"]
        assert abs(p / p_base - 1 - shift) < 0.1 * abs(shift), (which, p, p_base)
    assert_no_orphans(private_tmp)


@pytest.mark.parametrize("name", ["law_neo_hookean", "law_skalak", "bending"])
def test_cross_check_of_the_membrane_law_ci_cases(capsule_bin, private_tmp, tmp_path, name):
    """The CI-sized membrane-law scenes (cases/ci/<name>.toml): the forces of the neo-Hookean
    and Skalak laws and of the bending energy are the membrane's, so both fluids must follow
    them to rounding, as for the Hookean CI case."""
    case = REPO / "cases" / "ci" / f"{name}.toml"
    out = tmp_path / "cc"
    report, got = passed_cross_check(capsule_bin, private_tmp, case, out)
    assert got["peak ΔP"] <= 1e-6 and got["ΔP(t)"] <= 1e-6 and got["membrane positions"] <= 1e-6
    assert report["passed"]
    for which in ("rust", "fenicsx"):
        settings = read_summary(out / which)["settings"]["capsules"][0]
        assert (settings["law"], settings["bending_modulus"] > 0) == {
            "law_neo_hookean": ("neo-hookean", False), "law_skalak": ("skalak", False),
            "bending": ("hookean", True)}[name]
    assert_no_orphans(private_tmp)


@pytest.mark.parametrize("name", ["two_throats", "asymmetric_throat"])
def test_cross_check_of_the_wall_profile_ci_cases(capsule_bin, private_tmp, tmp_path, name):
    """The CI-sized wall-profile scenes (cases/ci/<name>.toml): two cosine throats in series
    and a wall from a table. Both fluids build the same mesh and evaluate the same wall (the
    table's cubic Hermite through the stream-function sampling's map), so the single-phase
    pressure, ΔP(t) and the membrane must agree to rounding."""
    case = REPO / "cases" / "ci" / f"{name}.toml"
    out = tmp_path / "cc"
    report, got = passed_cross_check(capsule_bin, private_tmp, case, out)
    assert got["single-phase ΔP"] <= 1e-12, got
    assert got["ΔP(t)"] <= 1e-6 and got["membrane positions"] <= 1e-6, got
    assert report["passed"]
    for which in ("rust", "fenicsx"):
        profile = read_summary(out / which)["settings"]["channel"]["profile"]
        assert profile["kind"] == {"two_throats": "cosine", "asymmetric_throat": "table"}[name]
    assert_no_orphans(private_tmp)


def test_cross_check_of_the_capsule_train_ci_case(capsule_bin, private_tmp, tmp_path):
    """The CI-sized train (cases/ci/train.toml): two capsules whose contact repulsion acts
    from the first step; it is the membrane's, so both fluids follow it to rounding, and both
    runs carry the per-capsule columns and summaries."""
    import csv

    case = REPO / "cases" / "ci" / "train.toml"
    out = tmp_path / "cc"
    report, got = passed_cross_check(capsule_bin, private_tmp, case, out)
    assert got["peak ΔP"] <= 1e-6 and got["ΔP(t)"] <= 1e-6 and got["membrane positions"] <= 1e-6
    assert report["passed"]
    for which in ("rust", "fenicsx"):
        summary = read_summary(out / which)
        assert len(summary["settings"]["capsules"]) == 2 and len(summary["capsules"]) == 2
        rows = list(csv.DictReader(open(out / which / "timeseries.csv")))
        gap = [float(r["c2_rear_x_m"]) - float(r["c1_front_x_m"]) for r in rows]
        # the 30 µm gap is inside the 55.6 µm range: the capsules are pushed apart
        assert abs(gap[0] - 30e-6) < 1e-9 and gap[-1] > gap[0], gap
        total = sum(float(rows[-1][f"c{k}_area_m2"]) for k in (1, 2))
        assert abs(total - float(rows[-1]["area_m2"])) <= 1e-15 * total
    assert_no_orphans(private_tmp)


def test_cross_check_exits_1_above_the_tolerance(capsule_bin, private_tmp, tmp_path):
    out = tmp_path / "cc"
    run = subprocess.run([capsule_bin, "cross-check", CI_CASE, "--out", out, "--quiet",
                          "--tolerance-pressure", "1e-300"],
                         capture_output=True, text=True, env=env_for(capsule_bin, private_tmp),
                         timeout=180)
    assert run.returncode == 1, run.stdout + run.stderr
    assert "FAIL" in run.stdout and "cross-check FAILED" in run.stdout
    report = json.loads((out / "cross_check.json").read_text())
    assert not report["passed"]
    assert_no_orphans(private_tmp)


def test_sigint_to_cross_check_leaves_no_fluid_server(capsule_bin, private_tmp, tmp_path):
    # capsule itself spawned the server (fluid::server_process): Ctrl-C kills capsule without
    # destructors; the server, in its own process group, must still go (PR_SET_PDEATHSIG).
    case = write_case(tmp_path / "long.toml", end=0.1, fields_every=0, snapshots_every=100)
    out = tmp_path / "cc"
    # SIGINT's default action in the child, as on a terminal: a test run started as a
    # background job of a non-interactive shell (`./test &`) inherits SIGINT ignored, and
    # the cross-check then ran to its end and exited 0 (seen 2026-12-18).
    proc = subprocess.Popen([capsule_bin, "cross-check", case, "--out", out, "--quiet"],
                            env=env_for(capsule_bin, private_tmp), start_new_session=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    try:
        wait_for(lambda: rows_written(out / "fenicsx") >= 3, 120, "the fenicsx run to start")
        assert server_pid(private_tmp), "no fluid server running"
        os.killpg(proc.pid, signal.SIGINT)
        proc.communicate(timeout=20)
        wait_for(lambda: not processes_mentioning(private_tmp), 8, "the server to exit")
    finally:
        kill_group(proc)
        for p in processes_mentioning(private_tmp):
            os.kill(p, signal.SIGKILL)
    assert proc.returncode == -signal.SIGINT
    assert read_summary(out / "fenicsx")["complete"] is False


def test_capsule_run_starts_and_tears_down_its_own_server_without_an_endpoint(
        capsule_bin, private_tmp, tmp_path):
    env = env_for(capsule_bin, private_tmp)
    out_f, out_r = tmp_path / "fenicsx", tmp_path / "rust"
    run = subprocess.run([capsule_bin, "run", CI_CASE, "--fluid", "fenicsx", "--out", out_f,
                          "--quiet"], capture_output=True, text=True, env=env, timeout=180)
    assert run.returncode == 0, run.stderr
    subprocess.run([capsule_bin, "run", CI_CASE, "--fluid", "rust", "--out", out_r, "--quiet"],
                   check=True, capture_output=True, env=env)
    assert_no_orphans(private_tmp)
    assert not processes_mentioning(out_f), "the server outlived the run"
    sf, sr = read_summary(out_f), read_summary(out_r)
    assert sf["complete"] and sf["fluid"].startswith("fenicsx"), sf
    assert abs(sf["peak_pressure_pa"] - sr["peak_pressure_pa"]) <= 1e-9 * sr["peak_pressure_pa"]
    assert (out_f / "mesh" / "mesh.msh").exists()
    assert "shutdown after" in (out_f / "fluid.log").read_text()


def test_cross_check_of_the_full_channel_ci_case(capsule_bin, private_tmp, tmp_path):
    """cases/ci/single_phase_full.toml: the single-phase flow in the full channel (wall on both
    sides, 18 × 81 cells). Both fluids build the full mesh and agree on its steady ΔP to
    rounding, and that ΔP is the half channel's (single_phase_coarse.toml, the same scene)
    to 1e-10: the full channel's flow is the half channel's and its mirror image."""
    results = {}
    for name in ("single_phase_full", "single_phase_coarse"):
        out = tmp_path / name
        run = subprocess.run([capsule_bin, "cross-check", REPO / "cases" / "ci" / f"{name}.toml",
                              "--out", out, "--quiet"], capture_output=True, text=True,
                             env=env_for(capsule_bin, private_tmp), timeout=180)
        assert run.returncode == 0, run.stdout + run.stderr
        report = json.loads((out / "cross_check.json").read_text())
        got = {c["quantity"]: c["relative_difference"] for c in report["comparisons"]}
        assert got["single-phase ΔP"] <= 1e-12, got
        assert report["passed"]
        for which in ("rust", "fenicsx"):
            summary = read_summary(out / which)
            domain = summary["settings"]["channel"]["domain"]
            assert domain == {"single_phase_full": "full", "single_phase_coarse": "auto"}[name]
            results[name, which] = summary["single_phase_pressure_pa"]
    for which in ("rust", "fenicsx"):
        full, half = results["single_phase_full", which], results["single_phase_coarse", which]
        assert abs(full / half - 1) < 1e-10, (which, full, half)
    assert_no_orphans(private_tmp)


def test_cross_check_of_the_capsule_in_the_full_channel_ci_case(capsule_bin, private_tmp,
                                                                 tmp_path):
    """cases/ci/capsule_full.toml: a capsule 0.3·Hs off the axis, so "auto" takes the full
    channel and the capsule is a closed ring of 2(60 − 1) = 118 nodes (both walls, no symmetry
    plane). Both fluids take the ring's points above and below the axis and agree on the run
    to 1e-8 (measured: ΔP(t) 4.9e-13, positions 1.6e-15); the runs carry the centroid's y."""
    import csv

    case = REPO / "cases" / "ci" / "capsule_full.toml"
    out = tmp_path / "cc"
    report, got = passed_cross_check(capsule_bin, private_tmp, case, out)
    assert report["passed"]
    for q in ("single-phase ΔP", "ΔP(t)", "peak ΔP", "area", "membrane positions"):
        assert got[q] <= 1e-8, (q, got)
    for which in ("rust", "fenicsx"):
        summary = read_summary(out / which)
        assert summary["complete"] and summary["domain"] == "full", summary["domain_reason"]
        assert "off the axis" in summary["domain_reason"]
        rows = list(csv.DictReader(open(out / which / "timeseries.csv")))
        y = [float(r["c1_centroid_y_m"]) for r in rows]
        assert abs(y[0] - 0.15e-3) < 1e-15 and all(0.14e-3 < v < 0.16e-3 for v in y), y
        points = (out / which / "membrane" / "membrane_000030.csv").read_text().splitlines()
        assert len(points) == 1 + 118
    assert_no_orphans(private_tmp)
