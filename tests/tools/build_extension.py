"""Build and validate the extension zip with Blender's own extension tool (no Blender binary needed).

    python tests/tools/build_extension.py [--output-dir dist]

Runs ``blender_ext.py build`` and then ``blender_ext.py validate`` on the zip, both from the
installed ``bpy`` wheel and with Blender's list of valid tags, then checks that the zip holds the
add-on and none of the development files. Prints the path of the zip; exits non-zero on failure.
"""

from __future__ import annotations

import argparse
import importlib.util
import subprocess
import sys
import tomllib
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

#: Files the installed add-on cannot work without.
REQUIRED = (
    "blender_manifest.toml",
    "__init__.py",
    "eafm_addon/__init__.py",
    "eafm_addon/bridge.py",
    "eafm_addon/operators.py",
    "eafm_addon/props.py",
    "eafm_addon/ui.py",
    "eafm_addon/icons.py",
    "core/__init__.py",
    "icons/threshold_circle.png",
    "icons/overlap_check.png",
    "icons/boundary_guard.png",
)
#: Top-level names that must never ship.
FORBIDDEN_TOP = ("tests", ".ci", ".git", ".venv", "dist", "out", "dev.sh", "pyproject.toml")


class BuildError(RuntimeError):
    pass


def bpy_version_dir() -> Path:
    """``site-packages/bpy/<major.minor>`` of the installed bpy wheel, found without importing bpy."""
    spec = importlib.util.find_spec("bpy")
    if spec is None or not spec.submodule_search_locations:
        raise BuildError("the bpy module is not installed in this Python (pip install -r requirements-dev.txt)")
    pkg = Path(next(iter(spec.submodule_search_locations)))
    versions = sorted(p for p in pkg.glob("[0-9]*.[0-9]*") if p.is_dir())
    if not versions:
        raise BuildError(f"no Blender data folder (like 5.0/) inside {pkg}")
    return versions[-1]


def tool_paths() -> tuple[Path, Path]:
    base = bpy_version_dir()
    cli = base / "scripts" / "addons_core" / "bl_pkg" / "cli" / "blender_ext.py"
    tags = base / "scripts" / "modules" / "_bpy_internal" / "extensions" / "tags.py"
    for path in (cli, tags):
        if not path.is_file():
            raise BuildError(f"missing in the bpy wheel: {path}")
    return cli, tags


def run_tool(*args: str) -> str:
    proc = subprocess.run([sys.executable, *args], capture_output=True, text=True, check=False)
    output = (proc.stdout + proc.stderr).strip()
    if proc.returncode != 0:
        raise BuildError(f"{' '.join(args[:2])} failed ({proc.returncode}):\n{output}")
    return output


def check_zip(path: Path) -> None:
    with zipfile.ZipFile(path) as zf:
        names = zf.namelist()
    missing = [name for name in REQUIRED if name not in names]
    if missing:
        raise BuildError(f"{path.name} lacks {missing}")
    shipped = [name for name in names if name.split("/")[0] in FORBIDDEN_TOP or "__pycache__" in name]
    if shipped:
        raise BuildError(f"{path.name} ships development files: {shipped[:10]}")


def build(output_dir: Path, source_dir: Path = ROOT) -> Path:
    """Build, validate and check the zip in ``output_dir``; returns its path."""
    cli, tags = tool_paths()
    manifest = tomllib.loads((source_dir / "blender_manifest.toml").read_text(encoding="utf-8"))
    output_dir.mkdir(parents=True, exist_ok=True)
    target = output_dir / f"{manifest['id']}-{manifest['version']}.zip"
    target.unlink(missing_ok=True)
    run_tool(str(cli), "build", "--source-dir", str(source_dir), "--output-filepath", str(target),
             "--valid-tags", str(tags))
    if not target.is_file():
        raise BuildError(f"the build reported success but wrote no {target}")
    run_tool(str(cli), "validate", "--valid-tags", str(tags), str(target))
    check_zip(target)
    return target


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--output-dir", type=Path, default=ROOT / "dist")
    args = parser.parse_args(argv)
    try:
        path = build(args.output_dir.resolve())
    except BuildError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
