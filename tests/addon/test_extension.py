"""Packaging: the zip builds and validates with Blender's tool, installs, registers and unregisters cleanly."""

from __future__ import annotations

import sys
import tomllib
import zipfile
from pathlib import Path

import addon_utils
import bpy
import bpy.utils.previews
import pytest

from tests.addon.conftest import MODULE, ROOT

OPERATOR = "MESH_OT_eafm_fill_holes"
PANELS = (
    "VIEW3D_PT_eafm_fill_holes",
    "VIEW3D_PT_eafm_threshold_circle",
    "VIEW3D_PT_eafm_overlap_check",
    "VIEW3D_PT_eafm_boundary_guard",
)


def addon_classes(package) -> list[type]:
    """Every class the add-on registers."""
    pkg = package.eafm_addon
    return [pkg.props.EAFM_PG_settings, *pkg.operators.CLASSES, *pkg.ui.CLASSES]


def menu_draw_modules(menu: type) -> list[str]:
    """Modules of the functions appended to a menu's draw."""
    funcs = getattr(menu.draw, "_draw_funcs", [])
    return [getattr(f, "__module__", "") or "" for f in funcs]


def addon_keymap_items() -> list[bpy.types.KeyMapItem]:
    kc = bpy.context.window_manager.keyconfigs.addon
    assert kc is not None
    return [kmi for km in kc.keymaps for kmi in km.keymap_items if kmi.idname == "mesh.eafm_fill_holes"]


def test_manifest_declares_the_extension() -> None:
    manifest = tomllib.loads((ROOT / "blender_manifest.toml").read_text(encoding="utf-8"))
    assert manifest["id"] == "eafm_hole_fill"
    assert manifest["type"] == "add-on"
    assert manifest["license"] == ["SPDX:GPL-3.0-or-later"]
    assert sorted(manifest["tags"]) == ["Mesh", "Modeling"]
    assert "permissions" not in manifest
    assert len(manifest["tagline"]) <= 64 and manifest["tagline"][-1].isalnum()
    assert tuple(int(x) for x in manifest["blender_version_min"].split(".")) <= bpy.app.version


def test_zip_ships_the_addon_and_no_development_files(addon_zip: Path) -> None:
    with zipfile.ZipFile(addon_zip) as zf:
        names = set(zf.namelist())
    for required in ("blender_manifest.toml", "__init__.py", "eafm_addon/bridge.py", "core/api.py",
                     "icons/threshold_circle.png", "icons/overlap_check.png",
                     "icons/boundary_guard.png"):
        assert required in names
    tops = {name.split("/")[0] for name in names}
    assert not tops & {"tests", ".ci", ".git", ".venv", "dev.sh", "pyproject.toml", "dist", "out"}
    assert not [n for n in names if n.startswith(".venv") or n.startswith("requirements") or "__pycache__" in n]


def test_build_tool_rejects_a_broken_manifest(tmp_path: Path) -> None:
    """The validation step is real: a custom tag makes the build fail."""
    import subprocess

    src = tmp_path / "src"
    src.mkdir()
    (src / "__init__.py").write_text("def register():\n    pass\n\ndef unregister():\n    pass\n")
    manifest = (ROOT / "blender_manifest.toml").read_text(encoding="utf-8")
    (src / "blender_manifest.toml").write_text(manifest.replace('"Modeling"', '"Not A Blender Tag"'))
    code = (
        "import sys; sys.path.insert(0, sys.argv[1]); import build_extension as b; from pathlib import Path;"
        " b.build(Path(sys.argv[2]), Path(sys.argv[3]))"
    )
    proc = subprocess.run(
        [sys.executable, "-c", code, str(ROOT / "tests" / "tools"), str(tmp_path / "out"), str(src)],
        capture_output=True, text=True, check=False,
    )
    assert proc.returncode != 0
    assert "Not A Blender Tag" in proc.stderr


def test_enable_registers_everything_and_disable_removes_it(installed: Path) -> None:
    bpy.ops.wm.read_factory_settings(use_empty=True)
    open_previews = len(bpy.utils.previews._uuid_open)
    assert not hasattr(bpy.types, OPERATOR)

    module = addon_utils.enable(MODULE, default_set=True)
    assert module is not None
    assert MODULE in bpy.context.preferences.addons
    assert hasattr(bpy.types, OPERATOR)
    for panel in PANELS:
        assert hasattr(bpy.types, panel), panel
    assert getattr(bpy.types, PANELS[1]).bl_parent_id == PANELS[0]
    classes = addon_classes(module)
    assert len(classes) == 6 and all(cls.is_registered for cls in classes)
    assert "eafm_hole_fill" in bpy.types.Scene.bl_rna.properties
    assert bpy.context.scene.eafm_hole_fill.fairing == "biharmonic"
    assert any(m.startswith(MODULE) for m in menu_draw_modules(bpy.types.VIEW3D_MT_edit_mesh_clean))
    items = addon_keymap_items()
    assert len(items) == 1
    assert (items[0].type, items[0].ctrl, items[0].alt, items[0].shift) == ("F", True, True, False)
    assert len(bpy.utils.previews._uuid_open) == open_previews + 1
    assert bpy.ops.mesh.eafm_fill_holes.poll() is False  # no mesh in Edit Mode

    addon_utils.disable(MODULE, default_set=True)
    assert MODULE not in bpy.context.preferences.addons
    assert not hasattr(bpy.types, OPERATOR)
    for panel in PANELS:
        assert not hasattr(bpy.types, panel), panel
    assert not any(cls.is_registered for cls in classes)
    assert "eafm_hole_fill" not in bpy.types.Scene.bl_rna.properties
    assert not any(m.startswith(MODULE) for m in menu_draw_modules(bpy.types.VIEW3D_MT_edit_mesh_clean))
    assert addon_keymap_items() == []
    assert len(bpy.utils.previews._uuid_open) == open_previews


def test_enable_disable_twice_leaves_nothing_behind(installed: Path) -> None:
    bpy.ops.wm.read_factory_settings(use_empty=True)
    for _ in range(2):
        assert addon_utils.enable(MODULE, default_set=True) is not None
        addon_utils.disable(MODULE, default_set=True)
    assert not hasattr(bpy.types, OPERATOR)
    assert addon_keymap_items() == []
    assert not any(m.startswith(MODULE) for m in menu_draw_modules(bpy.types.VIEW3D_MT_edit_mesh_clean))


def test_icons_are_loaded_from_the_installed_folder(addon) -> None:
    icons = addon.eafm_addon.icons
    for name in icons.NAMES:
        assert (icons.ICON_DIR / f"{name}.png").is_file()
        assert name in icons._previews
    assert Path(icons.ICON_DIR).resolve().is_relative_to(Path(bpy.utils.user_resource("EXTENSIONS")).resolve())


@pytest.mark.parametrize("mode", ["OBJECT", "SCULPT"])
def test_operator_poll_explains_why_it_cannot_run(addon, mode: str) -> None:
    bpy.ops.mesh.primitive_cube_add()
    bpy.ops.object.mode_set(mode=mode)
    assert bpy.ops.mesh.eafm_fill_holes.poll() is False
    with pytest.raises(RuntimeError, match="Edit Mode"):
        bpy.ops.mesh.eafm_fill_holes()


def test_panels_and_redo_panel_use_existing_settings(addon) -> None:
    """Every property the UI draws exists on the settings and on the operator."""
    pkg = addon.eafm_addon
    settings = bpy.context.scene.eafm_hole_fill
    op_props = bpy.ops.mesh.eafm_fill_holes.get_rna_type().properties
    for panel in (pkg.ui.VIEW3D_PT_eafm_threshold_circle, pkg.ui.VIEW3D_PT_eafm_overlap_check,
                  pkg.ui.VIEW3D_PT_eafm_boundary_guard):
        assert panel.switch in pkg.props.SETTING_NAMES
        assert hasattr(settings, f"last_{panel.switch}_uses")
        assert panel.icon in pkg.icons.NAMES
        assert panel.bl_options == {"DEFAULT_CLOSED"}
    import inspect
    import re

    drawn = set(re.findall(r'\.prop\(\s*settings,\s*"(\w+)"', inspect.getsource(pkg.ui)))
    assert drawn and drawn <= set(pkg.props.SETTING_NAMES)
    for name in pkg.props.SETTING_NAMES:
        assert name in op_props, name
        assert op_props[name].description, f"{name} has no tooltip"
    assert set(pkg.props.SETTING_NAMES) - drawn <= {"threshold_circle", "overlap_check", "boundary_guard"}
