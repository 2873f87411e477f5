"""Fuzz the engine: fill generated holed meshes and check that no fill damages a mesh.

Each case is built from its seed alone (tests/fuzz/generate.py), filled with core.fill_holes and
checked (tests/fuzz/fuzz_checks.py): the call returns, every hole is filled or has a reason (never
"numerical failure"), no edge gets a third face, winding agrees across every edge, the input
arrays are unchanged, new vertices are finite and no new triangle intersects another triangle.

Examples:
    ./dev.sh fuzz                          # 1,000 cases from seed 0
    ./dev.sh fuzz --count 5000 --seed 7000 --jobs 2
    ./dev.sh fuzz --replay out/fuzz_failures/seed123_torus.npz

Prints one line per failing case and a summary; exits 1 if any case failed. Each failing case is
saved as ``<out>/<name>.npz`` (vertices, triangles, seed, options, problems) for a regression test.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import multiprocessing
import resource
import sys
import time
import traceback
from collections import Counter
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

import core  # noqa: E402


def _sibling(name: str):
    """Load tests/fuzz/<name>.py under a unique module name (tests elsewhere have modules
    called checks or generate too)."""
    key = f"eafm_fuzz_{name}"
    if key not in sys.modules:
        spec = importlib.util.spec_from_file_location(key, HERE / f"{name}.py")
        assert spec is not None and spec.loader is not None
        module = importlib.util.module_from_spec(spec)
        sys.modules[key] = module
        spec.loader.exec_module(module)
    return sys.modules[key]


checks = _sibling("fuzz_checks")
generate = _sibling("generate")


def fill_and_check(v: np.ndarray, f: np.ndarray, options: dict) -> tuple[list[str], object]:
    """Fill (v, f) with ``options`` and return (problems, result or None)."""
    v_before, f_before = v.copy(), f.copy()
    calls: list[tuple[int, int]] = []
    try:
        result = core.fill_holes(v, f, options=core.FillOptions(**options),
                                 progress=lambda done, total: calls.append((done, total)))
    except Exception as exc:  # the engine must never raise on data
        return [f"raised {type(exc).__name__}: {exc}\n{traceback.format_exc()}"], None
    problems = checks.check_unchanged(v, f, v_before, f_before)
    problems += checks.check_fill(v_before, f_before, result)
    expected = [(k + 1, len(result.holes)) for k in range(len(result.holes))]
    if calls != expected:
        problems.append(f"progress calls {calls[:5]}... do not count the {len(result.holes)} holes")
    return problems, result


def limit_memory(gigabytes: float) -> None:
    """Cap this process's address space: a case that runs away with memory then fails with a
    MemoryError (reported with its seed) instead of being killed, which would hang the pool."""
    if gigabytes > 0:
        cap = int(gigabytes * 2**30)
        resource.setrlimit(resource.RLIMIT_AS, (cap, resource.getrlimit(resource.RLIMIT_AS)[1]))


def run_case(seed: int) -> dict:
    t0 = time.perf_counter()
    try:
        case = generate.make_case(seed, lengths=True)
    except Exception as exc:
        return {"seed": seed, "name": f"seed{seed}", "problems": [f"generator failed: {exc!r}"], "seconds": 0.0,
                "statuses": {}, "reasons": {}}
    problems, result = fill_and_check(case.vertices, case.triangles, case.options)
    statuses: Counter = Counter()
    reasons: Counter = Counter()
    if result is not None:
        for h in result.holes:
            statuses[h.status] += 1
            if h.lattice_triangles:
                statuses["filled with a lattice interior"] += 1
            if h.status != "filled" or h.reason:
                reasons[h.reason.split(":")[0][:70]] += 1
    return {
        "seed": seed, "name": case.name, "base": case.base, "notes": case.notes, "options": case.options,
        "faces": len(case.triangles), "problems": problems, "seconds": time.perf_counter() - t0,
        "statuses": dict(statuses), "reasons": dict(reasons),
    }


def save_failure(out_dir: Path, outcome: dict) -> Path:
    case = generate.make_case(outcome["seed"], lengths=True)
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / f"{case.name}.npz"
    np.savez_compressed(path, vertices=case.vertices, triangles=case.triangles, seed=case.seed,
                        options=json.dumps(case.options), notes=json.dumps(case.notes),
                        problems=json.dumps(outcome["problems"]))
    return path


def replay(paths: list[str]) -> int:
    bad = 0
    for p in paths:
        data = np.load(p)
        options = json.loads(str(data["options"])) if "options" in data else {}
        problems, _ = fill_and_check(data["vertices"], data["triangles"], options)
        print(f"{p}: {'OK' if not problems else 'FAIL'}")
        for line in problems:
            print("   ", line)
        bad += bool(problems)
    return 1 if bad else 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--count", type=int, default=1000, help="number of cases (default 1000)")
    parser.add_argument("--seed", type=int, default=0, help="first seed; case k uses seed+k (default 0)")
    parser.add_argument("--jobs", type=int, default=1, help="worker processes (default 1)")
    parser.add_argument("--out", type=Path, default=ROOT / "out" / "fuzz_failures",
                        help="folder for failing cases as .npz (default out/fuzz_failures)")
    parser.add_argument("--replay", nargs="+", metavar="NPZ", help="re-run saved failing cases instead")
    parser.add_argument("--memory-gb", type=float, default=6.0,
                        help="address-space cap per worker in GiB, 0 for none (default 6)")
    parser.add_argument("-v", "--verbose", action="store_true", help="one line per case")
    args = parser.parse_args(argv)
    if args.replay:
        return replay(args.replay)
    start = time.perf_counter()
    seeds = range(args.seed, args.seed + args.count)
    failures: list[dict] = []
    statuses: Counter = Counter()
    reasons: Counter = Counter()
    bases: Counter = Counter()
    slowest: list[tuple[float, str]] = []
    if args.jobs > 1:
        pool = multiprocessing.Pool(args.jobs, initializer=limit_memory, initargs=(args.memory_gb,))
    else:
        pool = None
        limit_memory(args.memory_gb)
    outcomes = pool.imap_unordered(run_case, seeds, chunksize=4) if pool else map(run_case, seeds)
    try:
        for k, outcome in enumerate(outcomes, 1):
            statuses.update(outcome["statuses"])
            reasons.update(outcome["reasons"])
            bases[outcome.get("base", "?")] += 1
            slowest = sorted(slowest + [(outcome["seconds"], outcome["name"])], reverse=True)[:5]
            if outcome["problems"]:
                failures.append(outcome)
                path = save_failure(args.out, outcome)
                print(f"FAIL {outcome['name']} {outcome.get('notes')} {outcome.get('options')} -> {path}")
                for line in outcome["problems"]:
                    print("    " + line.replace("\n", "\n    "))
            elif args.verbose:
                print(f"ok   {outcome['name']} {outcome['statuses']} {outcome['seconds']:.2f}s")
            if k % 100 == 0:
                print(f"... {k}/{args.count} cases, {len(failures)} failing, {time.perf_counter() - start:.0f} s",
                      flush=True)
    finally:
        if pool:
            pool.close()
    elapsed = time.perf_counter() - start
    print(f"\n{args.count} cases (seeds {args.seed}..{args.seed + args.count - 1}) in {elapsed:.1f} s: "
          f"{len(failures)} failing")
    print("bases: " + ", ".join(f"{b} {n}" for b, n in sorted(bases.items())))
    print("holes: " + ", ".join(f"{s} {n}" for s, n in sorted(statuses.items())))
    for reason, n in reasons.most_common(12):
        print(f"  {n:5d}  {reason}")
    print("slowest: " + ", ".join(f"{name} {sec:.1f}s" for sec, name in slowest))
    if failures:
        print(f"failing seeds: {sorted(o['seed'] for o in failures)}; saved in {args.out}")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
