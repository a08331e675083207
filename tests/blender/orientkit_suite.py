"""Shared state and helpers of orientkit's Blender test suite.

run.py installs the add-on from its zip, then sets `INSTALLED` before the test modules run;
tests reach the installed add-on only through `addon_module()` (its package is `orientkit` in a
legacy install and `bl_ext.<repository>.orientkit` as an extension).
"""

import contextlib
import importlib
import os
import subprocess
import sys
import tempfile
import tomllib
from dataclasses import dataclass
from pathlib import Path

import bpy

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent.parent
MANIFEST_VERSION = tomllib.loads((ROOT / "blender_manifest.toml").read_text())["version"]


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


# --- linked data ---


@contextlib.contextmanager
def saved_library(name="library.blend"):
    """Save the open file as `name` in a new temporary directory and yield its path, to link
    data from; the directory is removed afterwards."""
    with tempfile.TemporaryDirectory() as tmp:
        path = str(Path(tmp) / name)
        bpy.ops.wm.save_as_mainfile(filepath=path)
        yield path


def linked_object(library, name):
    """In a fresh file, the object `name` linked from the .blend `library` into the scene."""
    fresh_file()
    with bpy.data.libraries.load(library, link=True) as (_, target):
        target.objects = [name]
    obj = target.objects[0]
    bpy.context.scene.collection.objects.link(obj)
    return obj


def linked_actions(library, names=None):
    """In a fresh file, the actions `names` (default: every action) linked from the .blend
    `library`, as a list."""
    fresh_file()
    with bpy.data.libraries.load(library, link=True) as (source, target):
        target.actions = list(source.actions) if names is None else list(names)
    return list(target.actions)


# --- other Blender processes ---


def user_environment(user_dir=None):
    """This process's environment; with `user_dir`, every Blender user directory inside it."""
    env = dict(os.environ)
    if user_dir is not None:
        root = Path(user_dir)
        env["BLENDER_USER_RESOURCES"] = str(root)
        for kind in ("config", "scripts", "datafiles", "extensions"):
            env[f"BLENDER_USER_{kind.upper()}"] = str(root / kind)
    return env


def fresh_blender(code, user_dir=None, cwd=None):
    """Run Python `code` in a new Blender of the kind running this suite (the executable in the
    background, or a Python importing the bpy module); returns the CompletedProcess."""
    if bpy.app.binary_path:
        argv = [bpy.app.binary_path, "-b", "--factory-startup", "--python-exit-code", "1"]
        argv += ["--python-expr", code]
    else:
        argv = [sys.executable, "-c", "import bpy\n" + code]
    return subprocess.run(
        argv,
        env=user_environment(user_dir),
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=600,
        check=False,
    )
