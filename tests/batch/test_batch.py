"""eafm_addon/batch.py as pipelines use it: a subprocess with real Blender (the bpy module).

Each test starts the script the way a user does and checks the files it writes with small
independent readers (below), never with Blender itself.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import signal
import struct
import subprocess
import sys
import time
from collections import Counter
from dataclasses import fields
from pathlib import Path

import numpy as np
import pytest

import core

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = ROOT / "eafm_addon" / "batch.py"
DATA = ROOT / "tests" / "data"
BUNNY = DATA / "bunny10k_textured.obj"
ELEPHANT = DATA / "elephant-with-holes.obj"

EXIT_OK, EXIT_ERROR, EXIT_BAD_INPUT, EXIT_INCOMPLETE = 0, 1, 2, 3

HOLE_FIELDS = {
    "index", "status", "reason", "code", "boundary_edges", "new_vertices", "triangles", "frame",
    "lattice_triangles", "corrections",
    "fallbacks", "min_angle_deg", "mean_skewness", "max_skewness", "skewed_share", "welds", "islands",
    "seconds",
}  # fmt: skip
TOTAL_FIELDS = {
    "holes", "filled", "skipped", "skipped_outer_border", "failed", "new_vertices", "triangles",
    "min_angle_deg", "mean_skewness", "max_skewness", "skewed_share", "merged_vertices", "turned_faces", "seconds",
    "partly_open", "skipped_loose_face", "unwelded",
}  # fmt: skip

pytestmark = pytest.mark.blender


def run_batch(*args: object, cwd: Path | None = None) -> subprocess.CompletedProcess[str]:
    """Start the script as a user would: ``python eafm_addon/batch.py ...``."""
    env = dict(os.environ)
    env.pop("PYTHONPATH", None)  # the script must find the project on its own
    return subprocess.run(
        [sys.executable, str(SCRIPT), *map(str, args)],
        capture_output=True,
        text=True,
        cwd=cwd or ROOT,
        env=env,
        timeout=300,
        check=False,
    )


# --------------------------------------------------------------------------------------------
# Small mesh readers and writers (independent of Blender)


def read_obj(path: Path) -> tuple[np.ndarray, list[tuple[int, ...]], list[bool], list[str]]:
    """Positions, faces (0-based position indices), whether each face has UV indices, mtllib names."""
    verts: list[list[float]] = []
    faces: list[tuple[int, ...]] = []
    has_uv: list[bool] = []
    mtllibs: list[str] = []
    for line in path.read_text().splitlines():
        parts = line.split()
        if not parts:
            continue
        if parts[0] == "v":
            verts.append([float(x) for x in parts[1:4]])
        elif parts[0] == "f":
            corners = [c.split("/") for c in parts[1:]]
            idx = [int(c[0]) for c in corners]
            faces.append(tuple(i - 1 if i > 0 else len(verts) + i for i in idx))
            has_uv.append(all(len(c) > 1 and c[1] != "" for c in corners))
        elif parts[0] == "mtllib":
            mtllibs.append(line.split(None, 1)[1])
    return np.array(verts, dtype=np.float64), faces, has_uv, mtllibs


PLY_TYPES = {
    "char": "b", "int8": "b", "uchar": "B", "uint8": "B", "short": "h", "int16": "h",
    "ushort": "H", "uint16": "H", "int": "i", "int32": "i", "uint": "I", "uint32": "I",
    "float": "f", "float32": "f", "double": "d", "float64": "d",
}  # fmt: skip


def read_stl(path: Path) -> np.ndarray:
    """The triangles' corners ``(t, 3, 3)`` of a binary STL."""
    data = path.read_bytes()
    (count,) = struct.unpack_from("<I", data, 80)
    rows = np.frombuffer(data, dtype=np.dtype([("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")]), count=count, offset=84)
    return rows["v"].astype(np.float64)


def read_ply(path: Path) -> tuple[np.ndarray, list[tuple[int, ...]], list[str]]:
    """Positions, faces and vertex property names of an ASCII or binary little-endian PLY."""
    data = path.read_bytes()
    end = data.index(b"end_header") + len(b"end_header")
    end = data.index(b"\n", end) + 1
    header = data[:end].decode("ascii").splitlines()
    fmt = next(line.split()[1] for line in header if line.startswith("format"))
    elements: list[tuple[str, int, list[list[str]]]] = []
    for line in header:
        parts = line.split()
        if parts[:1] == ["element"]:
            elements.append((parts[1], int(parts[2]), []))
        elif parts[:1] == ["property"]:
            elements[-1][2].append(parts[1:])
    body = data[end:]
    values: dict[str, list[list[float]]] = {}
    if fmt == "ascii":
        tokens = iter(body.split())
        for name, count, props in elements:
            rows = []
            for _ in range(count):
                row: list[float] = []
                for prop in props:
                    if prop[0] == "list":
                        row += [int(next(tokens)) for _ in range(int(next(tokens)))]
                    else:
                        row.append(float(next(tokens)))
                rows.append(row)
            values[name] = rows
    else:
        assert fmt == "binary_little_endian", fmt
        pos = 0
        for name, count, props in elements:
            rows = []
            for _ in range(count):
                row = []
                for prop in props:
                    if prop[0] == "list":
                        (n,) = struct.unpack_from("<" + PLY_TYPES[prop[1]], body, pos)
                        pos += struct.calcsize(PLY_TYPES[prop[1]])
                        code = "<" + PLY_TYPES[prop[2]] * n
                        row += list(struct.unpack_from(code, body, pos))
                        pos += struct.calcsize(code)
                    else:
                        code = "<" + PLY_TYPES[prop[0]]
                        row.append(struct.unpack_from(code, body, pos)[0])
                        pos += struct.calcsize(code)
                rows.append(row)
            values[name] = rows
    vprops = [p[-1] for p in elements[0][2]]
    xyz = [vprops.index(c) for c in "xyz"]
    verts = np.array(values["vertex"], dtype=np.float64)[:, xyz]
    faces = [tuple(int(i) for i in row) for row in values["face"]]
    return verts, faces, vprops


def write_obj(path: Path, verts: np.ndarray, faces: list[tuple[int, ...]]) -> None:
    lines = [f"v {x!r} {y!r} {z!r}" for x, y, z in verts.tolist()]
    lines += ["f " + " ".join(str(i + 1) for i in f) for f in faces]
    path.write_text("\n".join(lines) + "\n")


def write_ply_ascii(path: Path, verts: np.ndarray, faces: list[tuple[int, ...]]) -> None:
    head = [
        "ply", "format ascii 1.0", f"element vertex {len(verts)}", "property float x",
        "property float y", "property float z", f"element face {len(faces)}",
        "property list uchar int vertex_indices", "end_header",
    ]  # fmt: skip
    body = [f"{x!r} {y!r} {z!r}" for x, y, z in verts.tolist()]
    body += [f"{len(f)} " + " ".join(map(str, f)) for f in faces]
    path.write_text("\n".join(head + body) + "\n")


def write_ply_binary(path: Path, verts: np.ndarray, faces: list[tuple[int, ...]]) -> None:
    head = (f"ply\nformat binary_little_endian 1.0\nelement vertex {len(verts)}\nproperty float x\n"
            f"property float y\nproperty float z\nelement face {len(faces)}\n"
            "property list uchar int vertex_indices\nend_header\n").encode()
    path.write_bytes(head + verts.astype("<f4").tobytes() + b"".join(struct.pack("<B3i", 3, *f) for f in faces))


def write_stl_binary(path: Path, verts: np.ndarray, faces: list[tuple[int, ...]]) -> None:
    """Triangles only; every normal zero (Blender's importer works them out)."""
    tri = np.array([[verts[i] for i in f] for f in faces], dtype="<f4")
    path.write_bytes(b"\0" * 80 + struct.pack("<I", len(faces))
                     + b"".join(np.zeros(3, "<f4").tobytes() + t.tobytes() + b"\0\0" for t in tri))


def used_only(verts: np.ndarray, faces: list[tuple[int, ...]]) -> tuple[np.ndarray, list[tuple[int, ...]]]:
    """Drop vertices no face uses (importers differ on keeping them)."""
    used = sorted({i for f in faces for i in f})
    new = {old: k for k, old in enumerate(used)}
    return verts[used], [tuple(new[i] for i in f) for f in faces]


def canonical(face: tuple[int, ...]) -> tuple[int, ...]:
    """The face's cycle started at its smallest index (orientation kept)."""
    k = face.index(min(face))
    return face[k:] + face[:k]


def boundary_edge_count(faces: list[tuple[int, ...]]) -> int:
    uses = Counter(tuple(sorted((f[i], f[(i + 1) % len(f)]))) for f in faces for i in range(len(f)))
    return sum(1 for n in uses.values() if n == 1)


def seam_edge_count(verts: np.ndarray, faces: list[tuple[int, ...]]) -> int:
    """Open edges lying on another open edge: the zero-width seams between unwelded vertices
    that share a position (the engine splits a hole there and each part closes across it)."""
    uses = Counter(tuple(sorted((f[i], f[(i + 1) % len(f)]))) for f in faces for i in range(len(f)))
    open_edges = [e for e, n in uses.items() if n == 1]
    where = Counter(tuple(sorted((tuple(verts[a]), tuple(verts[b])))) for a, b in open_edges)
    return sum(n for n in where.values() if n > 1)


def min_angle_deg(verts: np.ndarray, faces: list[tuple[int, ...]]) -> float:
    tri = verts[np.array(faces)]
    smallest = math.inf
    for k in range(3):
        a, b, c = tri[:, k], tri[:, (k + 1) % 3], tri[:, (k + 2) % 3]
        u, v = b - a, c - a
        cos = np.einsum("ij,ij->i", u, v) / (np.linalg.norm(u, axis=1) * np.linalg.norm(v, axis=1))
        smallest = min(smallest, float(np.degrees(np.arccos(np.clip(cos, -1, 1))).min()))
    return smallest


def octahedron_with_hole() -> tuple[np.ndarray, list[tuple[int, ...]]]:
    """A closed octahedron minus one face: one 3-edge hole."""
    v = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], dtype=float)
    f = [(0, 2, 4), (2, 1, 4), (1, 3, 4), (3, 0, 4), (2, 0, 5), (1, 2, 5), (3, 1, 5)]  # (0, 3, 5) missing
    return v, f


def grid_with_hole(n: int = 4) -> tuple[np.ndarray, list[tuple[int, ...]]]:
    """An open n x n grid sheet (outer border of 4(n-1) edges) with the centre cell removed (4 edges)."""
    v = np.array([[x, y, 0.0] for y in range(n) for x in range(n)])
    faces: list[tuple[int, ...]] = []
    centre = (n - 1) // 2
    for y in range(n - 1):
        for x in range(n - 1):
            if (x, y) == (centre, centre):
                continue
            a, b, c, d = y * n + x, y * n + x + 1, (y + 1) * n + x + 1, (y + 1) * n + x
            faces += [(a, b, c), (a, c, d)]
    return v, faces


def report_holes(report: dict) -> list[dict]:
    return [h for f in report["files"] for o in f["objects"] for h in o["holes"]]


def merges(report: dict | None) -> dict[int, int]:
    """The pinched vertices the run merged (``--weld-pinches``): merged index -> kept index, each
    group of vertices joined by the holes' pairs into its smallest index (one object per file)."""
    if report is None:
        return {}
    keep: dict[int, int] = {}

    def root(i: int) -> int:
        while keep.get(i, i) != i:
            i = keep[i]
        return i

    for h in report_holes(report):
        if h["status"] == "filled":
            for a, b in h["welds"]:
                ra, rb = root(a), root(b)
                if ra != rb:
                    keep[max(ra, rb)] = min(ra, rb)
    return {i: root(i) for i in keep}


def assert_originals_kept(
    v_in: np.ndarray,
    f_in: list[tuple[int, ...]],
    v_out: np.ndarray,
    f_out: list[tuple[int, ...]],
    merged: dict[int, int] | None = None,
) -> None:
    """Every input vertex at its position and in its order, every input face (same winding) in the
    output. ``merged`` vertices are gone, their faces use the kept twin (at the same position),
    and the vertices after them move up by one per merged vertex before them."""
    merged = merged or {}
    kept = np.setdiff1d(np.arange(len(v_in)), list(merged))
    new_index = np.full(len(v_in), -1)
    new_index[kept] = np.arange(len(kept))
    for m, k in merged.items():
        np.testing.assert_array_equal(v_in[m], v_in[k])
        new_index[m] = new_index[k]
    assert len(v_out) >= len(kept)
    np.testing.assert_allclose(v_out[: len(kept)], v_in[kept], atol=1e-4)
    expected = {canonical(tuple(int(new_index[i]) for i in f)) for f in f_in}
    missing = expected - {canonical(f) for f in f_out}
    assert not missing, f"{len(missing)} original faces missing, e.g. {sorted(missing)[:3]}"


def assert_report_matches_mesh(
    report: dict,
    v_in: np.ndarray,
    f_in: list[tuple[int, ...]],
    v_out: np.ndarray,
    f_out: list[tuple[int, ...]],
) -> None:
    holes = report_holes(report)
    t = report["totals"]
    assert set(t) >= TOTAL_FIELDS
    assert all(set(h) == HOLE_FIELDS for h in holes)
    assert t["holes"] == len(holes) and t["filled"] == sum(h["status"] == "filled" for h in holes)
    assert t["merged_vertices"] == len(merges(report))
    assert len(v_out) - len(v_in) == t["new_vertices"] - t["merged_vertices"]
    assert t["new_vertices"] == sum(h["new_vertices"] for h in holes)
    assert len(f_out) - len(f_in) == t["triangles"] == sum(h["triangles"] for h in holes)
    # Each loop is one hole of the report; the loops not filled are exactly the rims still open.
    assert boundary_edge_count(f_in) == sum(h["boundary_edges"] for h in holes)
    open_edges = sum(h["boundary_edges"] for h in holes if h["status"] != "filled")
    seams = seam_edge_count(v_out, f_out) if any("split at coincident" in h["reason"] for h in holes) else 0
    assert boundary_edge_count(f_out) - seams == open_edges
    if t["triangles"]:
        assert all(len(f) == 3 for f in f_out[len(f_in) :])
        assert min_angle_deg(v_out, f_out[len(f_in) :]) == pytest.approx(t["min_angle_deg"], abs=0.1)
    fine = all(h["status"] == "filled" or "outer border" in h["reason"] for h in holes)
    assert report["exit_status"] == (EXIT_OK if fine else EXIT_INCOMPLETE)


# --------------------------------------------------------------------------------------------
# Round trips


def test_obj_round_trip_fills_the_bunny_and_keeps_every_original_vertex_face_and_uv(tmp_path: Path) -> None:
    src = tmp_path / "in"
    shutil.copytree(DATA, src, ignore=shutil.ignore_patterns("*.obj", "LICENSE*", "COPYRIGHT*"))
    shutil.copy(BUNNY, src)
    out, rep = tmp_path / "out" / "bunny_filled.obj", tmp_path / "report.json"

    proc = run_batch(src / BUNNY.name, out, "--report", rep)

    assert proc.returncode == EXIT_OK, proc.stderr
    summary = proc.stdout.strip().splitlines()
    assert len(summary) == 1 and "5 holes: 5 filled" in summary[0], proc.stdout
    v_in, f_in, uv_in, _ = read_obj(BUNNY)
    v_out, f_out, uv_out, mtllibs = read_obj(out)
    assert_originals_kept(v_in, f_in, v_out, f_out)
    assert all(uv_in) and all(uv_out), "every face, new ones included, keeps UV coordinates"
    report = json.loads(rep.read_text())
    assert_report_matches_mesh(report, v_in, f_in, v_out, f_out)
    assert report["totals"]["filled"] == 5 and boundary_edge_count(f_out) == 0
    assert report["files"][0]["output"] == str(out) and report["files"][0]["status"] == "filled"
    # The material file is renamed with the OBJ, and its texture path resolves from OUT's folder.
    assert mtllibs == ["bunny_filled.mtl"]
    mtl = (out.parent / "bunny_filled.mtl").read_text()
    texture = next(line.split(None, 1)[1] for line in mtl.splitlines() if line.startswith("map_Kd"))
    assert (out.parent / texture).resolve() == (src / "TextureDouble_A.png").resolve()
    assert sorted(p.name for p in out.parent.iterdir()) == ["bunny_filled.mtl", "bunny_filled.obj"]


def test_ply_round_trip_keeps_every_original_vertex_and_face(tmp_path: Path) -> None:
    v_obj, f_obj, _, _ = read_obj(ELEPHANT)
    v_in, f_in = used_only(v_obj, f_obj)
    src, out, rep = tmp_path / "elephant.ply", tmp_path / "elephant_filled.ply", tmp_path / "r.json"
    write_ply_ascii(src, v_in, f_in)

    proc = run_batch(src, out, "--report", rep, "--quiet")

    report = json.loads(rep.read_text())
    assert proc.returncode == report["exit_status"], proc.stderr
    v_out, f_out, props = read_ply(out)
    assert props[:3] == ["x", "y", "z"]
    assert_originals_kept(v_in, f_in, v_out, f_out, merges(report))
    assert_report_matches_mesh(report, v_in, f_in, v_out, f_out)
    assert report["totals"]["filled"] > 0
    # The elephant's pinched vertices (split in two by the tool that cut its holes) are merged:
    # the patches meet the mesh edge to edge and no zero-width seam stays open.
    assert report["totals"]["merged_vertices"] > 0
    assert seam_edge_count(v_out, f_out) == 0


def test_stl_round_trip_fills_the_hole(tmp_path: Path) -> None:
    v, f = octahedron_with_hole()
    obj, stl, out = tmp_path / "o.obj", tmp_path / "o.stl", tmp_path / "o_filled.obj"
    write_obj(obj, v, f)
    assert run_batch(obj, stl, "--quiet").returncode == EXIT_OK  # OBJ -> STL (filled once)
    proc = run_batch(stl, out, "--report", tmp_path / "r.json")  # STL in: nothing left to fill
    assert proc.returncode == EXIT_OK, proc.stderr
    v_out, f_out, _, _ = read_obj(out)
    assert len(f_out) == 8 and boundary_edge_count(f_out) == 0
    assert json.loads((tmp_path / "r.json").read_text())["totals"]["holes"] == 0


def test_blend_round_trip_fills_only_the_named_object(tmp_path: Path) -> None:
    v, f = octahedron_with_hole()
    obj, blend, out = tmp_path / "octa.obj", tmp_path / "octa.blend", tmp_path / "octa_filled.obj"
    write_obj(obj, v, f)
    # OBJ -> .blend with the hole left open (0 < size limit < 3 edges skips it).
    assert run_batch(obj, blend, "--max-hole-edges", "2", "--quiet").returncode == EXIT_INCOMPLETE
    assert blend.read_bytes()[:7] == b"BLENDER" or blend.read_bytes()[:4] == b"\x28\xb5\x2f\xfd"  # zstd

    proc = run_batch(blend, out, "--object", "octa", "--report", tmp_path / "r.json")

    assert proc.returncode == EXIT_OK, proc.stderr
    v_out, f_out, _, _ = read_obj(out)
    assert_originals_kept(v, f, v_out, f_out)
    assert len(f_out) == 8 and boundary_edge_count(f_out) == 0
    assert json.loads((tmp_path / "r.json").read_text())["files"][0]["objects"][0]["name"] == "octa"


def test_a_blend_with_objects_outside_the_view_layer_and_no_meshes_among_them_writes_its_meshes(
        tmp_path: Path) -> None:
    v, f = octahedron_with_hole()
    blend, out = tmp_path / "scene.blend", tmp_path / "scene_filled.obj"
    script = f"""
import bpy
bpy.ops.wm.read_factory_settings(use_empty=True)
me = bpy.data.meshes.new("octa")
me.from_pydata({v.tolist()!r}, [], {[list(face) for face in f]!r})
bpy.context.scene.collection.objects.link(bpy.data.objects.new("octa", me))
hidden = bpy.data.collections.new("Hidden")
bpy.context.scene.collection.children.link(hidden)
hidden.objects.link(bpy.data.objects.new("empty_in_excluded", None))
bpy.context.view_layer.layer_collection.children["Hidden"].exclude = True
bpy.context.scene.collection.objects.link(bpy.data.objects.new("camera", bpy.data.cameras.new("camera")))
bpy.ops.wm.save_as_mainfile(filepath={str(blend)!r})
"""
    made = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, check=False)
    assert made.returncode == 0 and blend.exists(), made.stderr

    proc = run_batch(blend, out)

    assert proc.returncode == EXIT_OK, proc.stderr
    v_out, f_out, _, _ = read_obj(out)
    assert len(f_out) == 8 and boundary_edge_count(f_out) == 0


@pytest.mark.parametrize("ext", [".ply", ".stl"])
def test_a_change_of_format_keeps_the_file_s_coordinates(tmp_path: Path, ext: str) -> None:
    # an OBJ's Y-up is turned into Blender's Z-up on import; the PLY or STL written keeps the
    # OBJ's own coordinates (before, it came out turned 90 degrees about x), and back again
    v, f = octahedron_with_hole()
    v = v * np.array([1.0, 2.0, 3.0]) + np.array([0.5, 0.0, -1.0])  # (no axis like another)
    obj, mid, back = tmp_path / "o.obj", tmp_path / f"o{ext}", tmp_path / "back.obj"
    write_obj(obj, v, f)
    assert run_batch(obj, mid, "--quiet").returncode == EXIT_OK
    points = read_ply(mid)[0] if ext == ".ply" else read_stl(mid).reshape(-1, 3)
    np.testing.assert_allclose(points.min(axis=0), v.min(axis=0), atol=1e-5)
    np.testing.assert_allclose(points.max(axis=0), v.max(axis=0), atol=1e-5)
    assert run_batch(mid, back, "--quiet").returncode == EXIT_OK
    v_back, f_back, _, _ = read_obj(back)
    np.testing.assert_allclose(np.sort(v_back, axis=0)[[0, -1]], np.sort(v, axis=0)[[0, -1]], atol=1e-4)


def test_hidden_and_unselectable_objects_of_a_blend_are_written_too(tmp_path: Path) -> None:
    # the exporters leave out what is hidden or cannot be selected: every mesh in the view
    # layer is filled and written all the same (before, only the visible one reached the file)
    v, f = octahedron_with_hole()
    blend, out = tmp_path / "scene.blend", tmp_path / "scene_filled.obj"
    script = f"""
import bpy
bpy.ops.wm.read_factory_settings(use_empty=True)
def octa(name, x, coll=None):
    me = bpy.data.meshes.new(name)
    me.from_pydata([(a + x, b, c) for a, b, c in {v.tolist()!r}], [], {[list(face) for face in f]!r})
    ob = bpy.data.objects.new(name, me)
    (coll or bpy.context.scene.collection).objects.link(ob)
    return ob
octa("shown", 0)
octa("hidden", 3).hide_set(True)
octa("off_in_viewports", 6).hide_viewport = True
octa("unselectable", 9).hide_select = True
shut = bpy.data.collections.new("Shut")
bpy.context.scene.collection.children.link(shut)
octa("in_hidden_collection", 12, shut)
bpy.context.view_layer.layer_collection.children["Shut"].hide_viewport = True
outer = bpy.data.collections.new("Outer")
bpy.context.scene.collection.children.link(outer)
off = bpy.data.collections.new("Off")
outer.children.link(off)
off.hide_viewport = True  # (disabled in viewports, nested in another collection)
octa("in_disabled_collection", 18, off)
out_of_layer = bpy.data.collections.new("OutOfLayer")
bpy.context.scene.collection.children.link(out_of_layer)
octa("excluded", 15, out_of_layer)
bpy.context.view_layer.layer_collection.children["OutOfLayer"].exclude = True
bpy.ops.wm.save_as_mainfile(filepath={str(blend)!r})
"""
    made = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, check=False)
    assert made.returncode == 0 and blend.exists(), made.stderr

    proc = run_batch(blend, out, "--report", tmp_path / "r.json")

    assert proc.returncode == EXIT_OK, proc.stderr
    report = json.loads((tmp_path / "r.json").read_text())
    names = ["shown", "hidden", "off_in_viewports", "unselectable", "in_hidden_collection", "in_disabled_collection"]
    assert sorted(o["name"] for o in report["files"][0]["objects"]) == sorted(names)  # (the view layer's)
    v_out, f_out, _, _ = read_obj(out)
    assert len(f_out) == 8 * len(names) and boundary_edge_count(f_out) == 0
    assert sorted({round(x / 3) for x in v_out[:, 0]}) == [0, 1, 2, 3, 4, 6]


def test_an_unwelded_obj_is_called_so_and_the_file_incomplete(tmp_path: Path) -> None:
    # every triangle with its own three vertices (a triangle soup): each is a loop of its own,
    # skipped as a loose face, and the holes cannot be found; before, the file was "filled",
    # exit 0, with nothing filled and nothing said
    v, f = grid_with_hole()
    tris = [t for face in f for t in ([face] if len(face) == 3 else [(face[0], face[1], face[2]), (face[0], face[2], face[3])])]
    soup_v = np.array([v[i] for t in tris for i in t])
    soup_f = [(3 * k, 3 * k + 1, 3 * k + 2) for k in range(len(tris))]
    src, out = tmp_path / "soup.obj", tmp_path / "soup_out.obj"
    write_obj(src, soup_v, soup_f)

    proc = run_batch(src, out, "--quiet", "--report", tmp_path / "r.json")

    assert proc.returncode == EXIT_INCOMPLETE, proc.stderr
    assert "looks unwelded" in proc.stderr and "Merge by Distance" in proc.stderr
    report = json.loads((tmp_path / "r.json").read_text())
    t = report["totals"]
    assert t["unwelded"] == 1 and t["skipped_loose_face"] == t["holes"] == len(tris) and t["filled"] == 0
    assert report["files"][0]["status"] == "incomplete"
    assert f"({len(tris)} loose faces)" not in proc.stdout and f"0 outer border, {len(tris)} loose faces" in proc.stdout
    # separate quads with nothing to merge (cards, decals) are no soup
    cards = tmp_path / "cards.obj"
    quads = np.array([[x + dx, dy, 0.0] for x in range(0, 12, 2) for dx, dy in ((0, 0), (1, 0), (1, 1), (0, 1))])
    write_obj(cards, quads, [(4 * k, 4 * k + 1, 4 * k + 2, 4 * k + 3) for k in range(6)])
    separate = run_batch(cards, tmp_path / "cards_out.obj", "--quiet")
    assert separate.returncode == EXIT_OK and "looks unwelded" not in separate.stderr
    # ... nor are double-sided ones, each back on its front's corners (merging would lay them
    # on each other)
    backs = np.vstack([quads, quads])
    write_obj(cards, backs, [(4 * k, 4 * k + 1, 4 * k + 2, 4 * k + 3) for k in range(6)]
              + [(24 + 4 * k + 3, 24 + 4 * k + 2, 24 + 4 * k + 1, 24 + 4 * k) for k in range(6)])
    doubled = run_batch(cards, tmp_path / "cards_out2.obj", "--quiet")
    assert doubled.returncode == EXIT_OK and "looks unwelded" not in doubled.stderr
    # the same mesh welded: no warning
    write_obj(src, v, f)
    welded = run_batch(src, out, "--quiet", "--overwrite")
    assert welded.returncode == EXIT_OK and "looks unwelded" not in welded.stderr + welded.stdout


def test_borders_lying_on_each_other_make_the_file_incomplete(tmp_path: Path) -> None:
    # two pieces of a sheet with an unmerged seam between them, a hole on it: left open with both
    # borders, as the engine's reasons say; before, "filled: 0/2 holes filled", exit 0
    n = 12
    xs, ys = np.meshgrid(np.arange(n + 1.0), np.arange(n + 1.0))
    v = np.column_stack([xs.ravel(), ys.ravel(), np.zeros(xs.size)])
    column = [j * (n + 1) + 6 for j in range(n + 1)]
    twin = {c: len(v) + k for k, c in enumerate(column)}
    v = np.vstack([v, v[column]])
    quads = [(j * (n + 1) + i, j * (n + 1) + i + 1, (j + 1) * (n + 1) + i + 1, (j + 1) * (n + 1) + i)
             for j in range(n) for i in range(n) if not (4 <= i < 8 and 4 <= j < 8)]
    faces = [tuple(twin.get(k, k) for k in q) if q[0] % (n + 1) >= 6 else q for q in quads]
    src = tmp_path / "pieces.obj"
    write_obj(src, v, faces)

    proc = run_batch(src, tmp_path / "out.obj", "--quiet", "--report", tmp_path / "r.json")

    assert proc.returncode == EXIT_INCOMPLETE, proc.stderr
    entry = json.loads((tmp_path / "r.json").read_text())["files"][0]
    holes = [h for o in entry["objects"] for h in o["holes"]]
    assert entry["status"] == "incomplete" and len(holes) == 2
    assert all("lie on other boundary edges: an unmerged seam?" in h["reason"] for h in holes)


def test_an_out_or_report_under_a_file_is_refused_naming_the_file(tmp_path: Path) -> None:
    # (before: "cannot write here: File exists")
    v, f = octahedron_with_hole()
    src, blocker = tmp_path / "in.obj", tmp_path / "afile"
    write_obj(src, v, f)
    blocker.write_text("")
    out = run_batch(src, blocker / "x.obj")
    assert out.returncode == EXIT_BAD_INPUT and f"cannot write here: {blocker} is a file, not a folder" in out.stderr
    report = run_batch(src, tmp_path / "x.obj", "--report", blocker / "deeper" / "r.json")
    assert report.returncode == EXIT_BAD_INPUT and f"{blocker} is a file, not a folder" in report.stderr


def test_a_ply_or_stl_keeps_its_encoding_and_a_ply_without_normals_gets_none(tmp_path: Path) -> None:
    # (before: written binary whatever was read, and every PLY with normals)
    v, f = octahedron_with_hole()
    ascii_ply, ascii_stl, binary_stl = tmp_path / "a.ply", tmp_path / "a.stl", tmp_path / "b.stl"
    write_ply_ascii(ascii_ply, v, f)
    ascii_stl.write_bytes(_stl_ascii(v, f))
    write_stl_binary(binary_stl, v, f)
    for src in (ascii_ply, ascii_stl, binary_stl):
        out = tmp_path / f"out_{src.name}"
        assert run_batch(src, out, "--quiet").returncode == EXIT_OK
        head = out.read_bytes()[:400]
        if src.suffix == ".ply":
            assert b"format ascii" in head and b"property float nx" not in head
        else:
            assert head.lower().startswith(b"solid") == (src is ascii_stl)
    # a PLY written from an OBJ is binary with normals, as before
    obj = tmp_path / "c.obj"
    write_obj(obj, v, f)
    assert run_batch(obj, tmp_path / "c.ply", "--quiet").returncode == EXIT_OK
    head = (tmp_path / "c.ply").read_bytes()[:400]
    assert b"binary_little_endian" in head and b"property float nx" in head


def _stl_ascii(v: np.ndarray, f: list[tuple[int, ...]]) -> bytes:
    rows = ["solid cut"]
    for face in f:
        rows += ["facet normal 0 0 0", "outer loop", *(f"vertex {x!r} {y!r} {z!r}" for x, y, z in v[list(face)].tolist()),
                 "endloop", "endfacet"]
    return ("\n".join(rows + ["endsolid cut"]) + "\n").encode()


@pytest.mark.parametrize("fmt", ["ply ascii", "ply binary", "stl ascii", "stl binary"])
def test_a_file_cut_short_of_what_its_header_announces_is_refused(tmp_path: Path, fmt: str) -> None:
    # (before: read as far as it went, its missing part capped as a hole, "filled", exit 0)
    v, f = octahedron_with_hole()
    src = tmp_path / ("whole." + fmt.split()[0])
    if fmt == "ply ascii":
        write_ply_ascii(src, v, f)
    elif fmt == "ply binary":
        write_ply_binary(src, v, f)
    elif fmt == "stl ascii":
        src.write_bytes(_stl_ascii(v, f))
    else:
        write_stl_binary(src, v, f)
    whole = run_batch(src, tmp_path / ("out_whole." + fmt.split()[0]), "--quiet")
    assert whole.returncode == EXIT_OK, whole.stderr  # (the file as written: no false alarm)
    cut = tmp_path / ("cut." + fmt.split()[0])
    data = src.read_bytes()
    cut.write_bytes(data[: len(data) - (20 if fmt == "ply ascii" else 40)])

    proc = run_batch(cut, tmp_path / ("out_cut." + fmt.split()[0]), "--quiet", "--report", tmp_path / "r.json")

    assert proc.returncode == EXIT_BAD_INPUT, proc.stderr
    entry = json.loads((tmp_path / "r.json").read_text())["files"][0]
    assert entry["status"] == "error" and "cannot read: the file is cut short" in entry["error"], entry["error"]
    assert not (tmp_path / ("out_cut." + fmt.split()[0])).exists()


@pytest.mark.parametrize("fmt", ["obj", "ply ascii", "ply binary", "stl binary"])
def test_a_file_with_a_nan_coordinate_is_warned_of_and_incomplete(tmp_path: Path, fmt: str) -> None:
    # Blender's importers read NaN and infinity as 0: the vertex sits at the origin, and its
    # hole is filled through it; before, the run said nothing and exited 0
    v, f = octahedron_with_hole()
    v[4, 1] = np.nan if fmt != "ply binary" else np.inf
    ext = "." + fmt.split()[0]
    src, out = tmp_path / f"bad{ext}", tmp_path / f"out{ext}"
    if fmt == "obj":
        write_obj(src, v, f)
    elif fmt == "ply ascii":
        write_ply_ascii(src, v, f)
    elif fmt == "ply binary":
        write_ply_binary(src, v, f)
    else:
        write_stl_binary(src, v, f)

    proc = run_batch(src, out, "--quiet", "--report", tmp_path / "r.json")

    assert proc.returncode == EXIT_INCOMPLETE, proc.stderr
    assert "NaN or infinite coordinate, which Blender reads as 0" in proc.stderr
    report = json.loads((tmp_path / "r.json").read_text())
    corners = sum(4 in face for face in f) if fmt.startswith("stl") else 1
    assert report["files"][0]["non_finite_vertices"] == corners and report["files"][0]["status"] == "incomplete"
    assert report["totals"]["non_finite_vertices"] == corners and "read as 0" in proc.stdout
    assert out.exists()


def test_the_nan_search_passes_over_names_and_odd_headers(tmp_path: Path) -> None:
    # 'nan' in an object's name is no coordinate, and a bare 'format' line in a PLY header
    # (Blender reads the file) was an IndexError, exit 1
    v, f = octahedron_with_hole()
    named = tmp_path / "banana.obj"
    write_obj(named, v, f)
    named.write_text("o Banana_infield\n" + named.read_text())
    proc = run_batch(named, tmp_path / "banana_out.obj", "--quiet")
    assert proc.returncode == EXIT_OK and "NaN" not in proc.stderr
    odd = tmp_path / "odd.ply"
    odd.write_bytes(b"ply\nformat \nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                    b"property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
                    b"0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n")
    assert run_batch(odd, tmp_path / "odd_out.ply", "--quiet").returncode == EXIT_OK


def test_an_obj_s_material_file_beside_out_is_kept_without_overwrite(tmp_path: Path) -> None:
    # a model with a material: its OBJ comes with a material file, which must not replace one
    # that is there; a model without one writes none, and a file of that name is no obstacle
    v, f = octahedron_with_hole()
    src = tmp_path / "scan.obj"
    write_obj(src, v, f)
    _write(tmp_path / "scan.mtl", "newmtl paint\nKd 0.8 0.1 0.1\n")
    src.write_text("mtllib scan.mtl\nusemtl paint\n" + src.read_text())
    out = tmp_path / "filled.obj"
    mtl = _write(tmp_path / "filled.mtl", "the user's own materials")

    proc = run_batch(src, out)

    assert proc.returncode == EXIT_BAD_INPUT
    assert "filled.mtl" in proc.stderr and "already exists" in proc.stderr
    assert mtl.read_text() == "the user's own materials" and not out.exists()
    assert run_batch(src, out, "--overwrite").returncode == EXIT_OK
    assert "newmtl" in mtl.read_text()
    plain, plain_out = _octa(tmp_path / "plain.obj"), tmp_path / "plain_filled.obj"
    other = _write(tmp_path / "plain_filled.mtl", "someone else's")
    assert run_batch(plain, plain_out, "--quiet").returncode == EXIT_OK and other.read_text() == "someone else's"


# --------------------------------------------------------------------------------------------
# Policies, options and exit statuses


def test_outer_border_left_open_by_policy_is_success(tmp_path: Path) -> None:
    v, f = grid_with_hole()
    src, out, rep = tmp_path / "grid.obj", tmp_path / "grid_filled.obj", tmp_path / "r.json"
    write_obj(src, v, f)

    proc = run_batch(src, out, "--report", rep)

    assert proc.returncode == EXIT_OK, proc.stderr
    holes = report_holes(json.loads(rep.read_text()))
    assert sorted((h["boundary_edges"], h["status"]) for h in holes) == [(4, "filled"), (12, "skipped")]
    assert json.loads(rep.read_text())["totals"]["skipped_outer_border"] == 1
    v_out, f_out, _, _ = read_obj(out)
    assert boundary_edge_count(f_out) == 12


def test_faces_turned_over_at_a_rim_are_counted_and_warned_of_and_the_hole_filled(tmp_path: Path) -> None:
    v, f = grid_with_hole(6)
    rim = {2 * 6 + 2, 2 * 6 + 3, 3 * 6 + 2, 3 * 6 + 3}  # (the centre cell's corners)
    at = [i for i, face in enumerate(f) if rim & set(face)][:2]
    f = [face[::-1] if i in at else face for i, face in enumerate(f)]
    src, out, rep = tmp_path / "turned.obj", tmp_path / "turned_filled.obj", tmp_path / "r.json"
    write_obj(src, v, f)

    proc = run_batch(src, out, "--report", rep)

    assert proc.returncode == EXIT_OK, proc.stderr
    assert "2 faces wound against the rest of their mesh, left so" in proc.stdout
    assert "warning: turned.obj [turned]: 2 faces are wound against the rest of the mesh" in proc.stderr
    report = json.loads(rep.read_text())
    assert report["totals"]["turned_faces"] == 2 and report["files"][0]["totals"]["turned_faces"] == 2
    holes = report_holes(report)
    assert sorted((h["boundary_edges"], h["status"]) for h in holes) == [(4, "filled"), (20, "skipped")]
    v_out, f_out, _, _ = read_obj(out)
    assert boundary_edge_count(f_out) == 20
    assert [f_out[i] for i in at] == [f[i] for i in at]  # (left as they were)


def test_an_outer_border_over_the_size_limit_and_a_loose_triangle_are_no_failures(tmp_path: Path) -> None:
    v, f = grid_with_hole()
    v = np.vstack([v, [[10.0, 0.0, 0.0], [11.0, 0.0, 0.0], [10.0, 1.0, 0.0]]])
    f = [*f, (len(v) - 3, len(v) - 2, len(v) - 1)]  # a loose triangle beside the sheet
    src, out, rep = tmp_path / "grid.obj", tmp_path / "grid_filled.obj", tmp_path / "r.json"
    write_obj(src, v, f)

    # the sheet's 12-edge border is over the limit, but it is an outer border, not a hole
    proc = run_batch(src, out, "--max-hole-edges", "4", "--report", rep)

    assert proc.returncode == EXIT_OK, proc.stderr
    holes = report_holes(json.loads(rep.read_text()))
    assert sorted((h["boundary_edges"], h["status"]) for h in holes) == [(3, "skipped"), (4, "filled"), (12, "skipped")]
    assert json.loads(rep.read_text())["totals"]["skipped_outer_border"] == 1


def test_object_fills_the_named_object_and_writes_the_others_as_they_were(tmp_path: Path) -> None:
    v, f = octahedron_with_hole()
    src, out = tmp_path / "two.obj", tmp_path / "two_filled.obj"
    lines = ["o first"] + [f"v {x!r} {y!r} {z!r}" for x, y, z in v.tolist()]
    lines += ["f " + " ".join(str(i + 1) for i in face) for face in f]
    lines += ["o second"] + [f"v {x + 5.0!r} {y!r} {z!r}" for x, y, z in v.tolist()]
    lines += ["f " + " ".join(str(i + 1 + len(v)) for i in face) for face in f]
    src.write_text("\n".join(lines) + "\n")

    proc = run_batch(src, out, "--object", "second")

    assert proc.returncode == EXIT_OK, proc.stderr
    v_out, f_out, _, _ = read_obj(out)
    first = [face for face in f_out if v_out[list(face)][:, 0].max() < 2.5]
    second = [face for face in f_out if v_out[list(face)][:, 0].min() > 2.5]
    assert len(first) == 7 and boundary_edge_count(first) == 3  # written, hole still open
    assert len(second) == 8 and boundary_edge_count(second) == 0  # filled


def test_an_obj_of_a_model_too_small_for_six_decimals_gets_a_warning(tmp_path: Path) -> None:
    v, f = octahedron_with_hole()
    for scale, warned in ((1e-6, True), (1.0, False)):
        src, out = tmp_path / f"octa{scale}.obj", tmp_path / f"octa{scale}_filled.obj"
        write_obj(src, v * scale, f)
        proc = run_batch(src, out)
        assert proc.returncode == EXIT_OK, proc.stderr
        assert ("warning" in proc.stderr and "six decimals" in proc.stderr) == warned, proc.stderr


def test_hole_over_the_size_limit_gives_status_3_and_still_writes_the_rest(tmp_path: Path) -> None:
    v, f = grid_with_hole()
    src, out, rep = tmp_path / "grid.obj", tmp_path / "grid_out.ply", tmp_path / "r.json"
    write_obj(src, v, f)

    proc = run_batch(src, out, "--max-hole-edges", "3", "--report", rep)

    assert proc.returncode == EXIT_INCOMPLETE, proc.stderr
    report = json.loads(rep.read_text())
    hole = next(h for h in report_holes(report) if h["boundary_edges"] == 4)
    assert hole["status"] == "skipped" and "outer border" not in hole["reason"]
    assert report["files"][0]["status"] == "incomplete" and out.exists()
    assert "skipped" in proc.stderr and hole["reason"] in proc.stderr


def test_options_reach_the_engine_and_the_report(tmp_path: Path) -> None:
    v, f = grid_with_hole()
    src, out, rep = tmp_path / "grid.obj", tmp_path / "g.obj", tmp_path / "r.json"
    write_obj(src, v, f)

    proc = run_batch(
        src, out, "--report", rep, "--fairing", "harmonic", "--fairing-weights", "uniform",
        "--target-edge-length", "0.5", "--edge-length-scale", "0.8", "--sizing", "uniform", "--fill-outer-border",
        "--no-threshold-circle", "--threshold-radius-factor", "0.7", "--threshold-only-if-better",
        "--no-overlap-check",
        "--no-boundary-guard", "--boundary-distance-factor", "0.3", "--boundary-enlarge-factor", "1.5",
        "--boundary-max-bisections", "5", "--max-hole-edges", "40", "--relax-iterations", "3",
        "--snap-min-angle", "20", "--no-check-intersections", "--interior", "front",
        "--lattice-margin", "1.5", "--lattice-min-triangles", "50", "--lattice-smoothing", "2",
    )  # fmt: skip

    assert proc.returncode == EXIT_OK, proc.stderr
    report = json.loads(rep.read_text())
    expected = core.FillOptions(
        target_edge_length=0.5, edge_length_scale=0.8, sizing="uniform", fairing="harmonic", fairing_weights="uniform",
        max_hole_edges=40, fill_outer_border=True, relax_iterations=3, snap_min_angle_deg=20.0,
        check_intersections=False, interior="front", lattice_margin=1.5, lattice_min_triangles=50,
        lattice_smoothing=2,
        threshold_circle=core.ThresholdCircle(enabled=False, radius_factor=0.7, only_if_better=True),
        overlap_check=core.OverlapCheck(enabled=False),
        boundary_guard=core.BoundaryGuard(enabled=False, distance_factor=0.3, enlarge_factor=1.5, max_bisections=5),
    )  # fmt: skip
    assert report["options"] == expected.as_dict()
    assert report["totals"]["filled"] == 2  # the outer border too, as asked (and unchecked)


def test_help_documents_every_engine_option_and_the_exit_statuses() -> None:
    flags = {
        "target_edge_length": "--target-edge-length", "edge_length_scale": "--edge-length-scale",
        "sizing": "--sizing", "fairing": "--fairing", "fairing_weights": "--fairing-weights",
        "relax_iterations": "--relax-iterations", "flip_edges": "--flip-edges",
        "weld_pinches": "--weld-pinches", "chord_split": "--chord-split",
        "overhung_planes": "--overhung-planes", "circle_frame": "--circle-frame",
        "join_islands": "--join-islands",
        "snap_min_angle_deg": "--snap-min-angle", "ear_split_min_angle_deg": "--ear-split-min-angle",
        "max_hole_edges": "--max-hole-edges", "max_patch_triangles": "--max-patch-triangles",
        "fill_outer_border": "--fill-outer-border",
        "check_intersections": "--check-intersections", "interior": "--interior",
        "lattice_margin": "--lattice-margin", "lattice_min_triangles": "--lattice-min-triangles",
        "lattice_smoothing": "--lattice-smoothing",
        "threshold_circle.enabled": "--threshold-circle",
        "threshold_circle.radius_factor": "--threshold-radius-factor",
        "threshold_circle.only_if_better": "--threshold-only-if-better",
        "overlap_check.enabled": "--overlap-check", "boundary_guard.enabled": "--boundary-guard",
        "boundary_guard.distance_factor": "--boundary-distance-factor",
        "boundary_guard.enlarge_factor": "--boundary-enlarge-factor",
        "boundary_guard.max_bisections": "--boundary-max-bisections",
    }  # fmt: skip
    internal = {"reject_invalid_patches", "max_steps_factor"}  # benchmark / safety knobs, not user options
    names = set()
    for fld in fields(core.FillOptions):
        value = getattr(core.FillOptions(), fld.name)
        if hasattr(value, "__dataclass_fields__"):
            names |= {f"{fld.name}.{g.name}" for g in fields(value)}
        else:
            names.add(fld.name)
    assert names - internal == set(flags), "a FillOptions field without a batch flag (or a stale flag)"

    proc = run_batch("--help")

    assert proc.returncode == 0
    text = " ".join(proc.stdout.split())
    for flag in [
        *flags.values(),
        "--report",
        "--overwrite",
        "--jobs",
        "--object",
        "--quiet",
        "--no-overlap-check",
    ]:
        assert flag in text
    for status in ("0 every requested hole", "1 unexpected error", "2 bad usage", "3 some holes"):
        assert status in text
    offered = text.split("--fairing {", 1)[1].split("}", 1)[0].split(",")
    assert sorted(offered) == sorted(core.options.FAIRING_MODES)  # every fairing of the engine


def test_blender_style_argv_after_double_dash_is_used(tmp_path: Path) -> None:
    """How `blender -b ... -P eafm_addon/batch.py -- IN OUT` runs the file: as __main__, Blender's own
    arguments before `--`. No Blender binary is installed here, so this runs the file the same way
    under the bpy module (runpy as __main__, with Blender's argv)."""
    v, f = octahedron_with_hole()
    src, out = tmp_path / "o.obj", tmp_path / "o_filled.obj"
    write_obj(src, v, f)
    argv = [
        "blender",
        "-b",
        "--factory-startup",
        "--python-exit-code",
        "1",
        "-P",
        str(SCRIPT),
        "--",
        str(src),
        str(out),
    ]
    code = f"import runpy, sys; sys.argv = {argv!r}; runpy.run_path({str(SCRIPT)!r}, run_name='__main__')"

    proc = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=300, check=False
    )

    assert proc.returncode == EXIT_OK, proc.stderr
    assert len(read_obj(out)[1]) == 8
    direct = run_batch("--", src, tmp_path / "again.obj")  # `--` also accepted by the python form
    assert direct.returncode == EXIT_OK, direct.stderr


# --------------------------------------------------------------------------------------------
# Folders and parallel workers


def test_folder_run_with_two_jobs_processes_each_file_and_merges_the_reports(tmp_path: Path) -> None:
    src, out, rep = tmp_path / "scans", tmp_path / "filled", tmp_path / "report.json"
    src.mkdir()
    v, f = octahedron_with_hole()
    write_obj(src / "a_octa.obj", v, f)
    write_ply_ascii(src / "b_octa.ply", v, f)
    gv, gf = grid_with_hole()
    write_obj(src / "c_grid.obj", gv, gf)
    (src / "notes.txt").write_text("not a mesh; ignored")

    proc = run_batch(src, out, "--jobs", "2", "--report", rep)

    assert proc.returncode == EXIT_OK, proc.stderr
    assert len(proc.stdout.strip().splitlines()) == 1 and "3 files" in proc.stdout
    assert sorted(p.name for p in out.iterdir()) == ["a_octa.obj", "b_octa.ply", "c_grid.obj"]
    report = json.loads(rep.read_text())
    assert [Path(f["input"]).name for f in report["files"]] == ["a_octa.obj", "b_octa.ply", "c_grid.obj"]
    assert report["totals"]["files"] == 3 and report["totals"]["files_filled"] == 3
    assert report["totals"]["filled"] == 3 and report["totals"]["skipped_outer_border"] == 1
    assert len(read_ply(out / "b_octa.ply")[1]) == 8
    assert_report_matches_mesh(
        {"files": [report["files"][2]], "totals": report["files"][2]["totals"], "exit_status": 0},
        gv, gf, *read_obj(out / "c_grid.obj")[:2],
    )  # fmt: skip


def test_a_folder_of_many_files_is_shared_by_the_workers_in_order(tmp_path: Path) -> None:
    src, out, rep = tmp_path / "scans", tmp_path / "filled", tmp_path / "report.json"
    src.mkdir()
    v, f = octahedron_with_hole()
    names = [f"{k:02d}_octa.obj" for k in range(9)]
    for k, name in enumerate(names):
        write_obj(src / name, v * (1.0 + k), f)
    (src / "05_broken.ply").write_text("ply\nformat ascii 1.0\nelement vertex 3\nend_header\n")

    proc = run_batch(src, out, "--jobs", "2", "--report", rep)

    assert proc.returncode == EXIT_BAD_INPUT
    report = json.loads(rep.read_text())
    assert [Path(e["input"]).name for e in report["files"]] == sorted([*names, "05_broken.ply"])
    assert report["totals"]["files_filled"] == 9 and sorted(p.name for p in out.iterdir()) == names
    errors = [line for line in proc.stderr.splitlines() if line.startswith("batch.py: error:")]
    assert len(errors) == 1 and "05_broken.ply" in errors[0]


#: A stand-in for a ``--serve`` worker (the hand-out is the parent's; this answers as the real
#: one does, with Blender-like chatter between its lines): ``crash.obj`` ends it with status 3,
#: ``garbage.obj`` gets bytes that are no UTF-8 and an entry that is no JSON, after which it waits
#: for more, and ``slow.obj`` waits until ``last.obj`` (the run's last file) has been answered by
#: another worker (for 30 s at most: a hand-out that holds it back fails, it does not hang).
FAKE_WORKER = r"""
import json, os, sys, time
from pathlib import Path
print("Blender 5.0 (chatter)")
print("eafm-batch-ready", flush=True)
for line in iter(sys.stdin.readline, ""):
    source, target = json.loads(line)
    name, release = Path(source).name, Path(source).with_name("release")
    if name == "crash.obj":
        sys.exit(3)
    if name == "garbage.obj":
        sys.stdout.buffer.write(b"Read prefs: /home/j\xf6rg\neafm-batch-entry {not json\n")
        sys.stdout.flush()
        continue
    deadline = time.time() + 30.0
    while name == "slow.obj" and not release.exists() and time.time() < deadline:
        time.sleep(0.02)
    if name == "last.obj":
        release.touch()
    env = {k: os.environ.get(k) for k in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "PATH")}
    print("eafm-batch-entry " + json.dumps({"input": source, "pid": os.getpid(), "env": env}), flush=True)
"""


def test_workers_take_the_next_file_when_free_and_a_broken_worker_costs_one_file(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    # one worker is held by a slow file until the other has done every other file (with files
    # cut into fixed runs it would wait for its run's share); a worker that dies mid-file, or
    # answers what cannot be read, gives that file an error and a new worker goes on
    batch = _batch_module()
    monkeypatch.delenv("OPENBLAS_NUM_THREADS", raising=False)
    monkeypatch.setenv("OMP_NUM_THREADS", "3")
    names = ["slow", *(f"a{k}" for k in range(5)), "crash", "b0", "garbage", "c0", "last"]
    jobs = [batch.Job(tmp_path / f"{name}.obj", tmp_path / "out" / f"{name}.obj") for name in names]
    entries: dict[int, dict] = {}
    batch.Workers(jobs, [sys.executable, "-c", FAKE_WORKER], entries.__setitem__).run(2)

    assert sorted(entries) == list(range(len(jobs)))
    crash = entries[names.index("crash")]
    assert crash["status"] == "error" and "crash.obj: worker process ended with status 3 while filling it" in crash["error"]
    garbage = entries[names.index("garbage")]
    assert garbage["status"] == "error" and "garbage.obj: worker process ended" in garbage["error"]
    broken = {names.index("crash"), names.index("garbage")}
    served = [entries[k] for k in range(len(jobs)) if k not in broken]
    assert [Path(e["input"]).stem for e in served] == [n for n in names if n not in {"crash", "garbage"}]
    pids = [e["pid"] for e in served]
    assert pids.count(pids[0]) == 1, "the slow file's worker took no other"
    assert len(set(pids)) == 4  # (the slow one's; the other's before the crash, between, after the garbage)
    env = served[0]["env"]
    assert env["OPENBLAS_NUM_THREADS"] == "1" and env["OMP_NUM_THREADS"] == "3", "one thread unless the user set it"
    assert env["PATH"] == os.environ["PATH"]


@pytest.mark.parametrize("command, expected", [
    (["/nonexistent/blender"], "cannot start a worker process"),
    ([sys.executable, "-c", "import sys; sys.exit(4)"], "worker process ended with status 4 before it was ready"),
], ids=["no such program", "ends while starting"])
def test_workers_that_cannot_start_give_every_file_an_error(tmp_path: Path, command: list[str], expected: str) -> None:
    batch = _batch_module()
    jobs = [batch.Job(tmp_path / f"{k}.obj", tmp_path / "out" / f"{k}.obj") for k in range(5)]
    entries: dict[int, dict] = {}
    batch.Workers(jobs, command, entries.__setitem__).run(2)
    assert sorted(entries) == list(range(5))
    assert all(e["status"] == "error" and expected in e["error"] and e["input"] == str(jobs[k].input)
               for k, e in entries.items())


def _batch_module():
    """eafm_addon/batch.py loaded as it loads itself when started as a script (the repository as
    the package ``eafm_hole_fill``), for a look at one function in this process."""
    import importlib
    import types

    import bpy  # noqa: F401  (before the add-on's modules, as in the script)

    if "eafm_hole_fill" not in sys.modules:
        package = types.ModuleType("eafm_hole_fill")
        package.__path__ = [str(ROOT)]
        sys.modules["eafm_hole_fill"] = package
    return importlib.import_module("eafm_hole_fill.eafm_addon.batch")


def test_a_run_stopped_halfway_leaves_the_report_of_the_files_done_and_resumes(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    # (before: Ctrl+C left no report, and a second run failed on every file already written)
    batch = _batch_module()
    scans, out = tmp_path / "scans", tmp_path / "out"
    scans.mkdir()
    v, f = octahedron_with_hole()
    for name in ("a", "b", "c"):
        write_obj(scans / f"{name}.obj", v, f)
    real = batch.process_file
    calls: list[str] = []

    def stopping(job, args, options):  # (Ctrl+C while the second file is read)
        calls.append(job.input.name)
        if len(calls) == 2:
            raise KeyboardInterrupt
        return real(job, args, options)

    monkeypatch.setattr(batch, "process_file", stopping)
    with pytest.raises(KeyboardInterrupt):
        batch.main([str(scans), str(out), "--quiet", "--report", str(tmp_path / "r.json")])
    partial = json.loads((tmp_path / "r.json").read_text())
    assert partial["interrupted"] is True and [Path(e["input"]).name for e in partial["files"]] == ["a.obj"]
    assert (out / "a.obj").exists() and not (out / "b.obj").exists()
    monkeypatch.setattr(batch, "process_file", real)

    again = run_batch(scans, out, "--quiet", "--skip-existing", "--report", tmp_path / "r2.json")

    assert again.returncode == EXIT_OK, again.stderr
    report = json.loads((tmp_path / "r2.json").read_text())
    assert [e["status"] for e in report["files"]] == ["skipped", "filled", "filled"]
    assert report["totals"]["files_skipped"] == 1 and "1 file skipped (OUT exists)" in again.stdout
    assert "interrupted" not in report
    assert run_batch(scans, out, "--skip-existing", "--overwrite").returncode == EXIT_BAD_INPUT


def test_ctrl_c_ends_the_run_with_status_130_and_one_line(monkeypatch: pytest.MonkeyPatch,
                                                          capsys: pytest.CaptureFixture[str]) -> None:
    batch = _batch_module()

    def interrupted() -> int:
        raise KeyboardInterrupt

    monkeypatch.setattr(batch, "_run_as_script", interrupted)
    assert batch._interruptible() == 130
    assert capsys.readouterr().err.strip() == "batch.py: interrupted"


def test_ctrl_c_while_blender_loads_or_starts_waits_for_the_end_of_it() -> None:
    # (interrupted inside, Blender's module prints a traceback per add-on and goes on half set up)
    batch = _batch_module()
    reached_end = False
    with pytest.raises(KeyboardInterrupt):
        with batch.interrupts_deferred():
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.05)
            reached_end = True
    assert reached_end
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
    with pytest.raises(KeyboardInterrupt):  # (a load that fails after the Ctrl+C: it is not lost)
        with batch.interrupts_deferred():
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.05)
            raise RuntimeError("cannot read")
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:  # (a run started with Ctrl+C ignored, as in the background of a script, keeps it so)
        with batch.interrupts_deferred():
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.05)
        assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN
    finally:
        signal.signal(signal.SIGINT, previous)


def test_ctrl_c_in_a_run_with_jobs_stops_it_with_one_line_and_nothing_half_written(tmp_path: Path) -> None:
    # Ctrl+C at a terminal reaches the run's process group: the parent alone (its workers have a
    # session of their own), which stops the workers; none prints a traceback or an error
    src, out = tmp_path / "scans", tmp_path / "filled"
    src.mkdir()
    v, f = octahedron_with_hole()
    write_obj(src / "a_octa.obj", v, f)
    for k in range(6):
        shutil.copy(ROOT / "tests" / "data" / "elephant-with-holes.obj", src / f"z{k}_elephant.obj")
    env = dict(os.environ)
    env.pop("PYTHONPATH", None)
    proc = subprocess.Popen([sys.executable, str(SCRIPT), src, out, "--jobs", "2", "--quiet"], cwd=ROOT, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    assert proc.stderr is not None
    lines = []
    for line in proc.stderr:  # (until the first file is done: the workers are filling the next)
        lines.append(line)
        if line.startswith("[1/7]"):
            break
    os.killpg(proc.pid, signal.SIGINT)
    rest, err = proc.communicate(timeout=120)
    err = "".join(lines) + err
    assert proc.returncode == 130, err[-2000:]
    assert err.count("batch.py: interrupted") == 1 and "Traceback" not in err and "status 130" not in err, err[-2000:]
    written = sorted(p.name for p in out.iterdir())
    assert not [name for name in written if ".tmp" in name], written
    assert len([name for name in written if name.endswith(".obj")]) < 7


def test_folder_run_reports_a_bad_file_and_still_fills_the_others(tmp_path: Path) -> None:
    src, out, rep = tmp_path / "scans", tmp_path / "filled", tmp_path / "report.json"
    src.mkdir()
    v, f = octahedron_with_hole()
    write_obj(src / "good.obj", v, f)
    (src / "broken.ply").write_text("ply\nformat ascii 1.0\nelement vertex 3\nend_header\n")

    proc = run_batch(src, out, "--jobs", "2", "--report", rep)

    assert proc.returncode == EXIT_BAD_INPUT
    assert "broken.ply" in proc.stderr and "cannot read" in proc.stderr
    errors = [line for line in proc.stderr.splitlines() if line.startswith("batch.py: error:")]
    assert len(errors) == 1, errors  # (the worker's, not again the parent's)
    assert sorted(p.name for p in out.iterdir()) == ["good.obj"]
    statuses = {Path(f["input"]).name: f["status"] for f in json.loads(rep.read_text())["files"]}
    assert statuses == {"broken.ply": "error", "good.obj": "filled"}


def test_the_report_gives_each_error_a_kind_each_hole_a_code_and_each_file_its_warnings(tmp_path: Path) -> None:
    """What a script needs to decide per file without reading the prose (/tmp/h22 4): an
    ``error_kind`` per failed file, a ``code`` per hole, and the warnings stderr had."""
    src, out, rep = tmp_path / "scans", tmp_path / "filled", tmp_path / "report.json"
    src.mkdir()
    out.mkdir()
    v, f = octahedron_with_hole()
    write_obj(src / "good.obj", v, f)
    write_obj(src / "tiny.obj", v * 2e-5, f)  # (edges under OBJ_EDGE_WARNING: the OBJ's six decimals)
    write_obj(src / "done.obj", v, f)
    write_obj(out / "done.obj", v, f)
    (src / "broken.ply").write_text("ply\nformat ascii 1.0\nelement vertex 3\nend_header\n")
    (src / "empty.obj").write_text("# only a comment\nv 0 0 0\n")

    run_batch(src, out, "--report", rep)

    files = {Path(f["input"]).name: f for f in json.loads(rep.read_text())["files"]}
    assert {name: f["error_kind"] for name, f in files.items()} == {
        "good.obj": None, "tiny.obj": None, "done.obj": "exists", "broken.ply": "unreadable", "empty.obj": "no_mesh"}
    assert files["good.obj"]["warnings"] == [] and len(files["tiny.obj"]["warnings"]) == 1
    assert "six decimals" in files["tiny.obj"]["warnings"][0]
    assert [h["code"] for o in files["good.obj"]["objects"] for h in o["holes"]] == ["filled"]


# --------------------------------------------------------------------------------------------
# Bad input: a clear message, status 2, nothing written


def _octa(path: Path) -> Path:
    write_obj(path, *octahedron_with_hole())
    return path


BAD_INPUTS = {
    "missing input": (lambda d: d / "nope.obj", "no such file"),
    "unsupported input extension": (lambda d: _write(d / "scan.fbx", "x"), "unsupported input format"),
    "corrupt ply": (lambda d: _write(d / "bad.ply", "ply\nformat ascii 1.0\nelement vertex 3\nend_header\n1 2\n"), "cannot read"),
    "corrupt blend": (lambda d: _write(d / "bad.blend", "BLENDER-v500" + "garbage" * 20), "cannot read"),
    "corrupt stl": (lambda d: _write(d / "bad.stl", "solid x\n facet garbage\n"), "cannot read"),
    "obj without a mesh": (lambda d: _write(d / "empty.obj", "# only a comment\nv 0 0 0\n"), "no mesh"),
    "input is a folder of nothing": (lambda d: (d / "nothing").mkdir() or d / "nothing", "no .obj"),
    # (Blender leaves such a face out, and its hole would be capped: the file is damaged)
    "obj face naming a missing vertex": (lambda d: _write(d / "bad.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\n"
                                                          "f 1 2 3\nf 2 4 3\nf 2 4 9\n"), "a vertex the file does not have"),
    "ply face naming a missing vertex": (lambda d: _write(d / "bad.ply", PLY_SQUARE + "3 0 1 2\n3 1 3 2\n3 1 3 9\n"),
                                         "a vertex the file does not have"),
    # (the importer echoes the lines it does not know, raw bytes too: stderr stays UTF-8 text,
    # or run_batch's decoding would raise)
    "obj of random bytes": (lambda d: _write_bytes(d / "noise.obj", bytes(np.random.default_rng(5).integers(
        128, 256, 4000, dtype=np.uint8)).replace(b"\x0a", b"") + b"\n" * 3), "no mesh"),
}  # fmt: skip

PLY_SQUARE = ("ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
              "element face 3\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n1 1 0\n")


def _write_bytes(path: Path, data: bytes) -> Path:
    path.write_bytes(data)
    return path


def _write(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


@pytest.mark.parametrize("case", sorted(BAD_INPUTS))
def test_bad_input_is_refused_with_status_2_and_no_output(tmp_path: Path, case: str) -> None:
    make, message = BAD_INPUTS[case]
    src = make(tmp_path)
    out_dir = tmp_path / "out"
    out = out_dir / "result.obj" if not src.is_dir() else out_dir

    proc = run_batch(src, out, "--report", tmp_path / "r.json")

    assert proc.returncode == EXIT_BAD_INPUT, proc.stderr
    assert message in proc.stderr and src.name in proc.stderr
    assert not out_dir.exists() or not any(out_dir.iterdir()), "no output file may be left behind"
    if "missing vertex" in case:  # (the importer's warnings on a refused file are in its report too)
        (entry,) = json.loads((tmp_path / "r.json").read_text())["files"]
        assert any("Blender's importer" in w and "vertex index" in w.lower() for w in entry["warnings"]), entry["warnings"]


def test_an_obj_line_element_naming_a_missing_vertex_is_no_face_left_out(tmp_path: Path) -> None:
    """Blender warns of an ``l`` element's bad index as of a face's, but a line leaves no hole:
    the file is read and filled (found in review: it was refused as if a face were missing)."""
    src = _write(tmp_path / "lines.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\nf 2 4 3\nl 1 9\n")

    proc = run_batch(src, tmp_path / "out.obj")

    assert proc.returncode == EXIT_OK, proc.stderr
    assert (tmp_path / "out.obj").exists()


def test_output_equal_to_input_is_refused_without_overwrite(tmp_path: Path) -> None:
    src = _octa(tmp_path / "scan.obj")
    before = src.read_bytes()

    proc = run_batch(src, src)

    assert proc.returncode == EXIT_BAD_INPUT
    assert "scan.obj" in proc.stderr and "--overwrite" in proc.stderr and "input file" in proc.stderr
    assert src.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["scan.obj"]


def test_output_equal_to_input_is_replaced_with_overwrite(tmp_path: Path) -> None:
    src = _octa(tmp_path / "scan.obj")

    proc = run_batch(src, src, "--overwrite")

    assert proc.returncode == EXIT_OK, proc.stderr
    assert len(read_obj(src)[1]) == 8
    assert sorted(p.name for p in tmp_path.iterdir()) == ["scan.obj"]


def test_existing_output_is_kept_without_overwrite(tmp_path: Path) -> None:
    src = _octa(tmp_path / "scan.obj")
    out = _write(tmp_path / "filled.obj", "precious")

    proc = run_batch(src, out)

    assert proc.returncode == EXIT_BAD_INPUT
    assert "filled.obj" in proc.stderr and "already exists" in proc.stderr
    assert out.read_text() == "precious"


def test_unwritable_output_is_refused_before_any_work(tmp_path: Path) -> None:
    src = _octa(tmp_path / "scan.obj")
    blocker = _write(tmp_path / "blocker", "a file where OUT's folder should be")

    proc = run_batch(src, blocker / "filled.obj")

    assert proc.returncode == EXIT_BAD_INPUT
    assert "filled.obj" in proc.stderr and "cannot write" in proc.stderr
    assert blocker.read_text().startswith("a file")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["blocker", "scan.obj"]


def test_a_report_path_that_is_a_folder_is_refused_before_any_work(tmp_path: Path) -> None:
    src = _octa(tmp_path / "scan.obj")
    folder = tmp_path / "reports"
    folder.mkdir()

    proc = run_batch(src, tmp_path / "filled.obj", "--report", folder)

    assert proc.returncode == EXIT_BAD_INPUT
    assert "is a folder" in proc.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["reports", "scan.obj"]  # (no output written)
    assert list(folder.iterdir()) == []


def test_unsupported_output_extension_is_refused(tmp_path: Path) -> None:
    src = _octa(tmp_path / "scan.obj")

    proc = run_batch(src, tmp_path / "scan.fbx")

    assert proc.returncode == EXIT_BAD_INPUT
    assert "scan.fbx" in proc.stderr and "unsupported output format" in proc.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["scan.obj"]


def test_missing_object_name_lists_the_mesh_objects(tmp_path: Path) -> None:
    src = _octa(tmp_path / "octa.obj")

    proc = run_batch(src, tmp_path / "out.obj", "--object", "Suzanne")

    assert proc.returncode == EXIT_BAD_INPUT
    assert "Suzanne" in proc.stderr and "octa" in proc.stderr
    assert not (tmp_path / "out.obj").exists()


@pytest.mark.parametrize(
    "args",
    [["--frobnicate"], ["--fairing", "cubic"], ["--edge-length-scale", "0"], ["--target-edge-length", "nan"],
     ["--jobs", "0"], []],
    ids=["unknown option", "bad choice", "engine rejects value", "not a number", "zero jobs", "no arguments"],
)
def test_bad_usage_gives_status_2(tmp_path: Path, args: list[str]) -> None:
    src = _octa(tmp_path / "octa.obj")
    files = [src, tmp_path / "out.obj"] if args else []

    proc = run_batch(*files, *args)

    assert proc.returncode == EXIT_BAD_INPUT
    assert "error" in proc.stderr
    assert not (tmp_path / "out.obj").exists()
