"""What the operators act on in the Graph Editor and the Dope Sheet: the owners of the selected
rotation channels and the span of their selected keys (Blender's animation operators act on
the selected channels and keys there, not on the 3D viewport's selection).

`editor_selection(context)` is None outside those two editors (the operators then take the
selected objects or pose bones, `operators.selected_owners`). In them it is a Selection: every
Object or PoseBone one of whose selected editable F-curves (`context.selected_editable_fcurves`,
the editor's own filters applied) is a rotation channel (rotation_quaternion,
rotation_axis_angle or rotation_euler), and the frames of the first and last selected key on
those channels (None when no key on them is selected). The F-curves are found in each object's
assigned action, or in the channelbag of its assigned slot where actions have slots
(`fcurves.fcurve_collection`), so a selected curve names exactly the owner it animates.
"""

import re
from dataclasses import dataclass

import numpy as np

from . import fcurves

EDITORS = ("GRAPH_EDITOR", "DOPESHEET_EDITOR")
ROTATION_PROPERTIES = ("rotation_quaternion", "rotation_axis_angle", "rotation_euler")
_BONE_PATH = re.compile(r'^pose\.bones\["((?:[^"\\]|\\.)*)"\]\.(\w+)$')


@dataclass
class Selection:
    """The owners of the selected rotation channels (in scene order, each once), and
    span: (first, last) frame of the selected keys on those channels, or None."""

    owners: list
    span: tuple = None
    channels: int = 0  # selected rotation F-curves


def in_editor(context):
    """The context is the Graph Editor's or the Dope Sheet's."""
    area = getattr(context, "area", None)
    return area is not None and area.type in EDITORS


def selected_curves(context):
    """The editor's selected editable F-curves (an empty list where the context has none)."""
    return list(getattr(context, "selected_editable_fcurves", None) or ())


def _owner_of(obj, data_path):
    """The owner a rotation data path of `obj`'s F-curves animates, or None (not a rotation
    channel, or a bone the armature does not have)."""
    if data_path in ROTATION_PROPERTIES:
        return obj
    match = _BONE_PATH.match(data_path)
    if match is None or match.group(2) not in ROTATION_PROPERTIES or obj.pose is None:
        return None
    return obj.pose.bones.get(match.group(1).replace('\\"', '"').replace("\\\\", "\\"))


def editor_selection(context):
    """The Selection of the editor in `context`, or None outside the Graph Editor and the Dope
    Sheet (see the module's docstring)."""
    if not in_editor(context):
        return None
    selected = {curve.as_pointer(): curve for curve in selected_curves(context)}
    owners, seen, spans, count = [], set(), [], 0
    for obj in context.scene.objects:
        collection = fcurves.fcurve_collection(obj) if selected else None
        for curve in collection or ():
            if curve.as_pointer() not in selected:
                continue
            owner = _owner_of(obj, curve.data_path)
            if owner is None:
                continue
            count += 1
            key = (obj.name_full, getattr(owner, "name", "") if owner is not obj else "")
            if key not in seen:
                seen.add(key)
                owners.append(owner)
            frames = _selected_key_frames(curve)
            if len(frames):
                spans.append((float(frames.min()), float(frames.max())))
    span = None
    if spans:
        span = (min(s[0] for s in spans), max(s[1] for s in spans))
    return Selection(owners, span, count)


def _selected_key_frames(curve):
    points = curve.keyframe_points
    n = len(points)
    if n == 0:
        return np.empty(0)
    co = np.empty(2 * n, dtype=np.float32)
    points.foreach_get("co", co)
    selected = np.zeros(n, dtype=bool)
    points.foreach_get("select_control_point", selected)
    return co[0::2][selected].astype(np.float64)


def no_channel_reason(context):
    """The report when the editor's selection names no rotation channel."""
    editor = "Graph Editor" if context.area.type == "GRAPH_EDITOR" else "Dope Sheet"
    kinds = "rotation_quaternion, rotation_euler or rotation_axis_angle of an object or pose bone"
    found = len(selected_curves(context))
    if found:
        return (
            f"{editor}: none of the {found} selected channels is a rotation channel ({kinds}); "
            "select the rotation channels to work on"
        )
    return f"{editor}: no channel selected; select the rotation channels ({kinds}) to work on"
