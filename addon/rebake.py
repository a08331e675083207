"""Rebakes: a bake that keeps the original writes into "<original> (orientkit)"
(fcurves.new_action), a copy of the original action whose custom property ORIGINAL_PROPERTY
points at the original. A rebake of an ID whose assigned action is such a bake reads the
original again (`reading_originals`) and replaces the earlier bake (`new_bake_action`,
`remove_replaced_bakes`), so each ID keeps one bake and one original.
"""

import bpy

from . import fcurves

ORIGINAL_PROPERTY = "orientkit_original"


def bake_original(action):
    """The original action `action` was baked from, if `action` is a bake that kept it (and it
    still exists), else None."""
    if action is None:
        return None
    original = action.get(ORIGINAL_PROPERTY)
    return original if isinstance(original, bpy.types.Action) else None


class reading_originals:  # noqa: N801 - used as a statement: `with reading_originals(owners):`
    """While planning a rebake: every owner's ID whose assigned action is an earlier bake has
    its original assigned instead, so the plan reads the animator's keys; the bake is assigned
    again on exit, whatever happens."""

    def __init__(self, owners):
        self.swapped = []
        seen = set()
        for owner in owners:
            id_ = owner.id_data
            if id_.name_full in seen:
                continue
            seen.add(id_.name_full)
            bake = fcurves.assigned_action(id_)
            if bake_original(bake) is not None:
                self.swapped.append((id_, bake))

    def __enter__(self):
        for id_, bake in self.swapped:
            fcurves.assign_action(id_.animation_data, bake_original(bake))
        return self

    def __exit__(self, *exc):
        for id_, bake in self.swapped:
            fcurves.assign_action(id_.animation_data, bake)
        return False


def new_bake_action(id_, summary):
    """Assign the ID a new action to bake into, "<original> (orientkit)", a copy of its original
    action (which keeps a fake user); where the assigned action is an earlier bake, the copy is
    made from that bake's original and replaces the earlier bake (`summary.replaced`, see
    `remove_replaced_bakes`). Returns (the new action, the container of the ID's F-curves in
    it: fcurves.new_action_container's)."""
    anim_data = id_.animation_data
    current = anim_data.action if anim_data is not None else None
    original = bake_original(current)
    earlier = None
    if original is not None:
        earlier = (current, current.name)  # the new bake's name may take its name
        fcurves.assign_action(anim_data, original)
        current = original
    bake, container = fcurves.new_action_container(id_, copy=True, anim_data=anim_data)
    bake[ORIGINAL_PROPERTY] = current
    if earlier is not None:
        summary.replaced.append((*earlier, bake))
    return bake, container


def remove_replaced_bakes(summary):
    """After a successful rebake: remove each earlier bake it replaced (unless something else
    still uses it, an NLA strip or a fake user) and give the new bake the earlier one's name.
    The operators and the command line call it after every job; only a bake's summary
    (bake.BakeSummary) has bakes it replaced."""
    if not getattr(summary, "replaced", None):
        return
    renamed = {}  # the new bakes' names as written -> their names now
    for old, old_name, new in summary.replaced:
        if old.users > 0:
            continue
        bpy.data.actions.remove(old)
        written = new.name
        new.name = old_name
        renamed[written] = new.name
    if renamed:
        summary.actions = [renamed.get(name, name) for name in summary.actions]
    summary.replaced = []
