"""RESULTS.md, results.json and the PNG plots from the benchmark's records. Nothing here is a
number typed by hand: every figure and every verdict is computed from the records of the run."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import methods
import numpy as np

PEERS = ("blender", "meshlab", "meshlab+refine", "cgal")
LABEL = {m: lab for m, (_, lab) in methods.METHODS.items()}


def _f(x: Any, nd: int = 3) -> str:
    if x is None or (isinstance(x, float) and not np.isfinite(x)):
        return "–"
    if isinstance(x, bool):
        return "yes" if x else "**no**"
    if isinstance(x, (int, np.integer)):
        return str(int(x))
    return f"{x:.{nd}f}"


def _ok(r: dict) -> bool:
    return not r.get("error") and "closed" in r


def _agg(rs: list[dict]) -> dict[str, Any]:
    """Triangle-weighted pooling over cases of one method."""
    rs = [r for r in rs if _ok(r)]
    if not rs:
        return {}
    sk = np.concatenate([r["skew"] for r in rs if len(r.get("skew", []))]) if any(len(r.get("skew", [])) for r in rs) else np.zeros(0)
    dev = [r["dev_rms"] for r in rs if "dev_rms" in r]
    devmax = [r["dev_max"] for r in rs if "dev_max" in r]
    out = {
        "holes": sum(r["holes"] for r in rs),
        "closed": sum(r["closed"] for r in rs),
        "intersecting": sum(r.get("intersecting", 0) for r in rs),
        "nonmanifold": sum(r["nonmanifold"] for r in rs),
        "miswound": sum(r["miswound"] for r in rs),
        "kept": min(r["kept"] for r in rs),
        "min_angle": min((r["min_angle"] for r in rs if "min_angle" in r), default=None),
        "mean_skew": float(sk.mean()) if len(sk) else None,
        "share_skewed": float((sk > 0.5).mean()) if len(sk) else None,
        "dev_rms": float(np.mean(dev)) if dev else None,
        "dev_max": float(np.max(devmax)) if devmax else None,
        "seconds": sum(r.get("seconds", 0.0) for r in rs),
        "n": len(rs),
    }
    return out


CASE_COLS = [
    ("closed", "closed"), ("kept", "orig. faces kept"), ("new_vertices", "new verts"), ("patch_triangles", "patch tris"),
    ("nonmanifold", "non-manifold edges"), ("miswound", "mis-wound edges"), ("intersecting", "intersecting tris"),
    ("min_angle", "min angle °"), ("mean_skew", "mean skew"), ("max_skew", "max skew"), ("share_skewed", "share skew>0.5"),
    ("edge_ratio", "edge / rim edge"), ("dev_rms", "dev RMS / edge"), ("dev_max", "dev max / edge"), ("seconds", "seconds"),
]


def _case_row(r: dict) -> list[str]:
    if r.get("error"):
        return [LABEL[r["method"]]] + [r["error"]] + [""] * (len(CASE_COLS) - 1)
    cells = []
    for key, _ in CASE_COLS:
        v = r.get(key)
        if key == "closed":
            cells.append(f"{r['closed']}/{r['holes']}")
        elif key == "min_angle":
            cells.append(_f(v, 1))
        elif key == "seconds":
            cells.append(_f(v, 3))
        elif key == "kept":
            cells.append(f"{100 * v:.1f}%" if v is not None else "–")
        else:
            cells.append(_f(v))
    return [LABEL[r["method"]]] + cells


def _table(header: list[str], rows: list[list[str]]) -> str:
    out = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    out += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(out)


def _slope(xs: list[float], ys: list[float]) -> float | None:
    x, y = np.asarray(xs, float), np.asarray(ys, float)
    ok = (x > 0) & (y > 0)
    if ok.sum() < 3:
        return None
    return float(np.polyfit(np.log(x[ok]), np.log(y[ok]), 1)[0])


# ------------------------------------------------------------------------------------------- verdicts
def verdicts(records: list[dict]) -> tuple[list[str], list[str]]:
    """Floors of issue 2 (pass/fail with figures) and every case where EAFM is not ahead."""
    by_case: dict[str, dict[str, dict]] = {}
    for r in records:
        by_case.setdefault(r["case"], {})[r["method"]] = r
    behind: list[str] = []
    for case, rs in by_case.items():
        items: list[str] = []
        e = rs.get("eafm")
        if e is None:
            continue
        if not _ok(e):
            behind.append(f"**{case}**: EAFM did not run ({e.get('error')}).")
            continue
        if e["closed"] < e["holes"]:
            st = e.get("notes", {}).get("reasons", [])
            items.append(f"EAFM closed {e['closed']}/{e['holes']} holes" + (f" ({'; '.join(st[:3])})" if st else ""))
        if e.get("intersecting"):
            items.append(f"{e['intersecting']} EAFM patch triangles intersect the mesh")
        if e["nonmanifold"] or e["miswound"]:
            items.append(f"EAFM output has {e['nonmanifold']} non-manifold and {e['miswound']} mis-wound edges")
        rivals = [m for m in PEERS if m in rs] + (["afm"] if rs.get("afm") and rs[next(iter(rs))]["group"] in ("franke",) else [])
        for m in rivals:
            p = rs[m]
            if not _ok(p) or not p.get("patch_triangles"):
                continue
            lab = LABEL[m]
            if p["closed"] > e["closed"]:
                items.append(f"{lab} closes more holes ({p['closed']} vs {e['closed']})")
            for key, name in (("mean_skew", "mean skewness"), ("share_skewed", "share of skewness > 0.5")):
                if e.get(key) is not None and p.get(key) is not None and p[key] < e[key] - 0.002:
                    items.append(f"{lab} has a lower {name} ({p[key]:.3f} vs EAFM {e[key]:.3f})")
            if e.get("min_angle") is not None and p.get("min_angle") is not None and p["min_angle"] > e["min_angle"] + 0.1:
                items.append(f"{lab} has a larger smallest angle ({p['min_angle']:.1f}° vs EAFM {e['min_angle']:.1f}°)")
            if e.get("dev_rms") is not None and p.get("dev_rms") is not None and p["dev_rms"] < 0.99 * e["dev_rms"]:
                items.append(f"{lab} is closer to the true surface (RMS {p['dev_rms']:.4f} vs EAFM {e['dev_rms']:.4f} edge lengths)")
            if m != "afm" and p.get("seconds") is not None and e.get("seconds") is not None and p["seconds"] < e["seconds"] and m == "cgal":
                items.append(f"CGAL is faster ({p['seconds']:.3f} s vs EAFM {e['seconds']:.3f} s)")
        if items:
            behind.append(f"**{case}**: " + "; ".join(items))
    floors: list[str] = []
    scal = sorted([r for r in records if r["group"] == "scaling"], key=lambda r: r["boundary_edges"])
    e500 = next((r for r in scal if r["method"] == "eafm" and 400 <= r["boundary_edges"] <= 600 and _ok(r)), None)
    if e500:
        s = e500["seconds"]
        floors.append(f"{'PASS' if s <= 1.2 else 'FAIL'} — ~500-edge hole filled and faired in {s:.2f} s (floor: about a second, taken as at most 1.2 s).")
    big = [r for r in scal if r["boundary_edges"] >= 400]
    ratios = []
    for r in big:
        if r["method"] != "eafm" or not _ok(r):
            continue
        c = next((q for q in big if q["method"] == "cgal" and q["case"] == r["case"]), None)
        if c and _ok(c):
            ratios.append((r["boundary_edges"], c["seconds"] / max(r["seconds"], 1e-9)))
        elif c and c.get("error"):
            ratios.append((r["boundary_edges"], float("inf")))
    if ratios:
        worst = min(q for _, q in ratios)
        txt = ", ".join(f"{b} edges: {'CGAL hit the limit' if not np.isfinite(q) else f'{q:.2f}×'}" for b, q in ratios)
        floors.append(f"{'PASS' if worst >= 3 else 'FAIL'} — EAFM vs CGAL speed on 400+-edge holes: {txt} (floor: ≥ 3×).")
    es = [r for r in scal if r["method"] == "eafm" and _ok(r) and r["boundary_edges"] >= 100]
    sl = _slope([r["patch_triangles"] for r in es], [r["seconds"] for r in es])
    if sl is not None:
        floors.append(f"{'PASS' if sl <= 1.25 else 'FAIL'} — EAFM time vs patch triangles, fitted log–log slope {sl:.2f} (floor: about linear, ≤ ~1.2; fitted on holes of 100+ edges).")
    # quality vs CGAL over all cases where both ran
    pairs = [(rs["eafm"], rs["cgal"]) for rs in by_case.values() if "eafm" in rs and "cgal" in rs and _ok(rs["eafm"]) and _ok(rs["cgal"])
             and rs["eafm"].get("mean_skew") is not None and rs["cgal"].get("mean_skew") is not None]
    if pairs:
        win, same, losses, apart = 0, 0, [], []
        for e, c in pairs:
            se, sc = _common_skew(e, c), _common_skew(c, e)
            if len(se) == 0 or len(sc) == 0:
                apart.append(e["case"])  # no hole closed by both
                continue
            if len(se) == len(sc) and np.allclose(np.sort(se), np.sort(sc), atol=1e-9):
                same += 1  # the same triangles: holes with no room for a new point
            elif se.mean() < sc.mean() and (se > 0.5).mean() <= (sc > 0.5).mean():
                win += 1
            else:
                losses.append(f"{e['case']} (mean skew {se.mean():.3f} vs {sc.mean():.3f}, share > 0.5 {(se > 0.5).mean():.3f} vs {(sc > 0.5).mean():.3f})")
        floors.append(f"{'PASS' if not losses else 'FAIL'} — patch quality better than CGAL (lower mean skewness and no larger share > 0.5, on the holes both closed) on {win}/{win + same + len(losses)} cases"
                      + (f", the same triangles on {same}" if same else "") + (": behind on " + "; ".join(losses) if losses else "")
                      + (f"; no hole closed by both on {', '.join(apart)}" if apart else "") + ".")
        dev = [(e, c) for e, c in pairs if "dev_rms" in e and "dev_rms" in c]
        if dev:
            worse = [(e, c) for e, c in dev if e["dev_rms"] > c["dev_rms"] + 1e-12]
            floors.append(f"{'PASS' if not worse else 'FAIL'} — deviation from the true surface no worse than CGAL's C1 fairing on {len(dev) - len(worse)}/{len(dev)} ground-truth cases"
                          + (": behind on " + "; ".join(f"{e['case']} ({e['dev_rms']:.4f} vs {c['dev_rms']:.4f})" for e, c in worse) if worse else "") + ".")
    c2 = [(rs["eafm-c2"], rs["cgal-c2"]) for rs in by_case.values() if "eafm-c2" in rs and "cgal-c2" in rs
          and _ok(rs["eafm-c2"]) and _ok(rs["cgal-c2"]) and "dev_rms" in rs["eafm-c2"] and "dev_rms" in rs["cgal-c2"]]
    if c2:  # (an option, not a floor: both tools' curvature-continuous fairing, side by side)
        ahead = sum(1 for e, c in c2 if e["dev_rms"] <= c["dev_rms"] + 1e-12)
        ratio = float(np.exp(np.mean([np.log(e["dev_rms"] / c["dev_rms"]) for e, c in c2 if e["dev_rms"] > 0 and c["dev_rms"] > 0])))
        floors.append(f"(not a floor) EAFM's tri-harmonic fairing against CGAL's C2 fairing: as close or closer to the true surface on {ahead}/{len(c2)} "
                      f"ground-truth cases, geometric mean of the deviation ratio {ratio:.2f}.")
    eall = [r for r in records if r["method"] == "eafm" and _ok(r) and r.get("min_angle") is not None]
    low = [r for r in eall if r["min_angle"] < 10 and (r.get("rim_min_angle") is None or r["rim_min_angle"] >= 20)]
    floors.append(f"{'PASS' if not low else 'FAIL'} — EAFM smallest angle ≥ 10° in {len(eall) - len(low)}/{len(eall)} cases"
                  + (": below in " + ", ".join(f"{r['case']} ({r['min_angle']:.1f}°)" for r in low) + " (where no rim angle is below 20°)" if low else "") + "; cases whose rim has an angle below 20° are exempt.")
    fr = [(rs["eafm"], rs["afm"]) for rs in by_case.values() if "eafm" in rs and "afm" in rs and rs["eafm"]["group"] == "franke"
          and _ok(rs["eafm"]) and _ok(rs["afm"]) and rs["eafm"].get("mean_skew") is not None and rs["afm"].get("mean_skew") is not None]
    if fr:
        win = sum(1 for e, a in fr if e["mean_skew"] <= a["mean_skew"] and e.get("intersecting", 0) <= a.get("intersecting", 0) and e["closed"] >= a["closed"])
        floors.append(f"{'PASS' if win == len(fr) else 'FAIL'} — EAFM ahead of plain AFM (skewness, overlaps, holes closed) on {win}/{len(fr)} thesis-hole cases.")
    return floors, behind


def _common_skew(r: dict, other: dict) -> np.ndarray:
    """Skewness of ``r``'s patch triangles on the holes that both ``r`` and ``other`` closed."""
    if "tri_hole" not in r or "closed_loops" not in other:
        return np.asarray(r["skew"])
    both = np.nonzero(np.asarray(r["closed_loops"]) & np.asarray(other["closed_loops"]))[0]
    return np.asarray(r["skew"])[np.isin(r["tri_hole"], both)]


# ---------------------------------------------------------------------------------------------- plots
def plot_histograms(path: Path, records: list[dict], method_order: list[str]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ms = [m for m in method_order if any(_ok(r) and len(r.get("skew", [])) for r in records if r["method"] == m)]
    if not ms:
        return
    cols = 3
    rows = int(np.ceil(len(ms) / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 2.8 * rows), squeeze=False, sharex=True)
    for ax, m in zip(axes.ravel(), ms, strict=False):
        sk = np.concatenate([r["skew"] for r in records if r["method"] == m and _ok(r) and len(r.get("skew", []))])
        ax.hist(sk, bins=np.linspace(0, 1, 26), color="tab:blue" if m.startswith(("eafm", "afm")) else "tab:gray",
                weights=np.full(len(sk), 1.0 / len(sk)))
        ax.axvline(0.5, color="r", lw=0.8, ls="--")
        ax.set_title(f"{LABEL[m]}\nmean {sk.mean():.3f}, >0.5: {100 * (sk > 0.5).mean():.1f}%", fontsize=9)
        ax.set_ylabel("share of triangles", fontsize=8)
    for ax in axes.ravel()[len(ms):]:
        ax.axis("off")
    for ax in axes[-1]:
        ax.set_xlabel("equiangle skewness")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_scaling(path: Path, records: list[dict], method_order: list[str]) -> dict[str, float | None]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    slopes: dict[str, float | None] = {}
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for m in method_order:
        rs = sorted([r for r in records if r["group"] == "scaling" and r["method"] == m and _ok(r) and r.get("seconds")],
                    key=lambda r: r["boundary_edges"])
        if len(rs) < 2:
            continue
        x = [r["boundary_edges"] for r in rs]
        y = [max(r["seconds"], 1e-5) for r in rs]
        big = [(a, b) for a, b in zip(x, y, strict=True) if a >= 100]
        sl = _slope([a for a, _ in big], [b for _, b in big])
        slopes[m] = sl
        ax.loglog(x, y, "o-", label=f"{LABEL[m]} (slope {sl:.2f})" if sl is not None else LABEL[m],
                  lw=2.2 if m == "eafm" else 1.0)
    ax.set_xlabel("boundary edges of the hole")
    ax.set_ylabel("seconds (fill + fairing)")
    ax.set_title("Time against hole size (same hole shape, rim density)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return slopes


def plot_patches(path: Path, case: str, pic: dict[str, Any], method_order: list[str]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    ms = [m for m in method_order if m in pic]
    if not ms:
        return
    V, F, loops = pic["V"], pic["F"], pic["loops"]
    lp = max(loops, key=len)  # the largest hole
    c = V[lp].mean(axis=0)
    rad = np.linalg.norm(V[lp] - c, axis=1).max() * 1.15
    near = np.linalg.norm(V[F].mean(axis=1) - c, axis=1) < rad
    ctx = F[near]
    # view along the rim's normal
    p = V[lp] - c
    nrm = np.cross(p, np.roll(p, -1, axis=0)).sum(axis=0)
    nrm = -nrm / (np.linalg.norm(nrm) + 1e-30)
    elev = float(np.degrees(np.arcsin(np.clip(nrm[2], -1, 1))))
    azim = float(np.degrees(np.arctan2(nrm[1], nrm[0])))
    cols = 3
    rows = int(np.ceil(len(ms) / cols))
    fig = plt.figure(figsize=(4.3 * cols, 4.0 * rows))
    cmap = plt.get_cmap("RdYlGn_r")
    for i, m in enumerate(ms):
        ax = fig.add_subplot(rows, cols, i + 1, projection="3d")
        ax.add_collection3d(Poly3DCollection(V[ctx], facecolor=(0.85, 0.85, 0.85), edgecolor=(0.5, 0.5, 0.5), linewidths=0.2))
        d = pic[m]
        tri_c = d["Vc"][d["PT"]].mean(axis=1)
        sel = np.linalg.norm(tri_c - c, axis=1) < rad
        ax.add_collection3d(Poly3DCollection(d["Vc"][d["PT"][sel]], facecolors=cmap(np.clip(d["skew"][sel], 0, 1)),
                                             edgecolor="k", linewidths=0.15))
        ax.set_xlim(c[0] - rad, c[0] + rad)
        ax.set_ylim(c[1] - rad, c[1] + rad)
        ax.set_zlim(c[2] - rad, c[2] + rad)
        ax.view_init(elev=elev, azim=azim)
        ax.set_box_aspect((1, 1, 1), zoom=1.7)
        ax.set_axis_off()
        sk = d["skew"][sel]
        ax.set_title(f"{LABEL[m]}\nmean skew {sk.mean():.3f}" if len(sk) else LABEL[m], fontsize=9)
    sm = plt.cm.ScalarMappable(cmap=cmap, norm=plt.Normalize(0, 1))
    fig.colorbar(sm, cax=fig.add_axes((0.9, 0.3, 0.015, 0.4)), label="equiangle skewness")
    fig.subplots_adjust(left=0, right=0.88, bottom=0, top=0.92, wspace=0, hspace=0.08)
    fig.suptitle(f"{case}: largest hole, patches coloured by skewness (green good, red skinny)")
    fig.savefig(path, dpi=100)
    plt.close(fig)


# ----------------------------------------------------------------------------------------------- write
def _scaling_deviation(scal: list[dict], order: list[str]) -> list[str]:
    """The scaling series is one hole on one surface, meshed ever finer: its deviation in surface
    units (not rim edge lengths) shows whether a method converges or was lucky at one density."""
    sizes = sorted({r["boundary_edges"] for r in scal})
    rows = []
    for m in order:
        got = {r["boundary_edges"]: r["dev_rms"] * r["rim_edge"] for r in scal
               if r["method"] == m and _ok(r) and r.get("dev_rms") is not None and r.get("rim_edge")}
        if got:
            rows.append([LABEL[m]] + [f"{1000 * got[b]:.1f}" if b in got else "–" for b in sizes])
    if not rows:
        return []
    return ["### Deviation over the scaling series, in surface units\n",
            "The same hole on Franke's F1 at every rim density: RMS deviation from the true surface in units of 10⁻³ "
            "(the surface spans the unit square), not over the rim edge length. A method whose figure keeps its value as the "
            "mesh gets finer converges; a low figure at one density alone is a discretisation that happened to land near the truth.\n",
            _table(["method"] + [f"{b} edges" for b in sizes], rows), ""]


def write_all(out_dir: Path, records: list[dict], pictures: dict[str, Any], meta: dict[str, Any]) -> None:
    order = [m for m in methods.METHODS if any(r["method"] == m for r in records)]
    plot_histograms(out_dir / "skewness_histograms.png", [r for r in records if r["group"] != "scaling"], order)
    slopes = plot_scaling(out_dir / "time_vs_boundary_edges.png", records, order)
    pics = []
    for k, (case, pic) in enumerate(pictures.items()):
        name = f"patches_{k}_{'analytic' if case.startswith('F') else 'scan'}.png"
        plot_patches(out_dir / name, case, pic, order)
        pics.append((case, name))
    floors, behind = verdicts(records)
    L: list[str] = []
    L.append("# EAFM hole fill — benchmark results\n")
    L.append(f"Generated by `{meta['command']}` on {meta['date']} ({meta['machine']}); whole run {meta['seconds']:.0f} s"
             + (" — **quick mode** (fewer cases)" if meta["quick"] else "") + ".  ")
    L.append(f"Engine: commit {meta.get('engine', 'unknown')}.  ")
    L.append("Versions: " + ", ".join(f"{k} {v}" for k, v in meta["versions"].items()) + f". Per-call time limit {meta['timeout']:.0f} s.\n")
    L.append("Every figure below is computed by `tests/benchmark/` from this run's output; all methods are measured by the same code. "
             "Seconds are the wall time of the filling calls only (on the scaling holes the best of three calls, for those under 10 s"
             + (f"; {' and '.join(alt)} then {meta.get('alternate_rounds', 0)} more calls each, in turn on the same hole, so that"
                " both meet the same moments of the machine" if (alt := meta.get("alternate")) else "")
             + "). Skewness is the equiangle skewness (0 equilateral, 1 degenerate) of the "
             "patch triangles; deviation is the distance from the true surface at patch points (vertices, edge midpoints, centroids), its RMS taken over the "
             "patch's area (each triangle weighted by its area, so the figure does not depend on how finely a method triangulates where), over the "
             "mean rim edge length. 'intersecting tris' counts patch triangles that cross or overlap another triangle of the mesh.\n")
    # key table
    L.append("## Key figures: the ~500-edge hole (scaling series, Franke F1)\n")
    scal = [r for r in records if r["group"] == "scaling"]
    sizes = sorted({r["boundary_edges"] for r in scal})
    if sizes:
        target = min(sizes, key=lambda s: abs(s - 500))
        rows = []
        cg = next((r for r in scal if r["boundary_edges"] == target and r["method"] == "cgal" and _ok(r)), None)
        for m in order:
            r = next((q for q in scal if q["boundary_edges"] == target and q["method"] == m), None)
            if r is None:
                continue
            if not _ok(r):
                rows.append([LABEL[m], r.get("error", "")] + [""] * 8)
                continue
            ratio = f"{cg['seconds'] / max(r['seconds'], 1e-9):.2f}×" if cg else "–"
            rows.append([LABEL[m], f"{r['closed']}/{r['holes']}", _f(r.get("mean_skew")), _f(r.get("share_skewed")), _f(r.get("min_angle"), 1),
                         _f(r.get("dev_rms"), 4), _f(r.get("dev_max"), 4), _f(r.get("intersecting")), _f(r.get("seconds"), 3), ratio])
        L.append(_table(["method", "closed", "mean skew", "share >0.5", "min angle °", "dev RMS / edge", "dev max / edge", "intersecting", "seconds", "CGAL time / this"], rows))
        L.append("")
        sl = ", ".join(f"{LABEL[m]} {v:.2f}" for m, v in slopes.items() if v is not None)
        L.append(f"Fitted log–log slope of time against boundary edges (holes of 100+ edges): {sl}. (A patch at rim density has ~n² triangles for n rim edges, so slope 2 against boundary edges is linear in the patch size.)\n")
        L.append("![time against boundary edges](time_vs_boundary_edges.png)\n")
        L += _scaling_deviation(scal, order)
    L.append("## Floors of the engine issue, as measured\n")
    L += [f"- {x}" for x in floors]
    L.append("")
    L.append("## Where EAFM is not ahead\n")
    L.append("Every case where a peer (or plain AFM, on the thesis holes) beats EAFM (all corrections) on a measure, listed as found:\n")
    L += [f"- {x}" for x in behind] if behind else ["- none: EAFM is ahead on every case and measure checked."]
    L.append("")
    # pooled by group/kind
    L.append("## Pooled by case group (triangle-weighted skewness; deviation averaged over cases)\n")
    groups = []
    for r in records:
        g = (r["group"], r["kind"] if r["group"] == "franke" else "")
        if g not in groups:
            groups.append(g)
    for g, k in groups:
        rows = []
        for m in order:
            a = _agg([r for r in records if r["group"] == g and (not k or r["kind"] == k) and r["method"] == m])
            if not a:
                continue
            rows.append([LABEL[m], f"{a['closed']}/{a['holes']}", _f(a["intersecting"]), _f(a["nonmanifold"] + a["miswound"]),
                         _f(a["min_angle"], 1), _f(a["mean_skew"]), _f(a["share_skewed"]), _f(a["dev_rms"], 4), _f(a["dev_max"], 4), _f(a["seconds"], 3)])
        L.append(f"### {g}{' — ' + k if k else ''}\n")
        L.append(_table(["method", "closed", "intersecting tris", "bad edges", "min angle °", "mean skew", "share >0.5", "dev RMS / edge", "dev max / edge", "seconds"], rows))
        L.append("")
    L.append("![skewness histograms](skewness_histograms.png)\n")
    for case, name in pics:
        L.append(f"![{case}]({name})\n")
    # correction counters
    L.append("## EAFM correction counters (how often each correction fired)\n")
    rows = []
    for r in records:
        if r["method"].startswith(("eafm", "afm")) and r.get("notes", {}).get("corrections"):
            rows.append([r["case"], LABEL[r["method"]]] + [str(v) for v in r["notes"]["corrections"].values()])
    if rows:
        keys = list(next(r for r in records if r.get("notes", {}).get("corrections"))["notes"]["corrections"].keys())
        L.append(_table(["case", "method"] + keys, rows))
    L.append("")
    L.append("## Every case\n")
    for case in dict.fromkeys(r["case"] for r in records):
        rs = [r for r in records if r["case"] == case]
        L.append(f"### {case}\n")
        L.append(f"{rs[0]['holes']} holes, {rs[0]['boundary_edges']} boundary edges; {meta['cases'].get(case, '')}."
                 + (" Outer border must stay open: " + ", ".join(f"{LABEL[r['method']]} {'kept it open' if r.get('border_open') else '**filled it**'}" for r in rs if r.get("border_open") is not None) + "." if any(r.get("border_open") is not None for r in rs) and rs[0]["group"] == "scan" else "") + "\n")
        L.append(_table(["method"] + [h for _, h in CASE_COLS], [_case_row(r) for r in rs]))
        L.append("")
    (out_dir / "RESULTS.md").write_text("\n".join(L) + "\n", encoding="utf-8")
    slim = [{k: (v.tolist() if k == "closed_loops" else v) for k, v in r.items() if k not in ("skew", "tri_hole")} for r in records]
    (out_dir / "results.json").write_text(json.dumps({"meta": meta, "records": slim}, indent=1, default=str), encoding="utf-8")
