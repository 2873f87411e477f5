"""Real Blender for the add-on tests: a throw-away user folder, the extension built and installed once.

bpy may be imported once per process, so every add-on test shares this process; each one starts
from factory settings with the add-on freshly enabled (the ``addon`` fixture).
"""

from __future__ import annotations

import importlib
import os
import subprocess
import sys
import tempfile
from pathlib import Path
from types import ModuleType

import pytest

if "bpy" not in sys.modules:
    # Before bpy is imported: keep the user's Blender configuration out of the tests.
    os.environ["BLENDER_USER_RESOURCES"] = tempfile.mkdtemp(prefix="eafm-blender-user-")
elif not os.environ.get("BLENDER_USER_RESOURCES"):
    raise RuntimeError("bpy was imported before tests/addon/conftest.py without BLENDER_USER_RESOURCES set")

import bpy  # noqa: E402  (after BLENDER_USER_RESOURCES; addon_utils needs bpy loaded first)

ROOT = Path(__file__).resolve().parents[2]
EXTENSION_ID = "eafm_hole_fill"
MODULE = f"bl_ext.user_default.{EXTENSION_ID}"


@pytest.fixture(scope="session")
def addon_zip(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The extension zip, built and validated by tests/tools/build_extension.py."""
    out = tmp_path_factory.mktemp("dist")
    proc = subprocess.run(
        [sys.executable, str(ROOT / "tests" / "tools" / "build_extension.py"), "--output-dir", str(out)],
        capture_output=True, text=True, check=False,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    path = Path(proc.stdout.strip().splitlines()[-1])
    assert path.is_file()
    return path


@pytest.fixture(scope="session")
def installed(addon_zip: Path) -> Path:
    """Install the zip into the temporary user folder's ``user_default`` repository."""
    user = Path(os.environ["BLENDER_USER_RESOURCES"]).resolve()
    target = Path(bpy.utils.user_resource("EXTENSIONS")).resolve() / "user_default" / EXTENSION_ID
    assert user in target.parents, f"refusing to install outside the temporary user folder: {target}"
    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.extensions.package_install_files(
        filepath=str(addon_zip), repo="user_default", enable_on_install=False
    )
    # package_install_files reports FINISHED even when nothing was installed: check the files.
    assert (target / "blender_manifest.toml").is_file()
    assert (target / "eafm_addon" / "bridge.py").is_file()
    assert not (target / "tests").exists()
    return target


@pytest.fixture
def addon(installed: Path) -> ModuleType:
    """Factory settings, an empty scene, and the installed add-on enabled; disabled afterwards."""
    import addon_utils

    bpy.ops.wm.read_factory_settings(use_empty=True)
    module = addon_utils.enable(MODULE, default_set=True)
    assert module is not None, f"enabling {MODULE} failed (see the output above)"
    yield importlib.import_module(MODULE)
    if bpy.context.object is not None and bpy.context.object.mode != "OBJECT":
        bpy.ops.object.mode_set(mode="OBJECT")
    addon_utils.disable(MODULE, default_set=True)
