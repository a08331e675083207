"""Shared state and helpers of orientkit's Blender test suite.

run.py installs the add-on from its zip, then sets `INSTALLED` before the test modules run;
tests reach the installed add-on only through `addon_module()` (its package is `orientkit` in a
legacy install and `bl_ext.<repository>.orientkit` as an extension).
"""

import importlib
from dataclasses import dataclass
from pathlib import Path

import bpy

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent.parent


@dataclass(frozen=True)
class Installed:
    """How this run installed the add-on: package name, the zip, its directory, and the way
    ('extension' through bpy.ops.extensions or 'legacy' through bpy.ops.preferences)."""

    package: str
    zip_path: Path
    dist_dir: Path
    method: str


INSTALLED = None


def addon_module(name=None):
    """The installed add-on package, or its submodule `name` (e.g. "fcurves")."""
    if INSTALLED is None:
        raise RuntimeError(
            "the add-on is not installed: run the suite through tests/blender/run.py"
        )
    return importlib.import_module(INSTALLED.package + (f".{name}" if name else ""))


def fresh_file():
    """Replace the open file by an empty one (factory startup data); preferences, and with
    them the installed add-on, stay as they are."""
    bpy.ops.wm.read_homefile(use_empty=True, use_factory_startup=True)


def new_object(name, rotation_mode="XYZ"):
    """A new empty object linked to the scene."""
    obj = bpy.data.objects.new(name, None)
    bpy.context.scene.collection.objects.link(obj)
    obj.rotation_mode = rotation_mode
    return obj


def new_armature(name, bone_names):
    """A new armature object with one bone per name (chained along +y); returns the object."""
    armature = bpy.data.armatures.new(name)
    obj = bpy.data.objects.new(name, armature)
    bpy.context.scene.collection.objects.link(obj)
    bpy.context.view_layer.objects.active = obj
    bpy.ops.object.mode_set(mode="EDIT")
    for i, bone_name in enumerate(bone_names):
        bone = armature.edit_bones.new(bone_name)
        bone.head = (0.0, float(i), 0.0)
        bone.tail = (0.0, float(i + 1), 0.0)
    bpy.ops.object.mode_set(mode="OBJECT")
    return obj
