"""Speed vs accuracy (issue 6): the peak ΔP of the coarse Fig. 3 scene against mesh (with the
membrane points refined with it), membrane points alone, dt, discretisation, coupling tolerance
and the area correction; error against a Richardson-extrapolated reference, area drift, wall
time; a Pareto plot and a table. The ``fenicsx*`` series run the FEniCSx fluid coupled over
ZeroMQ (`capsule run --fluid fenicsx`), the others the pure-Rust fluid.

    /usr/bin/python3 studies/accuracy/accuracy.py run --capsule /tmp/capsule-study \\
        --base cases/studies/fig3_coarse_study.toml --out results/accuracy [--only mesh] \\
        [--jobs 2]
    /usr/bin/python3 studies/accuracy/accuracy.py adopt results/accuracy_486x54/runs/* \\
        --out results/accuracy        # runs made by `capsule sweep` with the same cases
    /usr/bin/python3 studies/accuracy/accuracy.py report results/accuracy \\
        --figure docs/figures/accuracy_pareto.png --table results/accuracy/table.md

All runs end at ``END_S`` = 0.9 s (the peak is near 0.58 s on the coarse mesh) and start from
rest, as the paper, with the start-up excluded from the peak by `capsule run`'s rule. The
references (:func:`richardson`) are stated in the table:

- space: the mesh series nx×ny = 81×9, 122×14, 162×18, 243×27, 486×54 with 80, 120, 160, 238,
  476 points
  (spacing ≈ 0.6 × the smallest cell), at dt = 1 ms, without and with the area correction.
  Neither series converges cleanly enough for Richardson (reported anyway); they approach the
  limit from opposite sides, so the reference is the midpoint of the two finest, with half
  their gap as its uncertainty;
- time: dt = 2, 1, 0.5, 0.25 ms on 81×9, extrapolated the same way.
A setting's error is |peak − reference| / reference, with the reference of the series it
belongs to (space for everything at dt = 1 ms; time — the dt error alone on 81×9 — for the dt
series).
"""

import argparse
import concurrent.futures
import json
import math
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "stability"))
import runner  # noqa: E402

END_S = 0.9
MESHES = [(81, 9, 80), (122, 14, 120), (162, 18, 160), (243, 27, 238), (486, 54, 476)]
# The old transfer and accelerator (before issue 10): Q2-basis sampling, IQN-ILS.
BASIS = {"coupling.sampling": "basis", "coupling.scheme": "iqn-ils"}
# What a case with one of the other elements gets by default: the basis sampling, IQN-IMVJ.
BASIS_DEFAULT = {"coupling.sampling": "basis"}
SERIES = {
    # The base: stream-function sampling, adjoint spreading, IQN-IMVJ (the defaults).
    "mesh": [(f"mesh={nx}x{ny}_pts={pts}", {"mesh.nx": nx, "mesh.ny": ny, "capsule.points": pts})
             for nx, ny, pts in MESHES],
    # The base with the local kink correction (docs/STUDIES.md §3, "A local correction of the
    # kink"): judged against the references of the other series, never part of them.
    "kink": [(f"kink_mesh={nx}x{ny}_pts={pts}", {"coupling.kink_correction": "local",
                                                 "mesh.nx": nx, "mesh.ny": ny,
                                                 "capsule.points": pts})
             for nx, ny, pts in MESHES],
    # The same meshes with the basis sampling: the independent series of the space reference.
    "basis": [(f"basis_mesh={nx}x{ny}_pts={pts}", dict(BASIS, **{"mesh.nx": nx, "mesh.ny": ny,
                                                                 "capsule.points": pts}))
              for nx, ny, pts in MESHES],
    "area_correction": [(f"area_correction_mesh={nx}x{ny}",
                         dict(BASIS, **{"capsule.area_correction": True, "mesh.nx": nx,
                                        "mesh.ny": ny, "capsule.points": pts}))
                        for nx, ny, pts in MESHES[:4]],
    "dt": [(f"dt={dt:g}", {"time.dt": dt}) for dt in (2e-3, 1e-3, 5e-4, 2.5e-4)],
    "dt bdf2": [(f"bdf2_dt={dt:g}", {"time.dt": dt, "fluid.time_scheme": "bdf2"})
                for dt in (2e-3, 1e-3, 5e-4, 2.5e-4)],
    "points": [(f"pts={p}", {"capsule.points": p}) for p in (40, 160)],
    # Elements whose cells do not conserve mass: with the basis sampling, their default
    # (docs/PHYSICS.md §7), then, as measured first, with the stream function ("ψ": its wall
    # value needs equal column fluxes, which these elements do not give).
    "discretisation": [(f"disc=q2-q1_basis_mesh={nx}x{ny}",
                        dict(BASIS_DEFAULT, **{"fluid.discretisation": "q2-q1", "mesh.nx": nx,
                                       "mesh.ny": ny, "capsule.points": pts}))
                       for nx, ny, pts in MESHES[:3]],
    "discretisation ψ": [(f"disc=q2-q1_mesh={nx}x{ny}", {"fluid.discretisation": "q2-q1",
                                                        "mesh.nx": nx, "mesh.ny": ny,
                                                        "capsule.points": pts})
                         for nx, ny, pts in MESHES[:3]],
    # The FEniCSx fluid, coupled over ZeroMQ (`capsule run --fluid fenicsx`): the same
    # Q2–P1disc (its cost next to the Rust one's), and the two elements only FEniCSx has.
    "fenicsx": [(f"fenicsx_mesh={nx}x{ny}", {"mesh.nx": nx, "mesh.ny": ny, "capsule.points": pts})
                for nx, ny, pts in MESHES[:2]],
    "fenicsx q3-q2": [(f"fenicsx_disc=q3-q2_basis_mesh={nx}x{ny}",
                       dict(BASIS_DEFAULT, **{"fluid.discretisation": "q3-q2", "mesh.nx": nx,
                                      "mesh.ny": ny, "capsule.points": pts}))
                      for nx, ny, pts in MESHES[:2]],
    "fenicsx q1-q1-gls": [(f"fenicsx_disc=q1-q1-gls_basis_mesh={nx}x{ny}",
                           dict(BASIS_DEFAULT, **{"fluid.discretisation": "q1-q1-gls", "mesh.nx": nx,
                                          "mesh.ny": ny, "capsule.points": pts}))
                          for nx, ny, pts in MESHES[:2]],
    "fenicsx q3-q2 ψ": [(f"fenicsx_disc=q3-q2_mesh={nx}x{ny}",
                         {"fluid.discretisation": "q3-q2", "mesh.nx": nx, "mesh.ny": ny,
                          "capsule.points": pts}) for nx, ny, pts in MESHES[:2]],
    "fenicsx q1-q1-gls ψ": [(f"fenicsx_disc=q1-q1-gls_mesh={nx}x{ny}",
                             {"fluid.discretisation": "q1-q1-gls", "mesh.nx": nx,
                              "mesh.ny": ny, "capsule.points": pts})
                            for nx, ny, pts in MESHES[:2]],
    "tolerance": [(f"tol={tol:g}", {"coupling.tolerance": tol}) for tol in (1e-2, 1e-4)],
    # The coupling's cost (issue 11): IQN-ILS against the default IQN-IMVJ on the same
    # sampling, the linear predictor, and the softer capsule (Ca_s = 0.02), on the coarse and
    # the paper mesh.
    "coupling": [(f"{name}_mesh={nx}x{ny}", dict(ov, **{"mesh.nx": nx, "mesh.ny": ny,
                                                        "capsule.points": pts}))
                 for name, ov in (("ils", {"coupling.scheme": "iqn-ils"}),
                                  ("linear_predictor", {"coupling.predictor": "linear-velocity"}),
                                  ("ca0.02", {"capsule.capillary_number": 0.02}),
                                  ("ca0.02_tol=0.01", {"capsule.capillary_number": 0.02,
                                                       "coupling.tolerance": 1e-2}))
                 for nx, ny, pts in (MESHES[0], MESHES[3])],
}


def fluid_of(series):
    return "fenicsx" if series.startswith("fenicsx") else "rust"


def run(args):
    """Run every series' runs not yet in OUT/results.json (``--jobs`` at a time; a FEniCSx run
    is two processes, the membrane and the server, that take turns)."""
    base = runner.load_case(args.base)
    out = Path(args.out)
    path = out / "results.json"
    records = json.loads(path.read_text()) if path.is_file() else []
    done = {r["run"]: r for r in records if r["class"] in ("converged", "recovered")}
    todo = [(series, rid, dict(ov, **{"time.end": END_S}))
            for series, items in SERIES.items()
            if any(series.startswith(only) for only in args.only.split(","))
            for rid, ov in items if rid not in done or args.force]

    def one(item):
        series, rid, ov = item
        rec = runner.run_case(args.capsule, base, ov, out / rid, args.timeout,
                              fluid=fluid_of(series))
        rec["series"] = series
        return rec

    with concurrent.futures.ThreadPoolExecutor(max_workers=args.jobs) as pool:
        for rec in pool.map(one, todo):
            print(f"{rec['run']:34s} {rec['class']:10s} peak {rec['peak_pressure_pa']} "
                  f"drift {rec['area_drift_final']} wall {rec['wall_time_s']}", flush=True)
            records = [r for r in records if r["run"] != rec["run"]] + [rec]
            path.write_text(json.dumps(records, indent=1))
    return 0


def flatten(table, prefix=""):
    flat = {}
    for k, v in table.items():
        if isinstance(v, dict):
            flat.update(flatten(v, f"{prefix}{k}."))
        else:
            flat[f"{prefix}{k}"] = v
    return flat


def adopt(args):
    """Add finished runs made elsewhere (e.g. by `capsule sweep`) to OUT/results.json under the
    series run whose case they are: every key of the run's case.toml must equal the base with
    that run's overrides (the name and output directory aside), else the run is refused."""
    base = runner.load_case(args.base)
    out = Path(args.out)
    path = out / "results.json"
    records = json.loads(path.read_text()) if path.is_file() else []
    ignore = {"name", "output.dir"}
    # Keys a study run may leave to `capsule run`'s default and a sweep may state.
    defaults = {"capsule.area_correction": False}
    status = 0
    for run_dir in map(Path, args.run_dirs):
        case = dict(defaults, **flatten(runner.load_case(run_dir / "case.toml")))
        match = None
        for series, items in SERIES.items():
            for rid, ov in items:
                ov = dict(ov, **{"time.end": END_S})
                want = dict(defaults, **flatten(runner.make_case(base, ov, rid)))
                keys = (set(want) | set(case)) - ignore
                if all(want.get(k) == case.get(k) for k in keys):
                    match = (series, rid, ov)
        if match is None:
            print(f"{run_dir}: its case.toml is no run of the study (base {args.base})",
                  file=sys.stderr)
            status = 2
            continue
        series, rid, ov = match
        rec = runner.record(run_dir, ov, 0, "", False, END_S)
        rec.update(run=rid, series=series, fluid=fluid_of(series), adopted_from=str(run_dir))
        records = [r for r in records if r["run"] != rid] + [rec]
        print(f"{run_dir} → {rid} ({series}): {rec['class']}, peak {rec['peak_pressure_pa']}")
    out.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(records, indent=1))
    return status


def value(rec, key):
    return rec["overrides"].get(key)


def gci(series, key="mesh.nx"):
    """Celik et al. (2008) on the three finest runs of a series (the procedure of `capsule
    converge`, rust-app/src/converge/gci.rs): h ∝ 1/nx (or dt), the observed order p from the
    fixed point p = |ln|ε32/ε21| + q(p)|/ln r21, the extrapolate and the fine-level GCI
    (F_s = 1.25), relative. Returns (extrapolate, p, gci) or None when the three do not converge
    monotonically."""
    runs = sorted(series, key=lambda r: -value(r, key) if key == "mesh.nx" else value(r, key))
    if len(runs) < 3:
        return None
    f1, f2, f3 = (r["peak_pressure_pa"] for r in runs[:3])
    h = [1.0 / value(r, key) if key == "mesh.nx" else value(r, key) for r in runs[:3]]
    r21, r32 = h[1] / h[0], h[2] / h[1]
    e21, e32 = f2 - f1, f3 - f2
    if e21 == 0 or e32 / e21 <= 0:
        return None
    ratio = math.log(abs(e32 / e21))
    p = 1.0  # the fixed point is started at the method's order (0 would divide by zero)
    for _ in range(200):
        q = math.log((r21 ** p - 1) / (r32 ** p - 1))
        p_next = abs(ratio + q) / math.log(r21)
        if abs(p_next - p) < 1e-12:
            break
        p = p_next
    rp = r21 ** p
    return (rp * f1 - f2) / (rp - 1), p, 1.25 * abs(e21 / f1) / (rp - 1)


def space_reference(basis, mesh):
    """The space reference of the peak: the Richardson extrapolate of the **basis** series
    (Q2-basis sampling, IQN-ILS, no area correction) on its three finest meshes, its GCI the
    uncertainty — a series independent of the stream-function runs it judges. The
    stream-function series' own extrapolate is reported beside it as a consistency check.
    Returns (reference, relative uncertainty, report lines)."""
    lines = []
    own = gci(mesh)
    if own:
        lines.append(f"The stream-function series' own Richardson extrapolate (three finest): "
                     f"{own[0]:.6f} Pa, observed order {own[1]:.2f}, GCI {own[2]:.1e}.")
    est = gci(basis)
    if est is None:
        ref = basis[-1]["peak_pressure_pa"] if basis else math.nan
        lines.append(f"**Space reference**: the basis series does not converge monotonically on "
                     f"its finest three: its finest run ({ref:.6f} Pa), uncertainty unknown.")
        return ref, math.nan, lines
    ref, p, unc = est
    lines.append(f"**Space reference**: the Richardson extrapolate of the basis series (Q2-basis "
                 f"sampling, IQN-ILS, no area correction) on its three finest meshes, "
                 f"{ref:.6f} Pa, observed order {p:.2f} (the method's is 1), its GCI "
                 f"{unc:.1e} (relative) the uncertainty. Errors below it are not resolved.")
    if own:
        d = abs(own[0] - ref) / ref
        lines.append(f"The two series' extrapolates differ by {d:.1e}, "
                     f"{'inside' if d <= unc + own[2] else 'outside'} their GCIs.")
    return ref, unc, lines


def pairs(mesh, corrected):
    """A derived setting: the mean of the peaks with and without the area correction on the
    same mesh (the two errors are of opposite sign and nearly equal size); its cost is the two
    runs'."""
    out = []
    for m in mesh:
        for c in corrected:
            if value(m, "mesh.nx") == value(c, "mesh.nx"):
                out.append({
                    "series": "pair mean", "run": f"pair_mesh={value(m, 'mesh.nx')}x"
                    f"{value(m, 'mesh.ny')}", "overrides": m["overrides"],
                    "peak_pressure_pa": 0.5 * (m["peak_pressure_pa"] + c["peak_pressure_pa"]),
                    "peak_time_s": 0.5 * (m["peak_time_s"] + c["peak_time_s"]),
                    "area_drift_final": None,
                    "mean_coupling_iterations": 0.5 * (m["mean_coupling_iterations"] +
                                                       c["mean_coupling_iterations"]),
                    "wall_time_s": m["wall_time_s"] + c["wall_time_s"]})
    return out


def report(args):
    out = Path(args.results)
    records = [r for r in json.loads((out / "results.json").read_text())
               if r["class"] in ("converged", "recovered")]
    for r in records:  # records written before the solves were kept: from the run's summary
        summary = out / r["run"] / "summary.json"
        if summary.is_file() and (r.get("fluid_solves") is None or "peak_after_retry" not in r):
            saved = json.loads(summary.read_text())
            r["fluid_solves"] = saved.get("fluid_solves")
            r["peak_after_retry"] = saved.get("peak_after_retry")
    by = {r["run"]: r for r in records}
    series = {name: [by[rid] for rid, _ in items if rid in by] for name, items in SERIES.items()}
    # The coupling series is a cost study (another scene at Ca_s = 0.02): its own table below.
    records = [r for r in records if r.get("series") != "coupling"]
    mesh, basis, dts = series["mesh"], series["basis"], series["dt"]
    lines = []
    if args.reference:
        # A reference measured elsewhere (e.g. the basis series of an earlier study, whose
        # 486×54 run alone takes most of an hour), stated with its own uncertainty.
        ref_space, ref_unc = args.reference
        if basis:
            print("report: --reference given, the basis series here is not used for it",
                  file=sys.stderr)
        lines.append(f"**Space reference** (stated, `--reference`): {ref_space:.6f} Pa, "
                     f"uncertainty {ref_unc:.1e} (relative).")
        own = gci(mesh)
        if own:
            lines.append(f"The stream-function series' own Richardson extrapolate (three "
                         f"finest): {own[0]:.6f} Pa, observed order {own[1]:.2f}, GCI "
                         f"{own[2]:.1e}.")
    else:
        ref_space, ref_unc, ref_lines = space_reference(basis, mesh)
        lines += ref_lines
    # The old recipe, for comparison: the mean of a basis run and an area-corrected one.
    records += pairs(basis, series["area_correction"])
    ref_time = math.nan
    for name in ("dt", "dt bdf2"):
        est = gci(series[name], key="time.dt")
        if est:
            expected = 2.0 if name == "dt bdf2" else 1.0
            sane = 0.5 * expected <= est[1] <= 1.5 * expected
            lines.append(f"Time: {name} series on 81×9 (dt = 2, 1, 0.5, 0.25 ms), Richardson on "
                         f"the three smallest dt: peak ΔP* = {est[0]:.6f} Pa, observed order "
                         f"{est[1]:.2f}, GCI {est[2]:.1e}" + ("." if sane else
                         f" — the order is not the scheme's ({expected:g}): the differences "
                         f"are not a dt error but noise (e.g. the coupling tolerance's), and "
                         f"the GCI means nothing."))
            if name == "dt":
                ref_time = est[0]
    if not math.isfinite(ref_time) and dts:
        ref_time = min(dts, key=lambda r: value(r, "time.dt"))["peak_pressure_pa"]
        lines.append(f"Time reference: the smallest dt run ({ref_time:.6f} Pa).")
    # The space reference is the h → 0 limit at the base dt: the dt error of the base dt
    # (measured on 81×9) is added to every worst case but the dt series' own.
    base_dt = [r for r in dts if value(r, "time.dt") == 1e-3]
    dt_error = abs(base_dt[0]["peak_pressure_pa"] - ref_time) / ref_time if base_dt else 0.0
    lines.append(f"dt error at dt = 1 ms (on 81×9): {dt_error:.1e}, added to the worst cases.")
    lines += ["", "| series | run | peak ΔP (Pa) | peak t (s) | error vs reference | "
              "worst case (+ reference uncertainty + dt error) | area drift final | "
              "mean iter. | fluid solves | wall (s) |",
              "|---|---|---|---|---|---|---|---|---|---|"]
    for r in records:
        ref = ref_time if r["series"].startswith("dt") else ref_space
        q = r["peak_pressure_pa"]
        r["rel_error"] = abs(q - ref) / ref
        # The figure the accuracy levels below are judged by: the error plus the reference's
        # uncertainty plus the dt error.
        if r["series"].startswith("dt"):
            r["worst_error"] = r["rel_error"]
        else:
            r["worst_error"] = r["rel_error"] + ref_unc + dt_error
        worst = f"{r['worst_error']:.2e}" if not r["series"].startswith("dt") else "(dt only)"
        drift = r["area_drift_final"]
        drift = "—" if drift is None else f"{drift:+.4f}"
        suspect = " (after a retry: a halved step's transient?)" if r.get("peak_after_retry") else ""
        lines.append(f"| {r['series']} | {r['run']} | {q:.6f}{suspect} | "
                     f"{r['peak_time_s']:.3f} | {r['rel_error']:.2e} | {worst} | "
                     f"{drift} | {r['mean_coupling_iterations']:.2f} | "
                     f"{r.get('fluid_solves') or '—'} | {r['wall_time_s']:.1f} |")
    lines.append("")
    # The two fluids on the same case: the FEniCSx Q2–P1disc runs against their Rust twins.
    for r in records:
        twin = next((m for m in mesh if r["series"] == "fenicsx"
                     and m["overrides"] == r["overrides"]), None)
        if twin:
            lines.append(f"- {r['run']}: peak {r['peak_pressure_pa']:.6f} Pa vs the Rust fluid's "
                         f"{twin['peak_pressure_pa']:.6f} (relative difference "
                         f"{abs(r['peak_pressure_pa'] / twin['peak_pressure_pa'] - 1):.1e}), "
                         f"wall {r['wall_time_s']:.1f} s vs {twin['wall_time_s']:.1f} s "
                         f"(run at different moments: the side-by-side ratio is "
                         f"studies/bench_fluids.py's)")
    lines.append("")
    lines += coupling_table(series["coupling"], mesh)
    for level in (1e-2, 1e-3, 1e-4):
        # Settings of the physical model only: the area correction (and the pair mean that
        # uses it) is in the table for comparison, not a recommendation.
        ok = [r for r in records if not r["series"].startswith("dt")
              and r["series"] != "pair mean" and not value(r, "capsule.area_correction")
              and not r.get("peak_after_retry")
              and r["worst_error"] <= level]
        if math.isfinite(ref_unc) and level < ref_unc:
            lines.append(f"- {level:.0e}: not resolvable here (the reference is known to "
                         f"{ref_unc:.1e})")
        elif ok:
            best = min(ok, key=lambda r: r["wall_time_s"])
            lines.append(f"- {level:.0e}: cheapest setting certainly within it: {best['run']} "
                         f"({best['wall_time_s']:.1f} s, error {best['rel_error']:.1e}, at most "
                         f"{best['worst_error']:.1e})")
        else:
            lines.append(f"- {level:.0e}: no run measured here reaches it")
    text = "\n".join(lines) + "\n"
    print(text)
    if args.table:
        Path(args.table).write_text(text)
    if args.figure:
        plot(records, ref_unc, args.figure, args.load)
    return 0


def coupling_table(cost, mesh):
    """Iterations a step per scheme, Ca_s and tolerance, and how far each run's peak is from its
    twin's: the same mesh and scene with IQN-IMVJ at the default tolerance 1e-3."""
    if not cost:
        return []
    lines = ["| run | Ca_s | scheme | predictor | tolerance | mean iter. | peak ΔP (Pa) | "
             "vs its twin | wall (s) |", "|---|---|---|---|---|---|---|---|---|"]
    base = [m for m in mesh if value(m, "mesh.nx") in {value(c, "mesh.nx") for c in cost}]
    for r in base + cost:
        ov = r["overrides"]
        ca = ov.get("capsule.capillary_number", 0.06)
        tol = ov.get("coupling.tolerance", 1e-3)
        twin = next((t for t in base + cost if t is not r
                     and value(t, "mesh.nx") == value(r, "mesh.nx")
                     and t["overrides"].get("capsule.capillary_number", 0.06) == ca
                     and not any(k.startswith("coupling.") for k in t["overrides"])), None)
        diff = (f"{r['peak_pressure_pa'] / twin['peak_pressure_pa'] - 1:+.1e}"
                if twin and r in cost and twin is not r else "—")
        lines.append(f"| {r['run']} | {ca:g} | {ov.get('coupling.scheme', 'iqn-imvj')} | "
                     f"{ov.get('coupling.predictor', 'constant-velocity')} | {tol:g} | {r['mean_coupling_iterations']:.2f} | "
                     f"{r['peak_pressure_pa']:.6f} | {diff} | {r['wall_time_s']:.1f} |")
    return lines + [""]


def plot(records, ref_unc, path, load):
    """The Pareto plot: every setting's error against its wall time."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(9.5, 4.8))
    # The stream function on elements it does not suit is in the table, not in the plot.
    names = [n for n in SERIES if "ψ" not in n and n != "coupling"] + ["pair mean"]
    markers = dict(zip(names, "osD^vP*xhX<>dp"))
    for s in names:
        rs = [r for r in records if r["series"] == s and not r.get("peak_after_retry")]
        if not rs:
            continue
        ax.loglog([r["wall_time_s"] for r in rs], [max(r["rel_error"], 1e-7) for r in rs],
                  markers[s], ls="-" if s in ("mesh", "kink", "dt", "pair mean") else "", label=s)
        for r in rs:
            ov = r["overrides"]
            label = (f"{ov['mesh.nx']}×{ov['mesh.ny']}" if "mesh.nx" in ov
                     else r["run"].split("_")[0])
            ax.annotate(label,
                        (r["wall_time_s"], max(r["rel_error"], 1e-7)), fontsize=6,
                        xytext=(3, 3), textcoords="offset points")
    for level in (1e-2, 1e-3, 1e-4):
        ax.axhline(level, color="gray", lw=0.5)
    if math.isfinite(ref_unc):
        ax.axhspan(1e-6, ref_unc, color="orange", alpha=0.15,
                   label=f"below the reference's uncertainty ({ref_unc:.1e})")
    ax.set_xlabel("wall time (s), 2 cores shared, " + load)
    ax.set_ylabel("|peak ΔP − reference| / reference")
    ax.set_ylim(1e-6, 0.2)
    ax.set_title("coarse Fig. 3 to t = 0.9 s: error vs cost", fontsize=9)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run")
    r.add_argument("--capsule", default="target/release/capsule")
    r.add_argument("--base", default="cases/studies/fig3_coarse_study.toml")
    r.add_argument("--out", default="results/accuracy")
    r.add_argument("--only", default="",
                   help="run only the series whose name starts with this (several: comma-separated)")
    r.add_argument("--force", action="store_true")
    r.add_argument("--timeout", type=float, default=1800.0)
    r.add_argument("--jobs", type=int, default=1)
    d = sub.add_parser("adopt", help="add runs made by `capsule sweep` to results.json")
    d.add_argument("run_dirs", nargs="+")
    d.add_argument("--base", default="cases/studies/fig3_coarse_study.toml")
    d.add_argument("--out", default="results/accuracy")
    p = sub.add_parser("report")
    p.add_argument("results")
    p.add_argument("--figure", default="")
    p.add_argument("--table", default="")
    p.add_argument("--load", default="")
    p.add_argument("--reference", type=float, nargs=2, metavar=("PA", "UNCERTAINTY"),
                   help="the space reference and its relative uncertainty, measured elsewhere "
                        "(instead of the basis series' Richardson limit)")
    args = ap.parse_args(argv)
    return {"run": run, "adopt": adopt, "report": report}[args.cmd](args)


if __name__ == "__main__":
    sys.exit(main())
