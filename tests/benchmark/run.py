"""EAFM benchmark: every method on the same holes in one run; writes results/RESULTS.md + PNG plots.

Run it with ``./dev.sh bench`` (creates .venv-bench from tests/benchmark/requirements.txt), or
``.venv-bench/bin/python tests/benchmark/run.py``. Options::

    --quick            fewer cases (F1-F3 on jittered grids only, scaling up to 500 edges): ~3 min
    --methods a,b      only these methods (names: eafm, eafm-front, eafm-c2, afm, afm+c1, afm+c2, afm+c3,
                       blender, meshlab, meshlab+refine, cgal, cgal-c2)
    --groups a,b       only these case groups (franke, sphere, cylinder, truth-mesh, scan, scaling)
    --timeout S        per-call time limit of a method (default 120 s; a hung peer is killed)
    --out DIR          output folder (default tests/benchmark/results)

Each method family (EAFM variants, Blender, PyMeshLab, CGAL) runs in its own worker process. Times
are wall-clock seconds of the filling calls alone (mesh conversion into the peer's structures is
not counted); all methods are measured by the same code (measures.py) on their output.
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import os
import platform
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import cases as cases_mod  # noqa: E402
import measures  # noqa: E402
import methods  # noqa: E402
import report  # noqa: E402

#: cases whose patches are drawn coloured by skewness (an analytic case and a real scan)
PICTURE_CASES = ("F1 grid non-convex", "bunny10k (PyMeshLab sample)")


#: patches larger than this (triangles) are not run through the intersection check (time, memory)
MAX_CHECKED_PATCH = 150_000


class Worker:
    """One method family in a child process, with a time limit per call."""

    def __init__(self, family: str):
        self.family = family
        self.proc: Any = None
        self.conn: Any = None

    def _start(self) -> None:
        ctx = mp.get_context("spawn")
        parent, child = ctx.Pipe()
        self.proc = ctx.Process(target=methods.worker_main, args=(child, self.family), daemon=True)
        self.proc.start()
        self.conn = parent

    def call(self, msg: tuple, timeout: float) -> dict:
        if self.proc is None or not self.proc.is_alive():
            self._start()
        self.conn.send(msg)
        if self.conn.poll(timeout):
            try:
                return self.conn.recv()
            except EOFError:
                pass
            self.stop()
            return {"error": "worker crashed"}
        self.stop()
        return {"error": f"timeout: no result within {timeout:.0f} s (killed)", "timeout": True}

    def stop(self) -> None:
        if self.proc is not None:
            if self.proc.is_alive():
                self.proc.kill()
            self.proc.join(5)
        self.proc = None


def engine_revision() -> str:
    """The commit the engine was measured at, and whether core/ had uncommitted changes."""
    import subprocess

    repo = HERE.parent.parent
    try:
        rev = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=repo, capture_output=True, text=True, check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "core"], cwd=repo, capture_output=True, text=True, check=True).stdout.strip()
    except Exception:
        return "unknown"
    return rev + (" + uncommitted changes in core/" if dirty else "")


def versions() -> dict[str, str]:
    out = {"python": platform.python_version(), "numpy": np.__version__}
    for mod, name in (("pymeshlab", "pymeshlab"), ("CGAL", "cgal"), ("bpy", "bpy"), ("matplotlib", "matplotlib")):
        try:
            from importlib.metadata import version

            out[name] = version(name)
        except Exception:
            out[name] = "not installed"
        del mod
    return out


#: Scaling holes whose filling takes less than this are timed as the best of three calls.
REPEAT_BELOW = 10.0

#: The methods whose times the speed floor compares, timed again on the scaling holes in
#: alternation (``ALTERNATE_ROUNDS`` more calls each, one of each method per round), so that both
#: meet the same moments of a shared machine: timed a minute apart, as the loop over the methods
#: times them, the ratio of their times was measured to wander by a factor of two between runs.
ALTERNATE = ("eafm", "cgal")
ALTERNATE_ROUNDS = 3


def fill_message(method: str, case: Any) -> tuple:
    """What a worker is sent to fill ``case``'s holes with ``method`` (EAFM applies its own
    policy on the cases that ask for it; the peers always get the target holes)."""
    fam = methods.METHODS[method][0]
    return method, case.V, case.F, case.loops, case.default_policy and fam == "eafm"


def time_alternately(workers: dict[str, Worker], records: list[dict[str, Any]], all_cases: list, timeout: float) -> None:
    """Lower each scaling record of the ``ALTERNATE`` methods to the best of its calls so far and
    ``ALTERNATE_ROUNDS`` more, made in turn with the other methods' on the same hole (holes whose
    filling took ``REPEAT_BELOW`` seconds or more, for any of them, are left as they are)."""
    by_name = {c.name: c for c in all_cases}
    for case_name in dict.fromkeys(r["case"] for r in records if r["group"] == "scaling"):
        recs = [r for r in records if r["case"] == case_name and r["method"] in ALTERNATE
                and "seconds" in r and not r["error"]]
        if len(recs) < 2 or any(r["seconds"] >= REPEAT_BELOW for r in recs):
            continue
        case = by_name[case_name]
        for _ in range(ALTERNATE_ROUNDS):
            for r in recs:
                fam = methods.METHODS[r["method"]][0]
                again = workers[fam].call(fill_message(r["method"], case), timeout)
                if "seconds" in again and not again.get("error"):
                    r["seconds"] = min(r["seconds"], again["seconds"])
        print(f"  {case_name:45s} alternately: " + ", ".join(f"{r['method']} {r['seconds']:.3f} s" for r in recs), flush=True)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--methods", default=",".join(methods.METHODS))
    ap.add_argument("--groups", default="")
    ap.add_argument("--timeout", type=float, default=120.0)
    ap.add_argument("--out", default=str(HERE / "results"))
    args = ap.parse_args(argv)
    wanted = [m.strip() for m in args.methods.split(",") if m.strip()]
    for m in wanted:
        if m not in methods.METHODS:
            ap.error(f"unknown method {m!r}; choose from {', '.join(methods.METHODS)}")
    groups = {g.strip() for g in args.groups.split(",") if g.strip()} or None
    out_dir = Path(args.out)
    out_dir.mkdir(parents=True, exist_ok=True)

    t_start = time.perf_counter()
    print("building cases ...", flush=True)
    all_cases = cases_mod.all_cases(args.quick, groups)
    print(f"{len(all_cases)} cases, {len(wanted)} methods", flush=True)
    workers = {fam: Worker(fam) for fam in {methods.METHODS[m][0] for m in wanted}}
    records: list[dict[str, Any]] = []
    pictures: dict[str, dict[str, Any]] = {}
    too_slow: dict[str, float] = {}  # scaling: a method that hit the limit is not run on larger holes
    try:
        for case in all_cases:
            for m in wanted:
                rec: dict[str, Any] = {"case": case.name, "group": case.group, "kind": case.kind, "method": m,
                                       "boundary_edges": case.boundary_edges, "holes": len(case.loops)}
                if case.group == "scaling" and (m.startswith("afm+") or (m == "afm" and case.boundary_edges > 600)
                                                or (m in ("eafm-front", "eafm-c2", "cgal-c2") and case.boundary_edges > 1000)):
                    continue  # the ablation is measured on the thesis holes; scaling times EAFM and the peers
                if case.group == "scaling" and m in too_slow:
                    rec["error"] = f"not run: the {too_slow[m]:.0f}-edge hole already hit the time limit"
                    records.append(rec)
                    continue
                fam = methods.METHODS[m][0]
                msg = fill_message(m, case)
                t0 = time.perf_counter()
                out = workers[fam].call(msg, args.timeout)
                wall = time.perf_counter() - t0
                rec["error"] = out.get("error", "")
                rec["notes"] = out.get("notes", {})
                if "V_out" in out and not rec["error"]:
                    rec["seconds"] = out["seconds"]
                    # timings of a shared machine wander: the scaling holes are timed as the
                    # best of up to three calls (while a call takes under REPEAT_BELOW seconds)
                    for _ in range(2 if case.group == "scaling" else 0):
                        if rec["seconds"] >= REPEAT_BELOW:
                            break
                        again = workers[fam].call(msg, args.timeout)
                        if "seconds" in again and not again.get("error"):
                            rec["seconds"] = min(rec["seconds"], again["seconds"])
                    try:
                        r = measures.measure(case.V, case.F, case.loops, case.border, out["V_out"], out["F_out"], case.truth,
                                             check_intersections=len(out["F_out"]) - len(case.F) <= MAX_CHECKED_PATCH,
                                             welds=out.get("welds"))
                    except Exception as exc:  # measuring must not stop the run; say what broke
                        r = {"measure_error": f"{type(exc).__name__}: {exc}"}
                    if case.name in PICTURE_CASES and r.get("patch_triangles"):
                        Vc, Fc = measures.map_to_input(case.V, out["V_out"], out["F_out"])
                        keys_in = measures.face_keys(case.F, len(Vc))
                        new = ~np.isin(measures.face_keys(Fc, len(Vc)), keys_in)
                        pictures.setdefault(case.name, {"V": case.V, "F": case.F, "loops": case.loops})[m] = {
                            "Vc": Vc, "PT": Fc[new], "skew": r["skew"]}
                    rec.update(r)
                elif out.get("timeout") and case.group == "scaling":
                    too_slow[m] = case.boundary_edges
                status = rec["error"] or f"{rec.get('closed', 0)}/{rec['holes']} closed, skew {rec.get('mean_skew', float('nan')):.3f}"
                print(f"  {case.name:45s} {m:15s} {rec.get('seconds', wall):8.3f} s  {status}", flush=True)
                records.append(rec)
        if all(m in wanted for m in ALTERNATE):
            print("timing the scaling holes again, the methods in turn ...", flush=True)
            time_alternately(workers, records, all_cases, args.timeout)
    finally:
        for w in workers.values():
            if w.proc is not None and w.proc.is_alive():
                try:
                    w.conn.send(None)
                except Exception:
                    pass
            w.stop()
    total = time.perf_counter() - t_start
    meta = {"command": "./dev.sh bench" + (" --quick" if args.quick else ""), "argv": sys.argv[1:],
            "seconds": total, "versions": versions(), "machine": f"{platform.machine()}, {os.cpu_count()} cores",
            "date": time.strftime("%Y-%m-%d %H:%M"), "engine": engine_revision(), "quick": args.quick, "timeout": args.timeout,
            "cases": {c.name: c.note for c in all_cases},
            "alternate": list(ALTERNATE) if all(m in wanted for m in ALTERNATE) else [], "alternate_rounds": ALTERNATE_ROUNDS}
    report.write_all(out_dir, records, pictures, meta)
    print(f"done in {total:.0f} s; wrote {out_dir / 'RESULTS.md'}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
