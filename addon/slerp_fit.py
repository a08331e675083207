"""Slerp Keys for Euler and axis-angle owners, and for every owner by a method other than slerp
(slerp_keys.plan_slerp_keys hands them here): the bake's adaptive path in place, every key the
owner has kept as a key (frame, value, type), plus the fewest others within the tolerance, which
get the GENERATED key type (JITTER where Blender has no GENERATED key type).

A kept key keeps its angles wherever a curve can play the path and keep them: an owner whose
fit would give a kept key other angles for the same rotation (the bake's Keep Spins taking a
keyed turn for a wrap) is fitted again with every keyed turn kept; where the path arrives at a
key by other angles either way (the other Euler branch, past gimbal lock), no curve can, and the
bake's own plan is written, every key keeping its rotation, with a warning naming the key.
"""

import math
from dataclasses import dataclass

import bpy
import numpy as np

from . import bake, fcurves, keys
from .fcurves import owner_label
from .options import fitted

# The key type of inserted keys, by what this Blender's Keyframe.type offers.
_KEY_TYPES = bpy.types.Keyframe.bl_rna.properties["type"].enum_items.keys()
GENERATED_TYPE = "GENERATED" if "GENERATED" in _KEY_TYPES else "JITTER"


@dataclass
class FitPlan:
    """Euler and axis-angle owners: the bake's plans (in place, every original key kept) and
    per owner and channel the key types of its keys, by frame."""

    plans: list
    summary: object  # the bake's BakeSummary
    types: dict  # owner label -> per channel {frame: key type}
    every_spin: set = None  # labels of the owners fitted again with every keyed turn kept


def plan_fit(owners, tolerance, summary, states, span=None, left_out=None, method="SLERP"):
    """The FitPlan of these owners (None when none can be fitted, each with a skip reason in
    `summary`); `states` as slerp_keys' (IdState by ID name), span, left_out and method (the
    bake's) as slerp_keys.plan_slerp_keys'."""
    if not fitted(tolerance):
        for owner in owners:
            what = f"rotation mode {owner.rotation_mode}"
            if method != "SLERP":
                what = f"{method.title()} by rotation mode {owner.rotation_mode}"
            summary.skipped.append(
                f"{owner_label(owner)}: {what} needs a tolerance above 0 to be fitted"
            )
        return None
    chosen, types, kept = [], {}, {}
    for owner in owners:
        channels = fcurves.rotation_channels(owner)
        key = channels.id.name_full
        if key not in states:
            states[key] = fcurves.IdState(channels.id)
        curves = fcurves.find_fcurves(channels, states[key].collection)
        reason = fcurves.skip_reason(channels, curves, states[key])
        if reason is None and not any(c is not None and len(c.keyframe_points) for c in curves):
            reason = f"{owner_label(owner)}: no rotation keys"
        if reason is not None:
            summary.skipped.append(reason)
            continue
        chosen.append(owner)
        label = owner_label(owner)
        types[label] = [
            {} if c is None else {p.co[0]: p.type for p in c.keyframe_points} for c in curves
        ]
        kept[label] = _kept_keys(curves, (left_out or {}).get(label))
    if not chosen:
        return None
    options = bake.BakeOptions(
        method=method,
        tolerance=tolerance,
        keep_original=False,
        original_keys="KEEP",
        keep_spins=True,
        frame_start=None if span is None else span[0],
        frame_end=None if span is None else span[1],
    )
    plans, bake_summary = bake.plan_bake(chosen, options, left_out=left_out)
    summary.skipped.extend(bake_summary.skipped)
    path = method.lower()
    plans, changed = _keeping_angles(plans, kept, path)
    if changed:
        # A keyed turn of more than half a turn taken for a wrap gives the keys after it other
        # angles (whole turns away): those owners again with every such turn kept.
        owners_again = [plan.owner for plan, _ in changed]
        again, _ = bake.plan_bake(
            owners_again, options, bake_summary, left_out=left_out, wraps=False
        )
        again, _ = _keeping_angles(again, kept, path)
        # Changed either way (the path arrives by the other Euler branch, past gimbal lock): no
        # curve plays the path and keeps those angles, so the bake's own plan is written, every
        # key keeping its rotation, and the report says which key took other angles.
        kept_again = {owner_label(plan.owner) for plan in again}
        for plan, reason in changed:
            if owner_label(plan.owner) not in kept_again:
                plans.append(plan)
                summary.warnings.append(reason)
        order = {owner_label(owner): i for i, owner in enumerate(chosen)}
        plans = sorted(plans + again, key=lambda plan: order[owner_label(plan.owner)])
    else:
        again = []
    if not plans:
        return None
    if "max_error_deg" in bake_summary.measures:
        error = bake_summary.measures["max_error_deg"]
        summary.measures["max_error_deg"] = max(summary.measures.get("max_error_deg", 0.0), error)
    every_spin = {owner_label(plan.owner) for plan in again}
    return FitPlan(plans, bake_summary, types, every_spin)


def _kept_keys(curves, masks):
    """Per channel: (frames, values) of the keys the fit keeps (those `masks` leaves in)."""
    out = []
    for c, curve in enumerate(curves):
        if curve is None:
            out.append(None)
            continue
        found = keys.read_keys(curve)
        mask = None if masks is None or c >= len(masks) else masks[c]
        if mask is not None and mask.any():
            out.append((found.frames[~mask], found.values[~mask]))
        else:
            out.append((found.frames, found.values))
    return out


def _keeping_angles(plans, kept, path):
    """The plans whose kept keys keep their values, and (plan, reason) of the others (`path`
    names the method)."""
    keeping, changed = [], []
    for plan in plans:
        reason = _changed_key(plan, kept[owner_label(plan.owner)], path)
        if reason is None:
            keeping.append(plan)
        else:
            changed.append((plan, reason))
    return keeping, changed


# A kept key's written value within this (relative, at least absolute) is its keyed value:
# float32 as Blender stores it.
_SAME_VALUE = 1e-6


def _changed_key(plan, kept, path):
    """What the report says where a key the plan keeps gets other values than keyed, or None;
    `path` names the method. Between two Euler or axis-angle keys whose rotations the
    path joins along angles that end elsewhere than keyed (whole turns away, the other Euler
    branch), no curve plays the path and keeps both keys' angles; a quaternion key may change
    its sign (the same rotation, as Slerp Keys aligns keys)."""
    quaternion = plan.channels.mode == "QUATERNION"
    for c, ((frames, values), known) in enumerate(zip(_planned_keys(plan), kept, strict=True)):
        if known is None or not len(known[0]):
            continue
        at = np.clip(np.searchsorted(frames, known[0]), 0, len(frames) - 1)
        written = values[at]
        keyed = known[1]
        if quaternion:
            written, keyed = np.abs(written), np.abs(keyed)
        off = (frames[at] != known[0]) | (
            np.abs(written - keyed) > _SAME_VALUE * np.maximum(1.0, np.abs(keyed))
        )
        if off.any():
            i = int(np.argmax(off))
            frame = float(known[0][i])
            before = known[0][known[0] < frame]
            start = f" from frame {float(before[-1]):g}" if len(before) else ""
            mode = plan.channels.mode
            name, written = _shown(mode, c, float(values[at[i]]))
            _, wanted = _shown(mode, c, float(known[1][i]))
            return (
                f"{owner_label(plan.owner)}: the {path}{start} arrives at the key at frame "
                f"{frame:g} by other angles for the same rotation ({name} {written} for the "
                f"keyed {wanted}), which it and later keys now hold; smaller steps keep the "
                "keyed angles"
            )
    return None


def _planned_keys(plan):
    """Per channel of a keys.Plan: (frames, values) of its keys, float64 (as written: float32
    where the plan holds write buffers)."""
    if plan.buffers is not None:
        out = []
        for buffers in plan.buffers:
            co = np.asarray(buffers[0], dtype=np.float64)
            out.append((co[0::2], co[1::2]))
        return out
    return [
        (np.asarray(f, dtype=np.float64), np.asarray(v, dtype=np.float64))
        for f, v in zip(plan.frames, plan.values, strict=True)
    ]


_CHANNEL_NAMES = {"QUATERNION": "W X Y Z", "AXIS_ANGLE": "angle axis-X axis-Y axis-Z"}


def _shown(mode, c, value):
    """Channel c's name and `value` as Blender's sidebar shows them (angles in degrees)."""
    name = _CHANNEL_NAMES.get(mode, "X Y Z").split()[c]
    if mode == "QUATERNION" or (mode == "AXIS_ANGLE" and c > 0):
        return name, f"{value:.4g}"
    return name, f"{math.degrees(value):.4g}°"


def write_fit(fit, summary):
    """Write the bake's plans in place, then give every key the type it had (by frame) and the
    keys at frames no channel had the GENERATED type."""
    before = fit.summary.keys_written
    bake.write_bakes(fit.plans, fit.summary, keep_original=False)
    summary.keys_written += fit.summary.keys_written - before
    for plan in fit.plans:
        owner = plan.owner
        kept = fit.types[owner_label(owner)]
        frames = set().union(*(set(t) for t in kept))
        added = 0
        for c, curve in enumerate(fcurves.find_fcurves(fcurves.rotation_channels(owner))):
            if curve is None:
                continue
            points = curve.keyframe_points
            co = np.empty(2 * len(points), dtype=np.float32)
            points.foreach_get("co", co)
            for i, frame in enumerate(co[0::2].tolist()):
                kind = kept[c].get(frame) if c < len(kept) else None
                if kind is None and frame not in frames:
                    points[i].type = GENERATED_TYPE
                    added += c == 0
                elif kind is not None and kind != "KEYFRAME":
                    points[i].type = kind
        summary.keys_added += added
        summary.fitted += 1
        summary.mark_done(owner)
