"""Headless batch filling: mesh files in, filled mesh files and a JSON report out.

Two ways to start it, with identical results::

    blender -b --factory-startup --python-exit-code 1 -P eafm_addon/batch.py -- IN OUT [options]
    python eafm_addon/batch.py IN OUT [options]          # where the bpy module is installed

IN is an OBJ, PLY, STL or .blend file, or a folder of them (OUT is then a folder too). Every hole
of every mesh object is filled through :func:`eafm_addon.bridge.fill_object`, the same plain
function the operator calls. Run with ``--help`` for the options and the exit statuses.

Nothing here touches ``sys.path``: started as a script, the repository is loaded as the package
it is when installed (see the end of this file), so the relative imports below work both ways.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import mmap
import os
import signal
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from .. import core

#: Exit statuses (also in ``--help``).
EXIT_OK = 0  # every requested hole filled (outer borders left open by policy count as fine)
EXIT_ERROR = 1  # unexpected error (also what Blender's --python-exit-code 1 returns on a crash)
EXIT_BAD_INPUT = 2  # bad usage, unreadable/unsupported input, no mesh, refused or unwritable OUT
EXIT_INCOMPLETE = 3  # some holes were skipped (size limit) or failed

FORMATS = (".obj", ".ply", ".stl", ".blend")
REPORT_FORMAT = "eafm-hole-fill-batch-report"
REPORT_VERSION = 1
#: The name the repository is loaded under when this file is started as a script.
SCRIPT_PACKAGE = "eafm_hole_fill"

# File status in the report.
FILE_FILLED = "filled"
FILE_INCOMPLETE = "incomplete"
FILE_ERROR = "error"
FILE_SKIPPED = "skipped"  # (--skip-existing: OUT was there already)


#: A file's ``error_kind`` in the report (``None`` without an error), for a script to branch on:
#: the input is not there (``missing``), cannot be read or is cut short (``unreadable``), holds no
#: mesh with faces (``no_mesh``), has an object the engine cannot take (``bad_mesh``); OUT is there
#: already (``exists``) or cannot be written (``unwritable``); a worker process failed (``worker``);
#: a bug (``internal``).
ERROR_KINDS = ("missing", "unreadable", "no_mesh", "bad_mesh", "exists", "unwritable", "worker", "internal")


class BatchError(Exception):
    """A problem with one file that the user can fix; ``status`` is the exit status it maps to,
    ``kind`` one of ``ERROR_KINDS``, ``warnings`` what Blender's importer said of the file
    before it was refused (for the file's ``warnings``)."""

    def __init__(self, message: str, status: int = EXIT_BAD_INPUT, kind: str = "unreadable",
                 warnings: Sequence[str] = ()) -> None:
        super().__init__(message)
        assert kind in ERROR_KINDS, kind
        self.status = status
        self.kind = kind
        self.warnings = list(warnings)


# --------------------------------------------------------------------------------------------
# Command line


def script_argv(argv: Sequence[str]) -> list[str]:
    """The script's own arguments: those after ``--`` (Blender's convention), else all but argv[0]."""
    argv = list(argv)
    if "--" in argv:
        return argv[argv.index("--") + 1 :]
    return argv[1:]


EPILOG = """\
exit status:
  0  every requested hole was filled (a loop left open because it is the outer border of an
     open sheet, by the --no-fill-outer-border policy, is not a failure)
  1  unexpected error (a bug; Blender's --python-exit-code 1 gives the same on a crash)
  2  bad usage or bad input: missing, unreadable, corrupt or unsupported file, no mesh,
     OUT exists or equals IN without --overwrite, OUT not writable
  3  some holes were skipped (larger than --max-hole-edges) or failed, or a mesh looks
     unwelded (a triangle soup: merge its vertices by distance first), or the file has
     NaN or infinite coordinates (Blender reads them as 0)
  In a folder run the most serious status wins, in the order 2, 1, 3, 0.

Output files are written to a temporary file beside OUT and renamed, so a failed run never
leaves a partial file. Progress goes to stderr, the one-line summary to stdout.
"""


def build_parser() -> argparse.ArgumentParser:
    from .. import core

    d = core.FillOptions()
    p = argparse.ArgumentParser(
        prog="batch.py",
        description="Fill the holes of triangle meshes with the EAFM method, without a window. "
        "Run as `python eafm_addon/batch.py IN OUT [options]` or as "
        "`blender -b --factory-startup --python-exit-code 1 -P eafm_addon/batch.py -- IN OUT [options]`.",
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("input", metavar="IN", help="OBJ, PLY, STL or .blend file, or a folder of such files")
    p.add_argument(
        "output",
        metavar="OUT",
        help="output file (.obj, .ply, .stl or .blend; the format follows the extension) or, "
        "for a folder IN, a folder (created if missing; each file keeps its name and format)",
    )
    io = p.add_argument_group("files")
    io.add_argument(
        "--object",
        metavar="NAME",
        action="append",
        default=[],
        help="fill only this mesh object (repeatable); default: every mesh object in the file",
    )
    io.add_argument("--report", metavar="PATH", help="write a JSON report (per file, per hole, totals)")
    io.add_argument("--overwrite", action="store_true", help="replace an existing OUT, even if it is IN")
    io.add_argument("--skip-existing", action="store_true",
                    help="leave a file whose OUT exists alone (a run resumed after a stop): reported as skipped, "
                         "not as an error")
    io.add_argument(
        "--jobs",
        metavar="N",
        type=_positive_int,
        default=1,
        help="folder IN: process N files at a time, in N worker processes that take the next file when "
        "they are free and whose numpy runs on one thread unless OPENBLAS_NUM_THREADS, OMP_NUM_THREADS or "
        "MKL_NUM_THREADS is set (default 1)",
    )
    io.add_argument("--quiet", action="store_true", help="no per-hole progress lines on stderr")
    # (a --jobs worker: files to fill come as JSON [IN, OUT] lines on stdin, entries go to stdout)
    io.add_argument("--serve", action="store_true", help=argparse.SUPPRESS)

    g = p.add_argument_group("patch")
    g.add_argument(
        "--target-edge-length",
        metavar="L",
        type=float,
        default=d.target_edge_length,
        help="edge length of the patch in mesh units; 0 = the mean rim edge length of each hole "
        "(default %(default)s)",
    )
    g.add_argument(
        "--edge-length-scale",
        metavar="F",
        type=float,
        default=d.edge_length_scale,
        help="factor on the target edge length, below 1 gives a denser patch (default %(default)s)",
    )
    g.add_argument(
        "--sizing",
        choices=("rim", "uniform"),
        default=d.sizing,
        help="with the length from the rim: rim follows the rim's local edge lengths (a patch graded "
        "like the mesh around it), uniform takes the rim's mean over the whole hole (default %(default)s)",
    )
    g.add_argument(
        "--fairing",
        choices=sorted(core.options.FAIRING_MODES, key=("biharmonic", "triharmonic", "harmonic", "none").index),
        default=d.fairing,
        help="shape of the patch: biharmonic (tangent-continuous), triharmonic (curvature-continuous: "
        "large holes on smooth surfaces), harmonic (flattens) or none (default %(default)s)",
    )
    g.add_argument(
        "--fairing-weights",
        choices=("cotangent", "uniform"),
        default=d.fairing_weights,
        help="Laplacian weights of the fairing (default %(default)s)",
    )
    g.add_argument(
        "--relax-iterations",
        metavar="N",
        type=int,
        default=d.relax_iterations,
        help="rounds of tangential relaxation after fairing, evening out the triangles, in blocks "
        "of ten with the edges flipped after each; 0 = off (default %(default)s)",
    )
    g.add_argument(
        "--flip-edges",
        action=argparse.BooleanOptionalAction,
        default=d.flip_edges,
        help="after fairing, flip patch edges where that gives better-shaped triangles in 3D "
        "(default: on)",
    )
    g.add_argument(
        "--weld-pinches",
        action=argparse.BooleanOptionalAction,
        default=d.weld_pinches,
        help="where a hole's rim passes twice through one point over two vertices at the same "
        "position, fill it as two holes and merge the two vertices, so the patch is watertight "
        "(default: on)",
    )
    g.add_argument(
        "--chord-split",
        action=argparse.BooleanOptionalAction,
        default=d.chord_split,
        help="split a hole whose rim flattens in no frame, or that the front or every patch shape "
        "cannot close, along a short chord into two holes (default: on)",
    )
    g.add_argument(
        "--overhung-planes",
        action=argparse.BooleanOptionalAction,
        default=d.overhung_planes,
        help="where nothing else flattens a rim of up to 48 edges, try the planes that see some of "
        "the faces round it from behind, with a stricter fold test (default: on)",
    )
    g.add_argument(
        "--circle-frame",
        action=argparse.BooleanOptionalAction,
        default=d.circle_frame,
        help="as a last resort for a hole nothing else fills, lay its rim out on a circle and fill "
        "that, the patch lifted by fairing and checked like any other (default: on)",
    )
    g.add_argument(
        "--join-islands",
        action=argparse.BooleanOptionalAction,
        default=d.join_islands,
        help="fill a hole with separate pieces of surface inside (islands a scan left) as the "
        "region between its rim and the islands' borders, joining the islands (default: on)",
    )
    g.add_argument(
        "--snap-min-angle",
        metavar="DEG",
        type=float,
        default=d.snap_min_angle_deg,
        help="a correction may connect to an existing front point only if every new triangle keeps "
        "its angles above DEG degrees (default %(default)s)",
    )
    g.add_argument(
        "--ear-split-min-angle",
        metavar="DEG",
        type=float,
        default=d.ear_split_min_angle_deg,
        help="a sharp rim corner whose closing triangle would have an angle below DEG degrees gets a "
        "point on its bisector instead, when that makes two better triangles; 0 = off (default %(default)s)",
    )
    g.add_argument(
        "--interior",
        choices=("lattice", "front"),
        default=d.interior,
        help="lattice: a large hole's interior is a regular lattice and the advancing front fills "
        "the band around it (fast); front: the front fills the whole hole, as in the thesis "
        "(default %(default)s)",
    )
    g.add_argument(
        "--lattice-margin",
        metavar="F",
        type=float,
        default=d.lattice_margin,
        help="distance of the lattice from the rim, in target edge lengths, >= 0.6 (default %(default)s)",
    )
    g.add_argument(
        "--lattice-min-triangles",
        metavar="N",
        type=int,
        default=d.lattice_min_triangles,
        help="holes whose lattice would have fewer triangles get none (default %(default)s)",
    )
    g.add_argument(
        "--lattice-smoothing",
        metavar="N",
        type=int,
        default=d.lattice_smoothing,
        help="rounds of smoothing of the band around a lattice, in the hole's plane (default %(default)s)",
    )
    g.add_argument(
        "--max-hole-edges",
        metavar="N",
        type=int,
        default=d.max_hole_edges,
        help="skip holes with more rim edges than N; 0 = no limit (default %(default)s)",
    )
    g.add_argument(
        "--max-patch-triangles",
        metavar="N",
        type=int,
        default=d.max_patch_triangles,
        help="fail a hole whose patch would have more than N triangles (estimated first); 0 = no "
        "limit (default %(default)s)",
    )
    g.add_argument(
        "--check-intersections",
        action=argparse.BooleanOptionalAction,
        default=d.check_intersections,
        help="test each patch in 3D against the faces around it; a patch that would cut through "
        "them falls back to a simpler shape or the hole fails (default: on)",
    )
    g.add_argument(
        "--fill-outer-border",
        action=argparse.BooleanOptionalAction,
        default=d.fill_outer_border,
        help="also fill loops that are the outer border of an open sheet (default: leave them open)",
    )

    c = p.add_argument_group("corrections (the three EAFM corrections; all on by default)")
    c.add_argument(
        "--threshold-circle",
        action=argparse.BooleanOptionalAction,
        default=d.threshold_circle.enabled,
        help="correction 1: snap a new point to the front when its threshold circle cuts it",
    )
    c.add_argument(
        "--threshold-radius-factor",
        metavar="F",
        type=float,
        default=d.threshold_circle.radius_factor,
        help="radius of the threshold circle in units of the edge length (default %(default)s)",
    )
    c.add_argument(
        "--threshold-only-if-better",
        action=argparse.BooleanOptionalAction,
        default=d.threshold_circle.only_if_better,
        help="snap only where the segment's endpoint gives better triangles than the new point and "
        "the sliver it would leave",
    )
    c.add_argument(
        "--overlap-check",
        action=argparse.BooleanOptionalAction,
        default=d.overlap_check.enabled,
        help="correction 2: connect to an active point inside the new triangle's circle instead of "
        "overlapping",
    )
    c.add_argument(
        "--boundary-guard",
        action=argparse.BooleanOptionalAction,
        default=d.boundary_guard.enabled,
        help="correction 3: keep new points away from the front (no skinny triangles)",
    )
    c.add_argument(
        "--boundary-distance-factor",
        metavar="F",
        type=float,
        default=d.boundary_guard.distance_factor,
        help="a new point nearer than F edge lengths to the front is too close (default %(default)s)",
    )
    c.add_argument(
        "--boundary-enlarge-factor",
        metavar="F",
        type=float,
        default=d.boundary_guard.enlarge_factor,
        help="search for an active point within the threshold radius times F (default %(default)s)",
    )
    c.add_argument(
        "--boundary-max-bisections",
        metavar="N",
        type=int,
        default=d.boundary_guard.max_bisections,
        help="at most N halvings of the step towards the front (default %(default)s)",
    )
    return p


def _positive_int(text: str) -> int:
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, got {value}")
    return value


def fill_options(args: argparse.Namespace) -> core.FillOptions:
    """The engine options the parsed arguments ask for (ValueError if the engine rejects them)."""
    from .. import core

    return core.FillOptions(
        target_edge_length=args.target_edge_length,
        edge_length_scale=args.edge_length_scale,
        sizing=args.sizing,
        fairing=args.fairing,
        fairing_weights=args.fairing_weights,
        relax_iterations=args.relax_iterations,
        flip_edges=args.flip_edges,
        weld_pinches=args.weld_pinches,
        chord_split=args.chord_split,
        overhung_planes=args.overhung_planes,
        circle_frame=args.circle_frame,
        join_islands=args.join_islands,
        snap_min_angle_deg=args.snap_min_angle,
        ear_split_min_angle_deg=args.ear_split_min_angle,
        max_hole_edges=args.max_hole_edges,
        max_patch_triangles=args.max_patch_triangles,
        fill_outer_border=args.fill_outer_border,
        check_intersections=args.check_intersections,
        interior=args.interior,
        lattice_margin=args.lattice_margin,
        lattice_min_triangles=args.lattice_min_triangles,
        lattice_smoothing=args.lattice_smoothing,
        threshold_circle=core.ThresholdCircle(
            enabled=args.threshold_circle,
            radius_factor=args.threshold_radius_factor,
            only_if_better=args.threshold_only_if_better,
        ),
        overlap_check=core.OverlapCheck(enabled=args.overlap_check),
        boundary_guard=core.BoundaryGuard(
            enabled=args.boundary_guard,
            distance_factor=args.boundary_distance_factor,
            enlarge_factor=args.boundary_enlarge_factor,
            max_bisections=args.boundary_max_bisections,
        ),
    )


def option_argv(args: argparse.Namespace) -> list[str]:
    """The fill and file options of ``args`` as command-line flags (for worker processes)."""
    flags = [
        "--target-edge-length", repr(args.target_edge_length),
        "--edge-length-scale", repr(args.edge_length_scale),
        "--sizing", args.sizing,
        "--fairing", args.fairing,
        "--fairing-weights", args.fairing_weights,
        "--relax-iterations", str(args.relax_iterations),
        "--flip-edges" if args.flip_edges else "--no-flip-edges",
        "--weld-pinches" if args.weld_pinches else "--no-weld-pinches",
        "--chord-split" if args.chord_split else "--no-chord-split",
        "--overhung-planes" if args.overhung_planes else "--no-overhung-planes",
        "--circle-frame" if args.circle_frame else "--no-circle-frame",
        "--join-islands" if args.join_islands else "--no-join-islands",
        "--snap-min-angle", repr(args.snap_min_angle),
        "--ear-split-min-angle", repr(args.ear_split_min_angle),
        "--max-hole-edges", str(args.max_hole_edges),
        "--max-patch-triangles", str(args.max_patch_triangles),
        "--fill-outer-border" if args.fill_outer_border else "--no-fill-outer-border",
        "--check-intersections" if args.check_intersections else "--no-check-intersections",
        "--interior", args.interior,
        "--lattice-margin", repr(args.lattice_margin),
        "--lattice-min-triangles", str(args.lattice_min_triangles),
        "--lattice-smoothing", str(args.lattice_smoothing),
        "--threshold-circle" if args.threshold_circle else "--no-threshold-circle",
        "--threshold-radius-factor", repr(args.threshold_radius_factor),
        "--threshold-only-if-better" if args.threshold_only_if_better else "--no-threshold-only-if-better",
        "--overlap-check" if args.overlap_check else "--no-overlap-check",
        "--boundary-guard" if args.boundary_guard else "--no-boundary-guard",
        "--boundary-distance-factor", repr(args.boundary_distance_factor),
        "--boundary-enlarge-factor", repr(args.boundary_enlarge_factor),
        "--boundary-max-bisections", str(args.boundary_max_bisections),
    ]  # fmt: skip
    for name in args.object:
        flags += ["--object", name]
    if args.overwrite:
        flags.append("--overwrite")
    if args.skip_existing:
        flags.append("--skip-existing")
    if args.quiet:
        flags.append("--quiet")
    return flags


# --------------------------------------------------------------------------------------------
# Planning: which file goes where


@dataclass(frozen=True)
class Job:
    input: Path
    output: Path


def _extension(path: Path) -> str:
    return path.suffix.lower()


def _same_file(a: Path, b: Path) -> bool:
    if a.exists() and b.exists():
        return os.path.samefile(a, b)
    return a.resolve() == b.resolve()


def plan(input_arg: str, output_arg: str) -> tuple[list[Job], bool]:
    """The jobs of one run and whether IN is a folder. Raises BatchError for unusable IN/OUT."""
    src, dst = Path(input_arg), Path(output_arg)
    if not src.exists():
        raise BatchError(f"{src}: no such file or folder", kind="missing")
    if src.is_dir():
        if dst.exists() and not dst.is_dir():
            raise BatchError(f"{dst}: IN is a folder, so OUT must be a folder, but it is a file", kind="unwritable")
        files = sorted(p for p in src.iterdir() if p.is_file() and _extension(p) in FORMATS)
        if not files:
            raise BatchError(f"{src}: no {', '.join(FORMATS)} files in this folder", kind="missing")
        return [Job(p, dst / p.name) for p in files], True
    if dst.is_dir():
        dst = dst / src.name
    return [Job(src, dst)], False


def check_job(job: Job, overwrite: bool) -> None:
    """Refuse a job before any work: unsupported formats, OUT == IN, existing or unwritable OUT."""
    src, dst = job.input, job.output
    if not src.is_file():
        raise BatchError(f"{src}: not a file")
    if _extension(src) not in FORMATS:
        raise BatchError(
            f"{src}: unsupported input format {src.suffix or '(none)'!r}; use {', '.join(FORMATS)}"
        )
    if _extension(dst) not in FORMATS:
        raise BatchError(
            f"{dst}: unsupported output format {dst.suffix or '(none)'!r}; use {', '.join(FORMATS)}",
            kind="unwritable")
    if not os.access(src, os.R_OK):
        raise BatchError(f"{src}: not readable (permission denied)")
    if _same_file(src, dst) and not overwrite:
        raise BatchError(f"{dst}: OUT is the input file; pass --overwrite to replace it", kind="exists")
    if dst.is_dir():
        raise BatchError(f"{dst}: OUT is a folder", kind="unwritable")
    if dst.exists() and not overwrite:
        raise BatchError(f"{dst}: already exists; pass --overwrite to replace it", kind="exists")
    _check_writable(dst)


def _text_head(path: Path) -> str:
    """The head of a file as text (a PLY's header, up to 64 KiB; an STL's first lines), "" if
    unreadable: :func:`save` writes a PLY or STL read as ASCII as ASCII again, and a PLY read
    without normals without."""
    try:
        with path.open("rb") as fh:
            head = fh.read(65536)
    except OSError:
        return ""
    if b"end_header" in head:
        head = head[:head.index(b"end_header")]
    return head.decode("latin-1")


def _check_writable(dst: Path) -> None:
    """Create ``dst``'s folder if needed and prove a file can be created there (BatchError if not)."""
    blocking = next((p for p in [dst.parent, *dst.parent.parents] if p.exists()), None)
    if blocking is not None and not blocking.is_dir():
        raise BatchError(f"{dst}: cannot write here: {blocking} is a file, not a folder", kind="unwritable")
    try:
        dst.parent.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(prefix=f".{dst.name}.", suffix=".probe", dir=dst.parent)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise BatchError(f"{dst}: cannot write here: {exc.strerror or exc}", kind="unwritable") from exc


# --------------------------------------------------------------------------------------------
# Reading and writing meshes with Blender's own importers and exporters


def _reset_scene() -> None:
    import bpy

    bpy.ops.wm.read_factory_settings(use_empty=True)


#: The axes Blender's importers read a format's files with (forward, up): an OBJ's Y-up is
#: turned into Blender's Z-up, PLY and STL are read as they are. A file written in another
#: format is written with the input's axes, so that its coordinates stay those of the input.
FILE_AXES = {".obj": ("NEGATIVE_Z", "Y"), ".ply": ("Y", "Z"), ".stl": ("Y", "Z")}


def load(path: Path) -> list[str]:
    """Make ``path`` the current scene's content; the warnings Blender's importer gave (its lines
    with "WARNING" or "ERROR"). BatchError when Blender cannot read it, or when its importer left
    out faces that name vertices the file does not have (the holes they leave would be capped)."""
    import bpy

    ext = _extension(path)
    # Absolute, so that texture paths are absolute too and the exporters can make them relative to OUT.
    filepath = str(path.resolve())
    chatter: list[str] = []
    try:
        # (a reset or a load interrupted leaves Blender's add-ons half registered: Ctrl+C waits for its end)
        with interrupts_deferred(), importer_output(chatter):
            if ext == ".blend":
                bpy.ops.wm.open_mainfile(filepath=filepath, load_ui=False)
            else:
                _reset_scene()
                if ext == ".obj":
                    bpy.ops.wm.obj_import(filepath=filepath)
                elif ext == ".ply":
                    bpy.ops.wm.ply_import(filepath=filepath)
                else:
                    bpy.ops.wm.stl_import(filepath=filepath)
    except RuntimeError as exc:
        # Blender's message starts with "Error: " and may span lines.
        message = " ".join(str(exc).replace("Error: ", "", 1).split())
        raise BatchError(f"{path}: cannot read: {message}") from exc
    warnings = [" ".join(line.split("|", 1)[-1].split()) for line in chatter if "WARNING" in line or "ERROR" in line]
    # (a face's, not a line element's: an OBJ's "l 1 9" leaves no hole)
    invalid = [w for w in warnings if "invalid" in w.lower() and "vertex index" in w.lower()
               and ("ignoring face" in w.lower() or " in face " in w.lower())]
    if invalid:
        raise BatchError(f"{path}: cannot read: {len(invalid)} face{'s name' if len(invalid) > 1 else ' names'} a "
                         f"vertex the file does not have, which Blender leaves out ({invalid[0]}); not filled: the "
                         "holes they leave would be capped as holes", warnings=warnings)
    return warnings


#: Of the importer's warnings on one file, at most this many go into its report (and a count of the rest).
IMPORTER_WARNINGS = 5


@contextlib.contextmanager
def importer_output(lines: list[str]) -> Iterator[None]:
    """Catch what Blender's importer writes (its log on stderr, its chatter on stdout) into
    ``lines``, and pass it on to stderr as text: an importer echoes the lines it does not know,
    raw bytes of a damaged file included, which would make stderr no UTF-8."""
    with tempfile.TemporaryFile() as caught:
        try:
            with _redirected((1, 2), caught.fileno()):
                yield
        finally:
            caught.seek(0)
            text = caught.read().decode("utf-8", "backslashreplace")
            lines.extend(text.splitlines())
            if text:
                sys.stderr.write(text if text.endswith("\n") else text + "\n")
                sys.stderr.flush()


#: The largest float32: Blender reads a coordinate beyond it as infinite, and so as 0. (Counted
#: in binary files, and on the text lines found for a spelling of NaN or infinity; a text file's
#: 1e39 elsewhere is not sought: a search for such exponents cost four times the rest.)
FLOAT32_MAX = 3.4028234663852886e38

#: What float() reads as NaN or infinity, as files write it.
NON_FINITE_WORDS = (b"nan", b"NaN", b"NAN", b"Nan", b"inf", b"Inf", b"INF")

_PLY_TYPES = {"char": "i1", "int8": "i1", "uchar": "u1", "uint8": "u1", "short": "i2", "int16": "i2",
              "ushort": "u2", "uint16": "u2", "int": "i4", "int32": "i4", "uint": "u4", "uint32": "u4",
              "float": "f4", "float32": "f4", "double": "f8", "float64": "f8"}


def non_finite_vertices(path: Path) -> int:
    """How many vertices of an OBJ, PLY or STL file have a NaN or infinite coordinate (Blender's
    importers read such a coordinate as 0): 0 for a .blend, or where the file cannot be read so
    (then the importer says what is wrong)."""
    ext = _extension(path)
    if ext not in (".obj", ".ply", ".stl"):
        return 0
    try:
        with path.open("rb") as fh:
            if os.fstat(fh.fileno()).st_size == 0:
                return 0
            with mmap.mmap(fh.fileno(), 0, access=mmap.ACCESS_READ) as data:  # (no copy of a big file)
                return _non_finite_in(data, ext)
    except (OSError, ValueError):
        return 0


def _ply_header(data: Any) -> tuple[str, list[tuple[str, int, list[list[str]]]], int] | None:
    """A PLY file's format, elements (name, count, each property's words after ``property``)
    and where its data starts, from its bytes (a memory map will do); ``None`` without an
    ``end_header`` in the first 64 KiB."""
    head_end = data.find(b"end_header", 0, 65536)
    if head_end < 0:
        return None
    lines = data[:head_end].decode("latin-1").splitlines()
    fmt = next((line.split()[1] for line in lines if line.startswith("format ") and len(line.split()) > 1), "ascii")
    elements: list[tuple[str, int, list[list[str]]]] = []
    for line in lines:
        words = line.split()
        if words[:1] == ["element"] and len(words) == 3:
            if not words[2].isdigit():
                return None  # (a header this reading does not follow)
            elements.append((words[1], int(words[2]), []))
        elif words[:1] == ["property"] and elements:
            elements[-1][2].append(words[1:])
    return fmt, elements, data.find(b"\n", head_end) + 1


def truncation(path: Path) -> str:
    """Why a PLY or STL file is shorter than its own header says (cut off in a copy or a
    download: Blender's importers read what is there, and a filler would cap the missing part as
    a hole), or "". A binary STL holds 50 bytes a triangle after its count; an ASCII one ends
    with ``endsolid``; a PLY holds at least a row per element its header announces (binary: each
    face at least a count and three indices). An OBJ announces nothing: a cut one is not found."""
    ext = _extension(path)
    if ext not in (".ply", ".stl"):
        return ""
    try:
        with path.open("rb") as fh:
            size = os.fstat(fh.fileno()).st_size
            if size == 0:
                return ""
            with mmap.mmap(fh.fileno(), 0, access=mmap.ACCESS_READ) as data:
                return _truncation_of(data, ext, size)
    except (OSError, ValueError):
        return ""


def _truncation_of(data: mmap.mmap, ext: str, size: int) -> str:
    """:func:`truncation` of a file mapped to memory."""
    if ext == ".stl":
        if data[:5].lower() == b"solid" and b"facet" in data[:1024].lower():
            tail = bytes(data[max(0, size - 1024):]).lower()
            return "" if b"endsolid" in tail else "the ASCII STL does not end with 'endsolid'"
        if size < 84:
            return f"the binary STL has {size} bytes, fewer than its 84-byte header"
        count = int.from_bytes(data[80:84], "little")
        if size < 84 + 50 * count:
            return f"the binary STL announces {count:,} triangles, its {size:,} bytes hold {(size - 84) // 50:,}"
        return ""
    header = _ply_header(data)
    if header is None:
        return ""
    fmt, elements, body_start = header
    if not body_start or not elements:
        return ""
    plural = {"vertex": "vertices"}
    announced = ", ".join(f"{count:,} {plural.get(name, name + 's') if count != 1 else name}" for name, count, _ in elements)
    if fmt == "ascii":
        body = bytes(data[body_start:])
        found = body.count(b"\n") + (not body.endswith(b"\n") and bool(body.strip()))  # (rows, blank ones too)
        needed = sum(count for _, count, _ in elements)
        return "" if found >= needed else f"the PLY announces {announced}; it holds {found:,} rows"
    least = 0  # (bytes: each list at its shortest, a face's three indices)
    for name, count, props in elements:
        row = 0
        for words in props:
            if words[:1] == ["list"] and len(words) >= 4:
                shortest = 3 if name == "face" else 0
                row += np.dtype(_PLY_TYPES.get(words[1], "u1")).itemsize + shortest * np.dtype(_PLY_TYPES.get(words[2], "i4")).itemsize
            elif words:
                row += np.dtype(_PLY_TYPES.get(words[0], "f4")).itemsize
        least += row * count
    if size - body_start < least:
        return f"the PLY announces {announced}; its {size - body_start:,} bytes of data hold fewer"
    return ""


def _non_finite_in(data: mmap.mmap, ext: str) -> int:
    """:func:`non_finite_vertices` of a file mapped to memory (text is copied out only where
    something that reads as NaN or infinity is in it)."""
    import numpy as np

    def spelled(start: int = 0) -> bool:
        return any(data.find(word, start) >= 0 for word in NON_FINITE_WORDS)

    def count_text(rows: list[bytes]) -> int:
        bad = 0
        for row in rows:
            try:  # (beyond float32's range Blender reads a value as infinite, so as 0 too)
                bad += not all(abs(float(x)) <= FLOAT32_MAX for x in row.split()[:3])
            except ValueError:
                continue
        return bad

    def lines_with_a_word(key: bytes) -> list[bytes]:
        """The coordinate lines (``key`` first) that hold a spelling of NaN or infinity, found
        through the spellings (a name or a comment with one costs no parse of the rest)."""
        found: dict[int, bytes] = {}
        hits: list[int] = []
        for word in NON_FINITE_WORDS:
            at = data.find(word)
            while at >= 0:
                hits.append(at)
                at = data.find(word, at + len(word))
        for at in hits:
            start = data.rfind(b"\n", 0, at) + 1
            end = data.find(b"\n", at)
            line = data[start:end if end >= 0 else len(data)].strip()
            if line.startswith(key):
                found[start] = line[len(key):]
        return list(found.values())

    if ext == ".obj" or (ext == ".stl" and data[:5].lower() == b"solid" and b"facet" in data[:1024].lower()):
        key = b"v " if ext == ".obj" else b"vertex "
        return count_text(lines_with_a_word(key))
    if ext == ".stl":
        if len(data) < 84:
            return 0
        count = int(np.frombuffer(data, dtype="<u4", count=1, offset=80)[0])
        if len(data) < 84 + 50 * count:
            return 0
        rows = np.frombuffer(data, dtype=np.dtype([("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")]),
                             count=count, offset=84)
        corners = rows["v"].reshape(-1, 3)
        return int(np.count_nonzero(~np.isfinite(corners).all(axis=1)))  # (corners: STL shares none)
    header = _ply_header(data) if ext == ".ply" else None
    if header is None:
        return 0
    fmt, raw, body_start = header
    # name, count, (property, type or "list")
    elements = [(name, count, [(words[-1], "list" if words[0] == "list" else _PLY_TYPES.get(words[0], "?"))
                               for words in props if len(words) >= 2]) for name, count, props in raw]
    names = [e for e, _, _ in elements]
    if "vertex" not in names:
        return 0
    at = names.index("vertex")
    _, count, props = elements[at]
    before = elements[:at]
    if any(t in ("list", "?") for _, _, ps in elements[:at + 1] for _, t in ps) or not {"x", "y", "z"} <= {n for n, _ in props}:
        return 0  # (a layout this check does not follow)
    if fmt == "ascii":
        if not spelled(body_start):
            return 0
        skip = sum(c for _, c, _ in before)
        cols = [[n for n, _ in props].index(c) for c in "xyz"]
        cells = [row.split() for row in bytes(data[body_start:]).splitlines()[skip:skip + count]]
        return count_text([b" ".join(row[i] for i in cols) for row in cells if len(row) > max(cols)])  # (numbers only)
    order = "<" if fmt == "binary_little_endian" else ">"
    offset = sum(c * sum(np.dtype(t).itemsize for _, t in ps) for _, c, ps in before)
    dtype = np.dtype([(n, order + t) for n, t in props])
    if not body_start or len(data) < body_start + offset + dtype.itemsize * count:
        return 0
    rows = np.frombuffer(data, dtype=dtype, count=count, offset=body_start + offset)
    xyz = np.stack([rows[c].astype(np.float64) for c in "xyz"], axis=1)
    return int(np.count_nonzero(~(np.abs(xyz) <= FLOAT32_MAX).all(axis=1)))


def mesh_objects(path: Path, names: Sequence[str]) -> list[Any]:
    """The mesh objects of the loaded file to fill (all, or the ones named)."""
    import bpy

    # (those in the view layer, as the README says: an object in a collection excluded from it
    # could not be written to an OBJ, PLY or STL)
    layer: Any = bpy.context.view_layer
    meshes = [o for o in layer.objects if o.type == "MESH"]
    if names:
        by_name = {o.name: o for o in meshes}
        missing = [n for n in names if n not in by_name]
        if missing:
            have = ", ".join(sorted(by_name)) or "none"
            raise BatchError(f"{path}: no mesh object named {', '.join(missing)} (mesh objects: {have})", kind="no_mesh")
        meshes = [by_name[n] for n in names]
    meshes = [o for o in meshes if len(getattr(o.data, "polygons", ())) > 0]
    if not meshes:
        raise BatchError(f"{path}: no mesh with faces " + ("among the objects named" if names else "in this file"), kind="no_mesh")
    return meshes


def save(objects: Sequence[Any], dst: Path, src: Path | None = None) -> None:
    """Write ``objects`` (or, for .blend, the whole file) to ``dst`` via a temporary file and
    rename; hidden and unselectable objects too. With ``src`` an OBJ, PLY or STL file, the
    coordinates written are those it was read with (:data:`FILE_AXES`), and a PLY or STL to the
    same format keeps its encoding (ASCII or binary) and a PLY its normals or their absence
    (:func:`_text_head`)."""
    import bpy

    ext = _extension(dst)
    forward, up = FILE_AXES.get(_extension(src) if src is not None else "", FILE_AXES.get(ext, ("Y", "Z")))
    axes: dict[str, Any] = {"forward_axis": forward, "up_axis": up}
    fd, tmp_name = tempfile.mkstemp(prefix=f".{dst.stem}.", suffix=f".tmp{ext}", dir=dst.parent)
    os.close(fd)
    tmp = Path(tmp_name)
    tmp_mtl = tmp.with_suffix(".mtl")
    try:
        if ext != ".blend":
            bpy.ops.object.select_all(action="DESELECT")
            # (a collection disabled in viewports or hidden in the view layer hides its objects too)
            for coll in bpy.data.collections:
                coll.hide_viewport = coll.hide_select = False
            view_layer = bpy.context.view_layer
            stack = [view_layer.layer_collection] if view_layer is not None else []
            while stack:
                layer_coll = stack.pop()
                layer_coll.hide_viewport = False
                stack.extend(layer_coll.children)
            for obj in objects:
                # (the exporters leave out what is hidden or cannot be selected; the scene is
                # the file's copy, read again for the next file)
                obj.hide_viewport = obj.hide_select = False
                obj.hide_set(False)
                obj.select_set(True)
        if ext == ".obj":
            # RELATIVE: texture paths relative to OUT's folder (the temporary file lives there too).
            bpy.ops.wm.obj_export(
                filepath=str(tmp),
                export_selected_objects=True,
                export_uv=True,
                export_normals=True,
                **axes,
                # A material file only when there are materials to put in it.
                export_materials=_has_materials(objects),
                path_mode="RELATIVE",
            )
        elif ext == ".ply":
            header = _text_head(src) if src is not None and _extension(src) == ".ply" else ""
            bpy.ops.wm.ply_export(
                filepath=str(tmp), export_selected_objects=True, export_uv=True,
                export_normals=not header or "property float nx" in header or "property double nx" in header,
                ascii_format="format ascii" in header, **axes
            )
        elif ext == ".stl":
            head = _text_head(src)[:1024].lower() if src is not None and _extension(src) == ".stl" else ""
            bpy.ops.wm.stl_export(filepath=str(tmp), export_selected_objects=True,
                                  ascii_format=head.startswith("solid") and "facet" in head, **axes)
        else:
            bpy.ops.wm.save_as_mainfile(filepath=str(tmp), copy=True, check_existing=False)
        if tmp.stat().st_size == 0:
            raise BatchError(f"{dst}: Blender wrote nothing", EXIT_ERROR, kind="unwritable")
        if ext == ".obj" and tmp_mtl.exists():
            final_mtl = dst.with_suffix(".mtl")
            _rename_mtllib(tmp, tmp_mtl.name, final_mtl.name)
            _publish(tmp_mtl, final_mtl)
        _publish(tmp, dst)
    except RuntimeError as exc:
        message = " ".join(str(exc).replace("Error: ", "", 1).split())
        raise BatchError(f"{dst}: cannot write: {message}", kind="unwritable") from exc
    except OSError as exc:
        raise BatchError(f"{dst}: cannot write: {exc.strerror or exc}", kind="unwritable") from exc
    finally:
        for leftover in (tmp, tmp_mtl, tmp.with_name(tmp.name + "1")):  # .blend1 backups too
            with contextlib.suppress(FileNotFoundError):
                leftover.unlink()


def _has_materials(objects: Sequence[Any]) -> bool:
    """Whether an OBJ of ``objects`` gets a material file."""
    return any(slot.material for obj in objects for slot in obj.material_slots)


def _publish(tmp: Path, dst: Path) -> None:
    """Rename a finished temporary file to its final name, with the usual permissions (not mkstemp's 0600)."""
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)
    os.replace(tmp, dst)


def _rename_mtllib(obj_path: Path, old: str, new: str) -> None:
    """Point the OBJ's ``mtllib`` line at the material file's final name."""
    data = obj_path.read_bytes()
    old_line, new_line = f"mtllib {old}".encode(), f"mtllib {new}".encode()
    head, sep, tail = data.partition(old_line)
    if sep:
        obj_path.write_bytes(head + new_line + tail)


# --------------------------------------------------------------------------------------------
# Reports


def skipped_outer_border(hole: dict[str, Any]) -> bool:
    """A loop left open because it is an outer border and --fill-outer-border is off."""
    return hole["status"] == "skipped" and "outer border" in hole["reason"].lower()


#: In the reason of an outer border that runs back along other boundary edges (an unmerged seam:
#: core.api.NOTE_BORDER_SEAM): left open by policy, but the file is not done.
SEAM_WORDS = "lie on other boundary edges"


def skipped_by_policy(hole: dict[str, Any]) -> bool:
    """A loop left open because it is no hole: an outer border, or the border of a single loose
    face (filling it would lay a second face on the same corners)."""
    if SEAM_WORDS in hole["reason"]:
        return False
    return skipped_outer_border(hole) or (hole["status"] == "skipped"
                                          and "border of a single face" in hole["reason"].lower())


def hole_is_fine(hole: dict[str, Any]) -> bool:
    """Filled whole (a mirror seam's loop filled with part of it left open is not), or left
    open by policy."""
    from .. import core

    if hole["status"] == "filled":
        return not core.report.partly_open(hole["status"], hole["reason"])
    return skipped_by_policy(hole)


def totals(holes: Sequence[dict[str, Any]], seconds: float, merged_vertices: int = 0,
           turned_faces: int = 0, unwelded: int = 0) -> dict[str, Any]:
    """Totals over hole entries, with the field names of ``core.FillResult.totals()``, how many
    pinched vertices were merged into their twins (``--weld-pinches``), how many faces are
    wound against the rest of their mesh (left so: ``core.FillResult.turned``) and how many
    objects look unwelded (:func:`looks_unwelded`)."""
    filled = [h for h in holes if h["status"] == "filled"]
    n_tri = sum(h["triangles"] for h in filled)
    angles = [h["min_angle_deg"] for h in filled if h["min_angle_deg"] is not None]
    maxima = [h["max_skewness"] for h in filled if h["max_skewness"] is not None]
    return {
        "holes": len(holes),
        "filled": len(filled),
        "skipped": sum(1 for h in holes if h["status"] == "skipped"),
        "skipped_outer_border": sum(1 for h in holes if skipped_outer_border(h)),
        "skipped_loose_face": sum(1 for h in holes if skipped_by_policy(h) and not skipped_outer_border(h)),
        "failed": sum(1 for h in holes if h["status"] == "failed"),
        "partly_open": sum(1 for h in holes if h["status"] == "filled" and not hole_is_fine(h)),
        "new_vertices": sum(h["new_vertices"] for h in filled),
        "triangles": n_tri,
        "min_angle_deg": min(angles, default=None),
        "mean_skewness": sum(h["triangles"] * (h["mean_skewness"] or 0.0) for h in filled) / n_tri
        if n_tri
        else None,
        "max_skewness": max(maxima, default=None),
        "skewed_share": sum(h["triangles"] * (h["skewed_share"] or 0.0) for h in filled) / n_tri
        if n_tri
        else None,
        "merged_vertices": merged_vertices,
        "turned_faces": turned_faces,
        "unwelded": unwelded,
        "seconds": seconds,
    }


def file_entry(job: Job) -> dict[str, Any]:
    return {
        "input": str(job.input),
        "output": None,
        "status": FILE_ERROR,
        "error": None,
        "error_kind": None,
        "exit_status": EXIT_ERROR,
        "warnings": [],
        "objects": [],
        "non_finite_vertices": 0,
        "totals": totals([], 0.0),
        "seconds": 0.0,
    }


def run_report(options: core.FillOptions, files: list[dict[str, Any]], seconds: float) -> dict[str, Any]:
    import bpy

    holes = [h for f in files for o in f["objects"] for h in o["holes"]]
    grand = totals(holes, sum(f["totals"]["seconds"] for f in files),
                   sum(f["totals"]["merged_vertices"] for f in files), sum(f["totals"]["turned_faces"] for f in files),
                   sum(f["totals"]["unwelded"] for f in files))
    grand.update(
        files=len(files),
        files_filled=sum(1 for f in files if f["status"] == FILE_FILLED),
        files_incomplete=sum(1 for f in files if f["status"] == FILE_INCOMPLETE),
        files_error=sum(1 for f in files if f["status"] == FILE_ERROR),
        files_skipped=sum(1 for f in files if f["status"] == FILE_SKIPPED),
        non_finite_vertices=sum(f.get("non_finite_vertices", 0) for f in files),
        wall_seconds=seconds,
    )
    return {
        "format": REPORT_FORMAT,
        "version": REPORT_VERSION,
        "blender": bpy.app.version_string,
        "options": options.as_dict(),
        "exit_status": exit_status(files),
        "files": files,
        "totals": grand,
    }


def exit_status(files: Sequence[dict[str, Any]]) -> int:
    statuses = {f["exit_status"] for f in files}
    for status in (EXIT_BAD_INPUT, EXIT_ERROR, EXIT_INCOMPLETE):
        if status in statuses:
            return status
    return EXIT_OK


def write_json(path: Path, data: dict[str, Any]) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            json.dump(data, fh, indent=1)
            fh.write("\n")
        _publish(Path(tmp), path)
    finally:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)


def summary_line(report: dict[str, Any]) -> str:
    t = report["totals"]
    files = f"{t['files']} file" + ("s" if t["files"] != 1 else "")
    text = (
        f"EAFM batch: {files}, {t['holes']} hole{'s' if t['holes'] != 1 else ''}: {t['filled']} filled, "
        f"{t['skipped']} skipped"
        f" ({t['skipped_outer_border']} outer border"
        + (f", {t['skipped_loose_face']} loose face{'s' if t['skipped_loose_face'] != 1 else ''}"
           if t["skipped_loose_face"] else "")
        + f"), {t['failed']} failed; +{t['triangles']} triangles"
    )
    if t["triangles"]:
        text += f", min angle {t['min_angle_deg']:.1f} deg, mean skewness {t['mean_skewness']:.3f}"
    if t["partly_open"]:
        text += f"; {t['partly_open']} filled with part of the loop left open"
    if t["turned_faces"]:
        text += f"; {t['turned_faces']} faces wound against the rest of their mesh, left so"
    if t["unwelded"]:
        text += f"; {t['unwelded']} mesh{'es' if t['unwelded'] != 1 else ''} unwelded (holes not found)"
    if t.get("non_finite_vertices"):
        text += f"; {t['non_finite_vertices']} NaN or infinite vertices read as 0"
    if t["files_error"]:
        text += f"; {t['files_error']} file error" + ("s" if t["files_error"] != 1 else "")
    if t.get("files_skipped"):
        text += f"; {t['files_skipped']} file{'s' if t['files_skipped'] != 1 else ''} skipped (OUT exists)"
    return text + f"; {t['wall_seconds']:.1f} s; exit {report['exit_status']}"


def progress(message: str) -> None:
    print(message, file=sys.stderr, flush=True)


#: An OBJ written with an edge shorter than this (in world space) gets a warning: the exporter's
#: six decimals move its ends by up to 5e-7, half a percent of it or more.
OBJ_EDGE_WARNING = 1e-4


def shortest_edge(objects: Sequence[Any]) -> float:
    """The shortest edge of the mesh objects among ``objects``, in world space, of those not of
    length 0 (which rounding cannot spoil; inf if none)."""
    shortest = math.inf
    for obj in objects:
        me = getattr(obj, "data", None)
        if obj.type != "MESH" or me is None or not len(me.edges):
            continue
        co = np.empty(3 * len(me.vertices))
        me.vertices.foreach_get("co", co)
        ends = np.empty(2 * len(me.edges), dtype=np.int64)
        me.edges.foreach_get("vertices", ends)
        m = np.array(obj.matrix_world)
        world = co.reshape(-1, 3) @ m[:3, :3].T + m[:3, 3]
        pairs = ends.reshape(-1, 2)
        lengths = np.linalg.norm(world[pairs[:, 0]] - world[pairs[:, 1]], axis=1)
        if (lengths > 0.0).any():
            shortest = min(shortest, float(lengths[lengths > 0.0].min()))
    return shortest


# --------------------------------------------------------------------------------------------
# Processing


def process_file(job: Job, args: argparse.Namespace, options: core.FillOptions) -> dict[str, Any]:
    """Fill one file. Never raises for a bad file: the entry says what went wrong."""
    import bpy  # (before the bridge: bmesh can only be imported once bpy is)

    from . import bridge

    entry = file_entry(job)
    start = time.perf_counter()
    if args.skip_existing and job.output.exists() and not job.output.is_dir() and not _same_file(job.input, job.output):
        entry.update(status=FILE_SKIPPED, exit_status=EXIT_OK, output=str(job.output))
        return entry
    try:
        check_job(job, args.overwrite)
        if cut := truncation(job.input):  # (before the importer: it may read what is there, or fail saying less)
            raise BatchError(f"{job.input}: cannot read: the file is cut short ({cut}); not filled: its missing "
                             "part would be capped as a hole")
        _importer_warnings(entry, job.input, load(job.input))
        objects = mesh_objects(job.input, args.object)
        layer = bpy.context.view_layer
        written = [o for o in layer.objects if o.type == "MESH"] if layer is not None else list(objects)
        mtl = job.output.with_suffix(".mtl")  # (an OBJ's material file, written beside it if it has materials)
        if _extension(job.output) == ".obj" and _has_materials(written) and mtl.exists() and not args.overwrite:
            raise BatchError(f"{mtl}: already exists (OUT's material file); pass --overwrite to replace it", kind="exists")
        if bad := non_finite_vertices(job.input):  # (a warning even with --quiet: the file is damaged)
            entry["non_finite_vertices"] = bad
            warn(entry["warnings"], f"{job.input}: {bad} vert{'ices' if bad > 1 else 'ex'} (triangle corners, in "
                 "an STL) with a NaN or infinite coordinate, which Blender reads as 0: the patch of a hole "
                 "at one follows the vertex moved so")
        for obj in objects:
            entry["objects"].append(fill_one(job, obj, bridge.run_fill, options, args.quiet, entry["warnings"]))
        holes = [h for o in entry["objects"] for h in o["holes"]]
        # every mesh read goes out, not only those filled (--object picks what to fill); of a
        # .blend, those in the view layer (others cannot be selected for the exporter)
        save(written, job.output, job.input)
        if _extension(job.output) == ".obj" and (short := shortest_edge(written)) < OBJ_EDGE_WARNING:
            warn(entry["warnings"], f"{job.output}: OBJ keeps six decimals, and this model has edges "
                 f"of {short:.1e}: their ends move by up to 5e-7 (write .ply or .blend to keep them)")
        entry["output"] = str(job.output)
        complete = (all(hole_is_fine(h) for h in holes) and not any(o["totals"]["unwelded"] for o in entry["objects"])
                    and not entry["non_finite_vertices"])
        entry["status"] = FILE_FILLED if complete else FILE_INCOMPLETE
        entry["exit_status"] = EXIT_OK if complete else EXIT_INCOMPLETE
    except BatchError as exc:
        entry.update(error=str(exc), error_kind=exc.kind, exit_status=exc.status)
        _importer_warnings(entry, job.input, exc.warnings)
    except bridge.FillError as exc:  # an object the bridge cannot fill (the user can fix it)
        entry.update(error=f"{job.input}: {exc}", error_kind="bad_mesh", exit_status=EXIT_BAD_INPUT)
    except Exception as exc:  # a bug; keep going with the other files, but say so
        entry.update(error=f"{job.input}: unexpected error: {type(exc).__name__}: {exc}", error_kind="internal",
                     exit_status=EXIT_ERROR)
    entry["seconds"] = time.perf_counter() - start
    entry["totals"] = totals(
        [h for o in entry["objects"] for h in o["holes"]],
        sum(o["totals"]["seconds"] for o in entry["objects"]),
        sum(o["totals"]["merged_vertices"] for o in entry["objects"]),
        sum(o["totals"]["turned_faces"] for o in entry["objects"]),
        sum(o["totals"]["unwelded"] for o in entry["objects"]),
    )
    return entry


def _importer_warnings(entry: dict[str, Any], path: Path, importer: list[str]) -> None:
    """The first ``IMPORTER_WARNINGS`` of the importer's warnings on a file, into its
    ``warnings`` (and a count of the rest)."""
    for text in importer[:IMPORTER_WARNINGS]:
        entry["warnings"].append(f"{path}: Blender's importer: {text}")
    if len(importer) > IMPORTER_WARNINGS:
        entry["warnings"].append(f"{path}: Blender's importer: and {len(importer) - IMPORTER_WARNINGS} more warnings")


def warn(warnings: list[str], text: str) -> None:
    """A warning on stderr (even with --quiet) that the file's report lists too."""
    warnings.append(text)
    progress(f"batch.py: warning: {text}")


def fill_one(
    job: Job, obj: Any, run_fill: Callable[..., Any], options: core.FillOptions, quiet: bool,
    warnings: list[str] | None = None,
) -> dict[str, Any]:
    """Fill one object through the bridge; per-hole progress on stderr as the engine goes, the
    warnings on stderr and in ``warnings``."""
    warnings = [] if warnings is None else warnings
    label = f"{job.input.name} [{obj.name}]"
    start = time.perf_counter()

    def on_progress(done: int, total: int) -> None:
        progress(f"  {label}: hole {done}/{total} done ({time.perf_counter() - start:.1f} s)")

    loose, faces, twinned = looks_unwelded(obj.data)
    run = run_fill(obj, options, progress=None if quiet else on_progress)
    result = run.result
    seconds = time.perf_counter() - start
    holes = [h.as_dict() for h in result.holes]
    lone = {k for k, h in enumerate(holes) if h["status"] != "filled" and skipped_by_policy(h) and not skipped_outer_border(h)}
    for k, h in enumerate(holes):
        if not quiet and h["status"] != "filled" and (k not in lone or len(lone) <= LONE_FACE_LINES):
            progress(
                f"  {label}: hole {h['index']} ({h['boundary_edges']} edges) {h['status']}: {h['reason']}"
            )
    if not quiet and len(lone) > LONE_FACE_LINES:
        progress(f"  {label}: {len(lone)} loops skipped: each the border of a single loose face")
    unwelded = 2 * loose >= faces and loose >= 2 and twinned
    if unwelded:  # (a warning even with --quiet: the file is not what it should be)
        warn(warnings, f"{label}: {loose} of its {faces} faces share no edge with another face: the "
             "mesh looks unwelded (a triangle soup), so its holes cannot be found; merge its vertices by "
             "distance first (Mesh > Clean Up > Merge by Distance in Blender)")
    if not quiet:
        progress(f"  {label}: {result.summary()}")
    if run.turned_faces:  # (a warning even with --quiet: the mesh has faces to fix)
        patches = "; each patch is wound as most faces at its rim" if result.filled else ""
        warn(warnings, f"{label}: {run.turned_faces} face{'s are' if run.turned_faces > 1 else ' is'} "
             f"wound against the rest of the mesh, left so{patches}")
    return {"name": obj.name, "holes": holes,
            "totals": totals(holes, seconds, len(result.welds), run.turned_faces, int(unwelded))}


#: Of an object with more loose faces than this, the loops round them are listed in one line.
LONE_FACE_LINES = 5


def looks_unwelded(mesh: Any) -> tuple[int, int, bool]:
    """Of a Blender mesh: how many faces share no edge with another face, how many faces it has,
    and whether most vertices of those faces lie where another vertex lies. An object whose
    faces are mostly such, at points they share unwelded, is taken for a triangle soup (as many
    converters write an OBJ): every face a loop of its own, its holes not to be found. (Separate
    quads with nothing to merge, cards or decals, are no soup.)"""
    import numpy as np

    n_faces = len(mesh.polygons)
    n_corners = len(mesh.loops)
    if not n_faces:
        return 0, 0, False
    edge_of = np.zeros(n_corners, dtype=np.int32)
    mesh.loops.foreach_get("edge_index", edge_of)
    starts = np.zeros(n_faces, dtype=np.int32)
    mesh.polygons.foreach_get("loop_start", starts)
    uses = np.bincount(edge_of, minlength=len(mesh.edges))
    shared = np.add.reduceat((uses[edge_of] > 1).astype(np.int64), starts)
    loose = shared == 0
    if not loose.any():
        return 0, n_faces, False
    corner_vertex = np.zeros(n_corners, dtype=np.int32)
    mesh.loops.foreach_get("vertex_index", corner_vertex)
    co = np.zeros(3 * len(mesh.vertices), dtype=np.float32)
    mesh.vertices.foreach_get("co", co)
    _, at, seen = np.unique(co.reshape(-1, 3), axis=0, return_inverse=True, return_counts=True)
    at = at.ravel()
    counts = np.add.reduceat(np.ones(n_corners, dtype=np.int64), starts)
    # a face on the corners of another (a double-sided card's back) is no unwelded neighbour:
    # merging would only lay the two on each other
    where = at[corner_vertex]
    shape = np.stack([counts, np.minimum.reduceat(where, starts), np.maximum.reduceat(where, starts),
                      np.add.reduceat(where.astype(np.int64), starts)], axis=1)
    _, same, many = np.unique(shape, axis=0, return_inverse=True, return_counts=True)
    loose &= many[same.ravel()] == 1
    if not loose.any():
        return 0, n_faces, False
    of_loose = np.repeat(loose, counts)
    twinned = seen[at][corner_vertex[of_loose]] > 1
    return int(np.count_nonzero(loose)), n_faces, bool(2 * np.count_nonzero(twinned) > len(twinned))


def describe(entry: dict[str, Any]) -> str:
    if entry["status"] == FILE_ERROR:
        return f"error: {entry['error']}"
    if entry["status"] == FILE_SKIPPED:
        return f"skipped: {entry['output']} exists (--skip-existing)"
    t = entry["totals"]
    return (
        f"{entry['status']}: {t['filled']}/{t['holes']} holes filled, {t['skipped']} skipped, "
        f"{t['failed']} failed -> {entry['output']} ({entry['seconds']:.1f} s)"
    )


@contextlib.contextmanager
def stdout_to_stderr() -> Iterator[None]:
    """Send Blender's importer/exporter chatter (C-level stdout) to stderr, keeping stdout for the summary."""
    with _redirected((1,), 2):
        yield


@contextlib.contextmanager
def _redirected(fds: tuple[int, ...], target: int) -> Iterator[None]:
    """The file descriptors ``fds`` pointed at ``target`` for the block (Python's and C's
    buffers flushed on the way in and out), then put back."""
    sys.stdout.flush()
    sys.stderr.flush()
    _flush_c_stdio()
    saved = [os.dup(fd) for fd in fds]
    for fd in fds:
        os.dup2(target, fd)
    try:
        yield
    finally:
        sys.stdout.flush()
        sys.stderr.flush()
        _flush_c_stdio()
        for fd, copy in zip(fds, saved, strict=True):
            os.dup2(copy, fd)
            os.close(copy)


def _flush_c_stdio() -> None:
    try:
        import ctypes

        ctypes.CDLL(None).fflush(None)
    except (OSError, AttributeError, TypeError):  # no C library handle (Windows): nothing to flush
        pass


def self_command() -> list[str]:
    """How to start this script again in a worker process, the same way it was started."""
    import bpy

    script = str(Path(__file__).resolve())
    if bpy.app.binary_path:  # inside the Blender binary
        return [bpy.app.binary_path, "-b", "--factory-startup", "--python-exit-code", "1", "-P", script, "--"]
    return [sys.executable, script]


#: Thread pools of the numerical libraries numpy may be built with, set to one thread in each
#: worker of a ``--jobs`` run unless the user set them: the files are the parallel work, and a
#: pool per worker as large as the machine only makes the workers wait on each other (two workers
#: on this 2-core machine, three 500-edge holes each: 6.4-6.8 s with one thread, 6.9-8.3 s with
#: OpenBLAS's default pool).
THREAD_LIMITS = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


def worker_environment() -> dict[str, str]:
    """The environment of a worker process: this one's, with ``THREAD_LIMITS`` at 1 where unset."""
    env = dict(os.environ)
    for name in THREAD_LIMITS:
        env.setdefault(name, "1")
    return env


#: Mark the lines a ``--jobs`` worker writes back among anything else that reaches its standard
#: output (Blender's own start-up lines): that it is ready (its imports done, so Ctrl+C finds it
#: where it ends cleanly), then one file's entry as JSON per line.
READY_MARK = "eafm-batch-ready"
ENTRY_MARK = "eafm-batch-entry "


def serve(args: argparse.Namespace, options: core.FillOptions, requests: Iterator[str], answers: Any) -> None:
    """A ``--jobs`` worker: say it is ready, then fill each file named on a line of ``requests``
    (JSON ``[IN, OUT]``) and write its entry to ``answers`` before reading the next, until the
    requests end."""
    try:
        answers.write(READY_MARK + "\n")
        answers.flush()
        for line in requests:
            if line.strip():
                source, target = json.loads(line)
                entry = process_file(Job(Path(source), Path(target)), args, options)
                answers.write(ENTRY_MARK + json.dumps(entry) + "\n")
                answers.flush()
    except BrokenPipeError:  # (the run was stopped: nobody asks any more)
        pass


@dataclass
class _Worker:
    proc: subprocess.Popen[str]
    ready: bool = False  # it said so (READY_MARK)


class Workers:
    """The files of a ``--jobs`` run, handed out one at a time to worker processes (each a start
    of this script with ``--serve``, which pays Blender's start once) as each is free, so a big file
    holds no other back. A worker that ends in the middle of a file (a crash in an importer) or
    answers what cannot be read leaves an error entry for that file, and a new worker takes the
    next one; so does a worker that cannot be started, so every file gets its entry.

    The workers run in a session of their own, so a Ctrl+C at the terminal reaches the parent
    alone; :meth:`stop` then hands out no more files and passes the Ctrl+C on to the workers that
    are ready (one in the middle of a file leaves it unwritten, as a one-job run does) and ends
    those still starting (which have written nothing)."""

    def __init__(self, jobs: Sequence[Job], command: list[str], done: Callable[[int, dict[str, Any]], None]) -> None:
        self.jobs, self.command, self.done = list(jobs), command, done
        self._next = 0
        self._lock = threading.Lock()
        self._stopped = threading.Event()
        self._running: list[_Worker] = []

    def stop(self) -> None:
        self._stopped.set()
        with self._lock:
            running = list(self._running)
        for worker in running:
            with contextlib.suppress(OSError):
                if worker.ready and os.name == "posix":
                    worker.proc.send_signal(signal.SIGINT)
                else:  # (elsewhere a worker cannot be sent a Ctrl+C of its own)
                    worker.proc.kill()

    def _take(self) -> int | None:
        with self._lock:
            if self._stopped.is_set() or self._next >= len(self.jobs):
                return None
            self._next += 1
            return self._next - 1

    def run(self, count: int) -> None:
        """Fill every file with ``count`` workers. On Ctrl+C, :meth:`stop`, wait for the workers,
        and raise it again."""
        threads = [threading.Thread(target=self._work) for _ in range(count)]
        try:
            for thread in threads:
                thread.start()
            for thread in threads:
                while thread.is_alive():
                    thread.join(0.2)  # (in short waits: Ctrl+C reaches the main thread)
        finally:
            self.stop()
            for thread in threads:
                if thread.ident is not None:  # (started)
                    thread.join()

    def _start(self) -> _Worker:
        new_group = {"start_new_session": True} if os.name == "posix" else {
            "creationflags": getattr(subprocess, "CREATE_NEW_PROCESS_GROUP", 0)}
        proc = subprocess.Popen(self.command, stdin=subprocess.PIPE, stdout=subprocess.PIPE, env=worker_environment(),
                                text=True, encoding="utf-8", errors="replace", **new_group)
        worker = _Worker(proc)
        with self._lock:
            self._running.append(worker)
        return worker

    def _end(self, worker: _Worker) -> int:
        """End ``worker`` (its input closed; killed if it is still running) and its status."""
        with contextlib.suppress(OSError, ValueError):
            if worker.proc.stdin is not None:
                worker.proc.stdin.close()
        if worker.proc.poll() is None:
            with contextlib.suppress(OSError):
                worker.proc.kill()
        status = worker.proc.wait()
        with self._lock:
            self._running.remove(worker)
        return status

    def _work(self) -> None:
        worker: _Worker | None = None
        try:
            while (index := self._take()) is not None:
                job, problem = self.jobs[index], ""
                entry: dict[str, Any] | None = None
                try:
                    worker = worker or self._start()
                    entry = self._ask(worker, job)
                except (OSError, subprocess.SubprocessError) as exc:  # (no process could be started)
                    problem = f"{job.input}: cannot start a worker process: {exc}"
                if entry is None:
                    if worker is not None:
                        ready, status = worker.ready, self._end(worker)
                        worker = None
                        if self._stopped.is_set():
                            return  # (stopped: the file it was filling is no error of its own)
                        problem = (f"{job.input}: worker process ended with status {status} while filling it" if ready
                                   else f"{job.input}: worker process ended with status {status} before it was ready")
                    entry = file_entry(job)
                    entry.update(error=problem, error_kind="worker")
                self.done(index, entry)
        finally:
            if worker is not None:
                with contextlib.suppress(OSError, ValueError):
                    worker.proc.communicate()  # (closes its input: the worker ends)
                with self._lock:
                    self._running.remove(worker)

    @staticmethod
    def _ask(worker: _Worker, job: Job) -> dict[str, Any] | None:
        """The worker's entry for ``job``, or None if it ended or answered what is no entry."""
        proc = worker.proc
        assert proc.stdin is not None and proc.stdout is not None  # (both are pipes)
        try:
            proc.stdin.write(json.dumps([str(job.input), str(job.output)]) + "\n")
            proc.stdin.flush()
            for line in proc.stdout:
                if line.startswith(READY_MARK):
                    worker.ready = True
                elif line.startswith(ENTRY_MARK):
                    entry = json.loads(line[len(ENTRY_MARK):])
                    return entry if isinstance(entry, dict) else None
        except (OSError, ValueError):
            pass
        return None


def main(argv: Sequence[str]) -> int:
    parser = build_parser()
    args = parser.parse_args(list(argv))
    if args.overwrite and args.skip_existing:
        parser.error("--overwrite and --skip-existing exclude each other")
    try:
        options = fill_options(args)
    except ValueError as exc:
        parser.error(str(exc))
    if args.serve:  # (a --jobs worker: the entries go to stdout, the importers' chatter to stderr)
        answers = os.fdopen(os.dup(1), "w", encoding="utf-8")
        with stdout_to_stderr():
            serve(args, options, iter(sys.stdin.readline, ""), answers)
        return EXIT_OK
    try:
        jobs, is_folder = plan(args.input, args.output)
    except BatchError as exc:
        print(f"batch.py: error: {exc}", file=sys.stderr)
        return exc.status
    if not is_folder and args.jobs > 1:
        args.jobs = 1
    if args.report:
        try:
            if Path(args.report).is_dir():
                raise BatchError(f"{args.report}: is a folder; give the report a file name", EXIT_BAD_INPUT)
            _check_writable(Path(args.report))
        except BatchError as exc:
            print(f"batch.py: error: --report {exc}", file=sys.stderr)
            return exc.status

    start = time.perf_counter()
    files: list[dict[str, Any]] = []
    entries: list[dict[str, Any] | None] = [None] * len(jobs)
    try:
        with stdout_to_stderr():
            report = _run_jobs(args, options, jobs, files, entries, start)
    except KeyboardInterrupt:
        # (the report of the files done, so that a script sees how far the run got; with
        # --skip-existing a second run goes on from there)
        if args.report:
            done = files if args.jobs == 1 else [entry for entry in entries if entry is not None]
            partial = run_report(options, done, time.perf_counter() - start)
            partial["interrupted"] = True
            with contextlib.suppress(OSError):
                write_json(Path(args.report), partial)
        raise
    print(summary_line(report), flush=True)
    status: int = report["exit_status"]
    return status


def _run_jobs(args: argparse.Namespace, options: core.FillOptions, jobs: list[Job], files: list[dict[str, Any]],
              entries: list[dict[str, Any] | None], start: float) -> dict[str, Any]:
    """:func:`main`'s run of ``jobs`` (``files`` or, with workers, ``entries`` get the entries
    as they come); the run's report, written to ``--report``."""
    if args.jobs > 1:
        finished = 0
        lock = threading.Lock()

        def done(index: int, entry: dict[str, Any]) -> None:
            nonlocal finished
            with lock:
                entries[index] = entry
                finished += 1
                progress(f"[{finished}/{len(jobs)}] {jobs[index].input.name}: {describe(entry)}")

        workers = Workers(jobs, [*self_command(), str(args.input), str(args.output), *option_argv(args), "--serve"],
                          done)
        workers.run(min(args.jobs, len(jobs)))
        files[:] = [entry for entry in entries if entry is not None]  # (all of them: a stop raised)
    else:
        for i, job in enumerate(jobs):
            progress(f"[{i + 1}/{len(jobs)}] {job.input} -> {job.output}")
            files.append(process_file(job, args, options))
            progress(f"[{i + 1}/{len(jobs)}] {job.input.name}: {describe(files[-1])}")
    report = run_report(options, files, time.perf_counter() - start)
    for f in files:
        if f["error"]:
            print(f"batch.py: error: {f['error']}", file=sys.stderr, flush=True)
    if args.report:
        try:
            write_json(Path(args.report), report)
        except OSError as exc:
            print(f"batch.py: error: {args.report}: cannot write the report: {exc}", file=sys.stderr)
            report["exit_status"] = EXIT_BAD_INPUT
    return report


def _run_as_script() -> int:
    """Run main() from inside the repository loaded as the package ``eafm_hole_fill``.

    The package is the repository folder as a namespace, without running its ``__init__`` (which
    only re-exports the add-on's register functions), so ``eafm_addon`` and ``core`` resolve their
    relative imports exactly as in the installed extension. ``sys.path`` is left alone.
    """
    import importlib
    import types

    with interrupts_deferred():
        import bpy  # noqa: F401  (first: the add-on's modules import bmesh, which needs bpy loaded)

    if SCRIPT_PACKAGE not in sys.modules:
        package = types.ModuleType(SCRIPT_PACKAGE, "The EAFM Hole Fill repository, loaded by batch.py")
        package.__path__ = [str(Path(__file__).resolve().parent.parent)]
        package.__package__ = SCRIPT_PACKAGE
        sys.modules[SCRIPT_PACKAGE] = package
    batch = importlib.import_module(f"{SCRIPT_PACKAGE}.eafm_addon.batch")
    status: int = batch.main(script_argv(sys.argv))
    return status


@contextlib.contextmanager
def interrupts_deferred() -> Iterator[None]:
    """Ctrl+C in the block is raised at its end: Blender's module, interrupted while it starts,
    prints a traceback for each of its add-ons it was registering and goes on."""
    previous = signal.getsignal(signal.SIGINT)
    if threading.current_thread() is not threading.main_thread() or not callable(previous):
        # (signals reach the main thread only; an ignored Ctrl+C stays ignored, and a handler
        # set outside Python cannot be put back)
        yield
        return
    noted: list[int] = []
    signal.signal(signal.SIGINT, lambda number, frame: noted.append(number))
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
        if noted:  # (also when the block failed: the Ctrl+C is not lost in its error)
            raise KeyboardInterrupt


def _interruptible() -> int:
    """:func:`_run_as_script`, with Ctrl+C ending the run with status 130 and one line instead of
    a traceback (outputs are written to a temporary file and renamed: none is left half-written;
    a ``--jobs`` worker, which gets the Ctrl+C too, ends without a line)."""
    try:
        return _run_as_script()
    except KeyboardInterrupt:
        if "--serve" not in sys.argv:
            print("batch.py: interrupted", file=sys.stderr, flush=True)
        return 130


if __name__ == "__main__":
    sys.exit(_interruptible())
