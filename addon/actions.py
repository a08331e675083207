"""The four orientkit jobs on explicit owners (Objects or PoseBones), shared by the operators and
the command line.

Every job is atomic: it reads and computes everything first (native module), and only then
writes. A ValueError raised while planning leaves the scene untouched. Owners that cannot be
edited are skipped with a reason, never an exception. The options reaching these functions are
valid: `jobs` checks them when it builds a job's options.
"""

import functools
from dataclasses import dataclass, field

import bpy
import numpy as np

from . import fcurves

EULER_MODES = ("XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX")
ROTATION_MODES = ("QUATERNION", "AXIS_ANGLE", *EULER_MODES)

# bake_rotation's tolerance (degrees) unless one is given: the operator, plan_bake and the CLI.
# The fit holds it against the slerp path between samples at every time, where LINEAR keys
# (tolerance 0) follow that path only at the samples themselves. 0.5 degree reduces every real
# capture of tests/realdata (test2, turning up to 99 degrees a frame: 260 370 keys to 195 351;
# 0.1 degree needs 460 833 there) and is far below what an eye sees on a turning limb.
DEFAULT_TOLERANCE_DEG = 0.5

# Which original key frames a bake with a tolerance must keep as keys (`original_keys`):
# KEEP every one of them; RELEASE only the range ends and the ends of stepped (CONSTANT)
# segments; AUTO releases the keys of an owner keyed densely (see `dense_keys`), keeps the rest.
ORIGINAL_KEYS = ("AUTO", "KEEP", "RELEASE")

# How fast a bake moves along the path between two keys (`timing`): UNIFORM angular speed per
# segment, or paced by the easing of the original curves between the KEYS.
TIMINGS = ("UNIFORM", "KEYS")


@dataclass
class Summary:
    """What a job did: owners changed, keys written, owners skipped with their reasons, and
    job-specific numbers (e.g. the orthonormality error before and after)."""

    job: str
    done: list = field(default_factory=list)
    keys_written: int = 0
    skipped: list = field(default_factory=list)
    measures: dict = field(default_factory=dict)
    keys_removed: int = None  # original keys at frames that hold no key afterwards (a bake)
    sign_flips_fixed: int = None  # consecutive quaternion keys made sign-continuous (clean)
    warnings: list = field(default_factory=list)  # the motion as keyed may not be what was meant
    notes: list = field(default_factory=list)  # owners chosen on the user's behalf
    kinds: dict = field(default_factory=dict)  # "object"/"bone": how many of `done` are which
    actions: list = field(default_factory=list)  # names of the actions a bake wrote into
    mode: str = None  # the rotation mode a conversion wrote
    repairs: dict = field(default_factory=dict)  # orthonormalize: matrices repaired by kind
    replaced: list = field(default_factory=list)  # (earlier bake, its name, new bake): rebakes
    baked_range: tuple = None  # a bake: (first, last) frame baked over its owners

    def mark_done(self, owner):
        """Count an owner (Object or PoseBone) as changed, once however many parts of it a job
        writes."""
        label = owner_label(owner)
        if label not in self.done:
            self.done.append(label)
            kind = "bone" if isinstance(owner, bpy.types.PoseBone) else "object"
            self.kinds[kind] = self.kinds.get(kind, 0) + 1

    def message(self):
        """The report an operator shows: one sentence saying what changed (or that nothing
        did), the numbers that matter, then the owners skipped with their reasons."""
        owners = _count_owners(self.kinds)
        if self.job == "orthonormalize":
            text = self._orthonormalize_message(owners)
        elif not self.done:
            text = _NOTHING.get(self.job, "Nothing changed")
        elif self.job == "bake_rotation":
            text = f"Baked the rotation of {owners} ({_plural(self.keys_written, 'key')})"
            if self.actions:
                text += " into " + ", ".join(f"'{name}'" for name in self.actions)
            if self.keys_removed:
                text += f"; {_plural(self.keys_removed, 'original key')} released"
        elif self.job == "clean_quaternions":
            text = (
                f"Cleaned the quaternion keys of {owners} ({_plural(self.keys_written, 'key')}): "
                f"{_plural(self.sign_flips_fixed or 0, 'sign flip')} fixed"
            )
        elif self.job == "convert_rotation_mode":
            text = f"Converted the rotation of {owners} to {_mode_name(self.mode)}"
            if self.keys_written:
                text += f" ({_plural(self.keys_written, 'key')})"
        else:
            text = f"{self.job}: {owners}, {_plural(self.keys_written, 'key')} written"
        if "max_error_deg" in self.measures and self.done:
            text += f"; largest error {self.measures['max_error_deg']:.3g}\u00b0"
        if self.notes:
            text += "; " + "; ".join(self.notes)
        if self.skipped:
            text += f"; {len(self.skipped)} skipped: " + "; ".join(self.skipped)
        return text

    def _orthonormalize_message(self, owners):
        parts = []
        repaired = [
            _plural(self.repairs[kind], *label)
            for kind, *label in (
                ("matrix_basis", "transform"),
                ("matrix_parent_inverse", "parent inverse"),
                ("custom", "matrix property", "matrix properties"),
            )
            if self.repairs.get(kind)
        ]
        if repaired:
            parts.append(
                f"repaired {', '.join(repaired)} (largest orthonormality error "
                f"{self.measures['error_before']:.2g} before, "
                f"{self.measures['error_after']:.2g} after)"
            )
        if self.repairs.get("scale_reset"):
            matrices = _plural(self.repairs["scale_reset"], "matrix", "matrices")
            parts.append(f"reset the drifted scale of {matrices} to 1")
        if self.keys_written:
            parts.append(f"normalized {_plural(self.keys_written, 'quaternion key')}")
        kept = self.repairs.get("scale_kept")
        if not parts:
            text = f"Nothing needed repair: {self.repairs.get('checked', owners)} checked"
            kept_text = f"; kept the intended scale of {_plural(kept, 'matrix', 'matrices')}"
            return text + (kept_text if kept else "")
        if kept:
            parts.append(f"kept the intended scale of {_plural(kept, 'matrix', 'matrices')}")
        return f"Orthonormalized {owners}: " + "; ".join(parts)

    def as_dict(self):
        """The summary as JSON data; keys_removed, sign_flips_fixed, warnings and notes only
        where the job has them."""
        data = {"job": self.job, "owners": self.done, "keys_written": self.keys_written}
        for name in ("keys_removed", "sign_flips_fixed"):
            if getattr(self, name) is not None:
                data[name] = getattr(self, name)
        data["skipped"] = self.skipped
        for name in ("warnings", "notes"):
            if getattr(self, name):
                data[name] = getattr(self, name)
        return {**data, **self.measures}


_NOTHING = {
    "bake_rotation": "Nothing baked",
    "clean_quaternions": "No quaternion keys cleaned",
    "convert_rotation_mode": "Nothing converted",
    "orthonormalize": "Nothing repaired",
}


def _plural(n, noun, plural=None):
    return f"{n} {noun}" if n == 1 else f"{n} {plural or noun + 's'}"


def _count_owners(kinds):
    """ "2 objects", "1 bone", "1 object and 3 bones"."""
    parts = [_plural(kinds[kind], kind) for kind in ("object", "bone") if kinds.get(kind)]
    return " and ".join(parts) or "0 objects"


def _mode_name(mode):
    """A rotation mode as Blender's interface names it: Quaternion, Axis Angle, XYZ Euler."""
    if mode in EULER_MODES:
        return f"{mode} Euler"
    return (mode or "").replace("_", " ").title()


def owner_label(owner):
    if isinstance(owner, bpy.types.PoseBone):
        return f"{owner.id_data.name}: {owner.name}"
    return owner.name


def has_rotation_keys(owner):
    """True if the owner has at least one F-curve of its current rotation property."""
    return any(c is not None for c in fcurves.find_fcurves(fcurves.rotation_channels(owner)))


def armature_owners(owners, summary, keep_unanimated=False):
    """`owners` with each armature object that has no object-level rotation keys replaced by
    its pose bones that have rotation keys (a note in the summary says so): what a bake of an
    imported capture in Object Mode means. An armature with neither is skipped with a reason,
    or with `keep_unanimated` kept as it is. Other owners stay; no owner appears twice."""
    chosen, seen = [], set()

    def add(owner):
        key = (owner.id_data.name_full, owner.name if owner is not owner.id_data else None)
        if key not in seen:
            seen.add(key)
            chosen.append(owner)

    for owner in owners:
        is_rig = isinstance(owner, bpy.types.Object) and owner.type == "ARMATURE"
        if not is_rig or owner.pose is None or has_rotation_keys(owner):
            add(owner)
            continue
        bones = [bone for bone in owner.pose.bones if has_rotation_keys(bone)]
        if bones:
            summary.notes.append(
                f"{owner.name}: no object rotation keys, so its {len(bones)} pose bones with "
                "rotation keys instead"
            )
            for bone in bones:
                add(bone)
        elif keep_unanimated:
            add(owner)
        else:
            summary.skipped.append(f"{owner.name}: no rotation keys; select bones in Pose Mode")
    return chosen


def sign_flips(quats):
    """How many consecutive quaternions (rows of an (n, 4) array) have a negative dot product:
    the pairs Blender's per-channel curves play the long way round, and quat_make_continuous
    fixes."""
    quats = np.asarray(quats, dtype=np.float64)
    return int(np.count_nonzero(np.einsum("ij,ij->i", quats[:-1], quats[1:]) < 0.0))


def dense_keys(frames):
    """True for keys (sorted union key frames) at least one per frame on average over their
    range, (n - 1) >= last - first: motion capture (also 30 fps data in a 24 fps scene), not an
    animator's blocking."""
    return len(frames) - 1 >= frames[-1] - frames[0]


def required_keys(union, original_keys):
    """The union key frames a bake with a tolerance keeps as keys, for `original_keys` (see
    ORIGINAL_KEYS): every key frame (KEEP), or only the first and last key frames and both ends
    of every stepped segment (RELEASE). The bake range's ends are added by the caller."""
    frames = union.frames
    if original_keys == "AUTO":
        original_keys = "RELEASE" if dense_keys(frames) else "KEEP"
    if original_keys == "KEEP":
        return frames
    stepped = np.flatnonzero(union.stepped)
    return np.unique(np.concatenate([frames[[0, -1]], frames[stepped], frames[stepped + 1]]))


def _removed_keys(union, times, start, end):
    """Original keys (of every F-curve read) at frames where the written channels hold no key:
    the union key frames inside [start, end] that are not among the written `times` (the keys
    outside the range are kept), each counted once per F-curve keying it."""
    frames = union.frames
    kept = _at_times(frames, times) | (frames < start) | (frames > end)
    return int(union.keyed[~kept].sum())


def representation(mode):
    """The native representation and axis order of a Blender rotation_mode, and the columns
    that take Blender's by-axis Euler storage (x, y, z) to the order's sequence."""
    if mode == "QUATERNION":
        return "quaternion", "xyz", None
    if mode == "AXIS_ANGLE":
        return "axis_angle", "xyz", None
    order = mode.lower()
    return "fixed", order, ["xyz".index(axis) for axis in order]


def to_native(mode, values):
    """Blender channel values (n, C) of `mode` to the native representation's layout."""
    columns = representation(mode)[2]
    return values if columns is None else values[:, columns]


def from_native(mode, values):
    """The inverse of `to_native`."""
    columns = representation(mode)[2]
    if columns is None:
        return values
    out = np.empty_like(values)
    out[:, columns] = values
    return out


@dataclass
class _Plan:
    """One owner's computed keys, ready to write."""

    owner: object
    channels: fcurves.RotationChannels
    frames: list  # per channel: (n,) frames
    values: list  # per channel: (n,) values
    interpolation: list  # per channel: (n,) identifiers or ints
    handles: list = None  # per channel: (left (n, 2), right (n, 2)) or None (automatic)
    buffers: list = None  # per channel: fcurves.key_buffers (then frames... are unused)


def _readable(owner, summary, states=None):
    """The owner's rotation channels and F-curves, or None (and a skip reason) when the owner
    cannot be read or written. states: a dict of fcurves.IdState by ID name, filled as IDs are
    read, shared by the owners of one plan (which reads every owner before writing any)."""
    channels = fcurves.rotation_channels(owner)
    if states is None:
        state = fcurves.IdState(channels.id)
    else:
        key = channels.id.name_full
        state = states.get(key)
        if state is None:
            state = states[key] = fcurves.IdState(channels.id)
    curves = fcurves.find_fcurves(channels, state.collection)
    reason = fcurves.skip_reason(channels, curves, state)
    if reason is not None:
        summary.skipped.append(reason)
        return None
    if all(curve is None for curve in curves):
        summary.skipped.append(f"{owner_label(owner)}: no rotation keys")
        return None
    # Blender evaluates keys through their modifiers. Cycles only repeats the keyed range, which
    # the bake rewrites, so it stays; any other modifier (Noise, Generator, ...) would be baked
    # into the keys and then applied again.
    modifiers = sorted(
        {m.type for curve in curves if curve is not None for m in curve.modifiers} - {"CYCLES"}
    )
    if modifiers:
        summary.skipped.append(
            f"{owner_label(owner)}: {channels.prop} has F-curve modifiers ({', '.join(modifiers)}) "
            "that a bake would apply twice; apply or remove them first"
        )
        return None
    return channels, curves


def _read_all(curves):
    """read_keys of every F-curve (None stays None): one read per F-curve for the whole plan."""
    return [None if curve is None else fcurves.read_keys(curve) for curve in curves]


def _keyed_values(channels, curves, all_keys, frames, shared=False):
    """evaluate_channels at the union key frames, without evaluating the F-curves of channels
    keyed at every one of them: there Blender gives the keys' own values (CONSTANT, LINEAR and
    BEZIER keys, in 3.4 and 5.0). Channels with modifiers are evaluated. shared: every F-curve
    read keys exactly `frames` (`_UnionKeys.shared`), so their frames need no comparison."""
    direct = [
        keys is not None
        and not len(curve.modifiers)
        and (shared or np.array_equal(keys.frames, frames))
        for curve, keys in zip(curves, all_keys, strict=True)
    ]
    if not all(direct):
        values = fcurves.evaluate_channels(channels, frames)
    else:
        values = np.empty((len(frames), channels.count))
    for i, keys in enumerate(all_keys):
        if direct[i]:
            values[:, i] = keys.values
    return values


@dataclass
class _UnionKeys:
    """The keys of an owner's rotation F-curves on the sorted union of their key frames."""

    frames: np.ndarray  # (m,) the union key frames
    keyed: np.ndarray  # (m,) how many F-curves key each frame
    constant: np.ndarray  # (m,) how many of those keys are CONSTANT
    interpolation: np.ndarray  # (m,) int32: the interpolation of the first F-curve keying it
    shared: bool = False  # every F-curve read keys exactly `frames`

    @property
    def stepped(self):
        """(m - 1,) segments (between consecutive union key frames) that every channel keyed
        at their first frame holds with CONSTANT interpolation."""
        return ((self.keyed > 0) & (self.keyed == self.constant))[:-1]


def _union_keys(all_keys):
    """_UnionKeys of the curves' `_read_all` (None skipped): every F-curve's keys are read once,
    for the union frames, the stepped segments and the union interpolation alike."""
    present = [keys for keys in all_keys if keys is not None]
    code = fcurves.INTERPOLATION["CONSTANT"]
    first = present[0].frames if present else np.empty(0)
    same = (
        bool(present)
        and all(len(k.frames) == len(first) for k in present)
        and (np.array([k.frames for k in present]) == first).all()
        and (first[1:] > first[:-1]).all()
    )
    if same:
        # Every F-curve keys the same frames (what keying the rotation as a whole gives).
        modes = np.array([k.interpolation for k in present])
        constant = (modes == code).sum(axis=0, dtype=int)
        keyed = np.full(len(first), len(present), dtype=int)
        return _UnionKeys(first, keyed, constant, present[0].interpolation, shared=True)
    frames = np.unique(np.concatenate([k.frames for k in present])) if present else first
    keyed = np.zeros(len(frames), dtype=int)
    constant = np.zeros(len(frames), dtype=int)
    interpolation = np.full(len(frames), -1, dtype=np.int32)
    for keys in present:
        at = np.searchsorted(frames, keys.frames)
        keyed[at] += 1
        constant[at] += keys.interpolation == code
        unset = interpolation[at] < 0
        interpolation[at[unset]] = keys.interpolation[unset]
    return _UnionKeys(frames, keyed, constant, interpolation)


def _keep_outside(curve, start, end, frames, values, modes, handles=None, keys=None):
    """Merges one channel's baked keys with its original keys outside [start, end] (with their
    handles where the baked keys have explicit ones). keys: the curve's read_keys, if read."""
    if curve is None:
        return frames, values, modes, handles
    keys = keys or fcurves.read_keys(curve)
    outside = (keys.frames < start) | (keys.frames > end)
    if not outside.any():
        return frames, values, modes, handles
    order = np.argsort(np.concatenate([keys.frames[outside], frames]), kind="stable")
    merged_frames = np.concatenate([keys.frames[outside], frames])[order]
    merged_values = np.concatenate([keys.values[outside], values])[order]
    merged_modes = np.concatenate([keys.interpolation[outside], modes])[order]
    if handles is not None:
        left, right = fcurves.read_handles(curve)
        handles = (
            np.concatenate([left[outside], handles[0]])[order],
            np.concatenate([right[outside], handles[1]])[order],
        )
    return merged_frames, merged_values, merged_modes, handles


SUBFRAMES = 4  # check times per frame of a bake with a tolerance


def _at_times(times, wanted):
    """Flags of the sorted `times` equal to one of `wanted` (np.isin without its sort: a
    binary search of each wanted time)."""
    flags = np.zeros(len(times), dtype=bool)
    at = np.searchsorted(times, wanted)
    inside = at < len(times)
    at, wanted = at[inside], np.asarray(wanted)[inside]
    flags[at[times[at] == wanted]] = True
    return flags


def _clear_of_keys(times, keys):
    """Flags of the sorted sample `times` to write or fit: the key frames `keys` themselves and
    the times at least fcurves.KEY_MERGE_FRAMES from every key frame (Blender would merge a key
    closer than that with the key frame's own; such a sample lies on the motion between the key
    and the next sample anyway)."""
    if len(keys) < 2:
        return np.ones(len(times), dtype=bool)
    at = np.clip(np.searchsorted(keys, times), 1, len(keys) - 1)
    gap = np.minimum(np.abs(times - keys[at - 1]), np.abs(times - keys[at]))
    return (gap == 0.0) | (gap >= fcurves.KEY_MERGE_FRAMES)


def _fit(ok, times, values, constant, required, rep, order, tolerance_deg, label):
    """The fewest BEZIER keys within `tolerance_deg` of the densely sampled curve: (times,
    values, interpolation codes, handle_left, handle_right, max error in degrees). No two keys
    are closer than fcurves.KEY_MERGE_FRAMES unless both are required (the samples come
    `_clear_of_keys`, so required keys are that far apart too)."""
    try:
        fit = ok.fit_keys(
            times,
            values,
            rep,
            order,
            np.radians(tolerance_deg),
            required=required,
            constant=constant,
            min_spacing=fcurves.KEY_MERGE_FRAMES,
        )
    except ValueError as ex:
        raise ValueError(f"{label}: {ex}") from None
    codes = np.where(
        fit.constant, fcurves.INTERPOLATION["CONSTANT"], fcurves.INTERPOLATION["BEZIER"]
    )
    return (
        fit.times,
        fit.values,
        codes,
        fit.handle_left,
        fit.handle_right,
        float(np.degrees(fit.max_error)),
    )


def _reading_originals(plan):
    """`plan(ok, owners, ...)` run inside `reading_originals(owners)`: an owner whose ID has an
    earlier bake assigned (see ORIGINAL_PROPERTY) is planned from that bake's original action,
    so a rebake bakes the animator's keys again, not the earlier bake."""

    @functools.wraps(plan)
    def planned_from_originals(ok, owners, *options, **named):
        with reading_originals(owners):
            return plan(ok, owners, *options, **named)

    return planned_from_originals


@_reading_originals
def plan_bake(ok, owners, options, summary=None):
    """Compute the baked keys of every owner; returns (plans, summary). `options` is a
    jobs.BakeOptions (validated when it was built); raises ValueError on invalid keys, before
    anything is written. Rebakes read the originals (`_reading_originals`).

    options.tolerance (radians): 0 writes LINEAR keys every `step` frames plus every key, which
    follow the exact motion at those samples only (Blender plays straight lines between them);
    > 0 writes the fewest BEZIER keys whose curves, as Blender stores and evaluates them, stay
    within the tolerance of the exact motion (sampled every 1/SUBFRAMES frame, the slerp path
    between samples) at every time; `step` is then unused.

    options.original_keys (with a tolerance; see ORIGINAL_KEYS): which original key frames stay
    keys. With tolerance 0 every original key frame is always a key. The summary counts the original
    keys removed: those at frames where the written channel holds no key.

    One pass over all owners: every owner's keys are read (`_read_bake`, the only RNA work
    before writing), then the owners of one representation and axis order are sampled
    together (`_bake_group`) and fitted together (`_fit_group`), then each owner's write
    buffers are built (`_bake_plan`)."""
    summary = summary or Summary("bake_rotation")
    if summary.keys_removed is None:
        summary.keys_removed = 0
    tolerance, step = options.tolerance, options.step
    if tolerance > 0.0:
        step = 1.0 / SUBFRAMES
        summary.measures.setdefault("max_error_deg", 0.0)
    states = {}
    reads = [
        _read_bake(owner, summary, options.frame_start, options.frame_end, states)
        for owner in owners
    ]
    reads = [read for read in reads if read is not None]
    if reads:
        summary.baked_range = (min(r.start for r in reads), max(r.end for r in reads))
    groups = {}
    for read in reads:
        groups.setdefault((read.rep, read.order), []).append(read)
    for group in groups.values():
        method = options.method.lower()
        result = _bake_group(ok, group, method, float(step), options.keep_spins, options.timing)
        _keep_samples(group, result)
        if tolerance > 0.0:
            error = _fit_group(ok, group, options.original_keys, tolerance)
            summary.measures["max_error_deg"] = max(summary.measures["max_error_deg"], error)
        else:
            _group_buffers(group)
    return [_bake_plan(read, summary) for read in reads], summary


@dataclass
class _BakeRead:
    """One owner's keys as a bake reads them, then (filled by the native pass) its samples and,
    with a tolerance, its fitted keys, in the native representation's layout."""

    owner: object
    channels: fcurves.RotationChannels
    curves: list
    all_keys: list  # per F-curve: read_keys or None
    union: _UnionKeys
    keyed: np.ndarray  # (m, C) the values at the union key frames
    start: float
    end: float
    rep: str
    order: str
    times: np.ndarray = None  # the bake's samples (then its fitted keys)
    values: np.ndarray = None
    constant: np.ndarray = None
    modes: np.ndarray = None  # interpolation codes of the keys
    handles: tuple = None  # (left, right) of fitted keys, or None
    buffers: list = None  # the write buffers, where `_group_buffers` made them


def _read_bake(owner, summary, frame_start, frame_end, states=None):
    """A _BakeRead of the owner (RNA work only), or None (and a skip reason)."""
    found = _readable(owner, summary, states)
    if found is None:
        return None
    channels, curves = found
    all_keys = _read_all(curves)
    union = _union_keys(all_keys)
    frames = union.frames
    keyed = to_native(
        channels.mode, _keyed_values(channels, curves, all_keys, frames, union.shared)
    )
    start = frames[0] if frame_start is None else float(frame_start)
    end = frames[-1] if frame_end is None else float(frame_end)
    if end < start:
        raise ValueError(f"{owner_label(owner)}: frame_end {end} is before frame_start {start}")
    rep, order, _ = representation(channels.mode)
    return _BakeRead(owner, channels, curves, all_keys, union, keyed, start, end, rep, order)


def _offsets(counts):
    """(O+1,) int64 row offsets of owners with `counts` rows each (the native `offsets=`)."""
    return np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)


def _group_error(ex, group):
    """A native error of a batched call over `group` as the user reads it: the owner it names
    (`ex.owner`) leads the message."""
    owner = getattr(ex, "owner", None)
    if owner is None or not 0 <= owner < len(group):
        return str(ex)
    return f"{owner_label(group[owner].owner)}: {ex}"


def _bake_group(ok, group, method, step, keep_spins, timing):
    """The bake samples of every owner of `group` (one representation and order) into their
    _BakeRead, in one native call. With timing KEYS the original curves are evaluated where
    the bake samples them: their easing sets the pace."""
    offsets = _offsets([len(read.union.frames) for read in group])
    key_times = np.concatenate([read.union.frames for read in group])
    stepped = np.concatenate([read.union.stepped for read in group])
    start = np.array([read.start for read in group])
    end = np.array([read.end for read in group])
    try:
        curve_values = None
        if timing == "KEYS":
            at = ok.bake_sample_times(key_times, step, start, end, stepped, offsets=offsets)
            curve_values = np.concatenate(
                [
                    to_native(
                        read.channels.mode,
                        fcurves.evaluate_channels(
                            read.channels, at.times[at.offsets[j] : at.offsets[j + 1]]
                        ),
                    )
                    for j, read in enumerate(group)
                ]
            )
        result = ok.bake_rotation(
            key_times,
            np.concatenate([read.keyed for read in group]),
            representation=group[0].rep,
            order=group[0].order,
            method=method,
            step=step,
            start=start,
            end=end,
            stepped=stepped,
            keep_spins=keep_spins,
            curve_values=curve_values,
            offsets=offsets,
        )
    except ValueError as ex:
        raise ValueError(_group_error(ex, group)) from None
    return result


def _keep_samples(group, result):
    """The samples of the batched bake `result` each owner of `group` keeps, as views into
    its _BakeRead: the CONSTANT ones, the range ends and those `_clear_of_keys` of the owner's
    union key frames. One pass over all owners' samples; the same flags as `_clear_of_keys`
    of each owner alone (the same numbers compared the same way)."""
    times, offsets = result.times, result.offsets
    counts = np.diff(offsets)
    owner_of = np.repeat(np.arange(len(group)), counts)
    key_counts = np.array([len(read.union.frames) for read in group])
    key_offsets = _offsets(key_counts)
    keys = np.concatenate([read.union.frames for read in group])
    at = np.empty(len(times), dtype=np.int64)
    for j, read in enumerate(group):
        at[offsets[j] : offsets[j + 1]] = np.searchsorted(
            read.union.frames, times[offsets[j] : offsets[j + 1]]
        )
    m = key_counts[owner_of]
    at = np.minimum(np.maximum(at, 1), np.maximum(m - 1, 1)) + key_offsets[:-1][owner_of]
    at = np.minimum(at, len(keys) - 1)  # owners of one key: any valid row, flagged below
    gap = np.minimum(np.abs(times - keys[at - 1]), np.abs(times - keys[at]))
    clear = (gap == 0.0) | (gap >= fcurves.KEY_MERGE_FRAMES) | (m < 2)
    start = np.array([read.start for read in group])[owner_of]
    end = np.array([read.end for read in group])[owner_of]
    keep = result.constant | (times == start) | (times == end) | clear
    kept = np.concatenate([[0], np.cumsum(keep)])[offsets]
    times, values, constant = times[keep], result.values[keep], result.constant[keep]
    for j, read in enumerate(group):
        rows = slice(kept[j], kept[j + 1])
        read.times, read.values, read.constant = times[rows], values[rows], constant[rows]


def _fit_group(ok, group, original_keys, tolerance):
    """The fewest BEZIER keys within `tolerance` (radians) of every owner's samples, into its
    _BakeRead, in one native call; returns the largest error in degrees. The original key
    frames `original_keys` keeps and the range ends stay keys; no two keys are closer than
    fcurves.KEY_MERGE_FRAMES unless both are required."""
    required = [
        _at_times(
            read.times,
            np.concatenate([required_keys(read.union, original_keys), [read.start, read.end]]),
        )
        for read in group
    ]
    try:
        fit = ok.fit_keys(
            np.concatenate([read.times for read in group]),
            np.concatenate([read.values for read in group]),
            group[0].rep,
            group[0].order,
            tolerance,
            required=np.concatenate(required),
            constant=np.concatenate([read.constant for read in group]),
            min_spacing=fcurves.KEY_MERGE_FRAMES,
            offsets=_offsets([len(read.times) for read in group]),
        )
    except ValueError as ex:
        raise ValueError(_group_error(ex, group)) from None
    codes = np.where(
        fit.constant, fcurves.INTERPOLATION["CONSTANT"], fcurves.INTERPOLATION["BEZIER"]
    )
    for j, read in enumerate(group):
        rows = slice(fit.offsets[j], fit.offsets[j + 1])
        read.times, read.values, read.modes = fit.times[rows], fit.values[rows], codes[rows]
        read.handles = (fit.handle_left[rows], fit.handle_right[rows])
    return float(np.degrees(np.max(fit.max_error)))


def _group_buffers(group):
    """The LINEAR/CONSTANT samples of every owner of `group` with no original key outside its
    range as write buffers (`read.buffers`), made in one pass over the group's samples: the
    buffers `fcurves.channel_buffers` makes of each owner alone (the same float32 numbers, its
    checks done on all owners at once). Where a check fails no owner gets them, so that each
    owner's own `channel_buffers` call raises its error."""
    counts = np.array([len(read.times) for read in group])
    if not counts.all():
        return
    offsets = _offsets(counts)
    times = np.concatenate([read.times for read in group])
    values = np.concatenate([read.values for read in group])
    if not (np.isfinite(times).all() and np.isfinite(values).all()):
        return
    increasing = np.diff(times) > 0
    increasing[offsets[1:-1] - 1] = True  # the steps from one owner to the next
    if not increasing.all():
        return
    values = from_native(group[0].channels.mode, values)
    modes = np.full(len(times), fcurves.INTERPOLATION["LINEAR"], dtype=np.int32)
    modes[np.concatenate([read.constant for read in group])] = fcurves.INTERPOLATION["CONSTANT"]
    co = np.empty((values.shape[1], len(times), 2), dtype=np.float32)
    co[:, :, 0] = times
    co[:, :, 1] = values.T
    for j, read in enumerate(group):
        frames = read.union.frames
        if read.start <= frames[0] and frames[-1] <= read.end:  # no key outside the range
            rows = slice(offsets[j], offsets[j + 1])
            read.buffers = [(channel[rows].ravel(), modes[rows]) for channel in co]


def _bake_plan(read, summary):
    """The _Plan writing one owner's baked keys (its original keys outside the range kept);
    counts the original keys it removes."""
    channels, times = read.channels, read.times
    if read.buffers is not None:
        summary.keys_removed += _removed_keys(read.union, times, read.start, read.end)
        return _Plan(read.owner, channels, [], [], [], [], read.buffers)
    values = from_native(channels.mode, read.values)
    left = right = None
    if read.handles is not None:
        left, right = (from_native(channels.mode, h) for h in read.handles)
        modes = read.modes
    else:
        modes = np.full(len(times), fcurves.INTERPOLATION["LINEAR"], dtype=np.int32)
        modes[read.constant] = fcurves.INTERPOLATION["CONSTANT"]
    frames = read.union.frames
    plan = _Plan(read.owner, channels, [], [], [], [])
    handles = [None if left is None else (left[:, i], right[:, i]) for i in range(channels.count)]
    if read.start <= frames[0] and frames[-1] <= read.end:  # no key outside the range
        merged = [(times, values[:, i], modes, h) for i, h in enumerate(handles)]
    else:
        merged = [
            _keep_outside(curve, read.start, read.end, times, values[:, i], modes, h, keys)
            for i, (curve, keys, h) in enumerate(
                zip(read.curves, read.all_keys, handles, strict=True)
            )
        ]
    summary.keys_removed += _removed_keys(read.union, times, read.start, read.end)
    label = f"{owner_label(read.owner)}: {channels.data_path}"
    if all(f is times for f, _, _, _ in merged):
        # The plan keeps only the foreach_set buffers (checked now, before anything is
        # written; float32 like Blender's keys), not the float64 samples. With no original
        # keys outside the range (the usual case) every channel has the baked frames, and one
        # call makes the buffers of all of them.
        plan.buffers = fcurves.channel_buffers(
            times, values, modes, label, None if left is None else (left, right)
        )
    elif left is not None:
        for f, v, m, h in merged:
            plan.frames.append(f)
            plan.values.append(v)
            plan.interpolation.append(m)
            plan.handles.append(h)
    else:
        plan.buffers = [
            fcurves.key_buffers(f, v, m, f"{label}[{i}]") for i, (f, v, m, _) in enumerate(merged)
        ]
    return plan


# A bake that keeps the original writes into "<original> (orientkit)" (fcurves.new_action), a
# copy of the original action whose custom property ORIGINAL_PROPERTY points at the original.
# A rebake of an ID whose assigned action is such a bake reads the original again
# (`reading_originals`) and replaces the earlier bake (`write_plans`, `remove_replaced_bakes`),
# so each ID keeps one bake and one original.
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


def write_plans(plans, summary, keep_original, progress=None):
    """Write planned keys. keep_original: each owner's ID gets one new action before its first
    write, "<original> (orientkit)", a copy of its original action (which keeps a fake user);
    where the assigned action is an earlier bake, the copy is made from that bake's original
    and replaces the earlier bake (see `remove_replaced_bakes`)."""
    copied = set()
    # The F-curve container of the ID of the plans just written: consecutive plans of one ID
    # (the pose bones of an armature) find it once, after the ID's action is made.
    last_key = container = None
    for n, plan in enumerate(plans):
        id_ = plan.channels.id
        key = id_.name_full
        if keep_original and key not in copied:
            current = fcurves.assigned_action(id_)
            original = bake_original(current)
            earlier = None
            if original is not None:
                earlier = (current, current.name)  # the new bake's name may take its name
                fcurves.assign_action(id_.animation_data, original)
                current = original
            bake = fcurves.new_action(id_, copy=True)
            bake[ORIGINAL_PROPERTY] = current
            if earlier is not None:
                summary.replaced.append((*earlier, bake))
            copied.add(key)
            last_key = None
        if key != last_key:
            action = fcurves.assigned_action(id_)
            if action is not None and action.name not in summary.actions:
                summary.actions.append(action.name)
            container = fcurves.fcurve_container(id_, create=True)
            last_key = key if action is not None else None
        curves = fcurves.ensure_fcurves(plan.channels, container)
        if plan.buffers is not None:
            for curve, buffers in zip(curves, plan.buffers, strict=True):
                fcurves.write_keys(curve, buffers=buffers)
                summary.keys_written += len(buffers[1])
        else:
            handles = plan.handles or [None] * len(curves)
            for curve, f, v, m, h in zip(
                curves, plan.frames, plan.values, plan.interpolation, handles, strict=True
            ):
                fcurves.write_keys(curve, f, v, m, h)
                summary.keys_written += len(f)
        summary.mark_done(plan.owner)
        if progress is not None:
            progress(n + 1)
    return summary


def remove_replaced_bakes(summary):
    """After a successful rebake: remove each earlier bake it replaced (unless something else
    still uses it, an NLA strip or a fake user) and give the new bake the earlier one's name."""
    for old, old_name, new in summary.replaced:
        if old.users > 0:
            continue
        bpy.data.actions.remove(old)
        written = new.name
        new.name = old_name
        summary.actions = [new.name if name == written else name for name in summary.actions]
    summary.replaced = []


def plan_clean_quaternions(ok, owners, summary=None, continuous=True):
    """Normalized (and with `continuous`, sign-continuous) quaternion keys at every keyed frame
    of each quaternion owner, keeping each frame's interpolation. With `continuous` the summary
    counts the sign flips fixed: consecutive keys with a negative dot product, over all owners."""
    summary = summary or Summary("clean_quaternions")
    if continuous and summary.sign_flips_fixed is None:
        summary.sign_flips_fixed = 0
    plans = []
    for owner in owners:
        if owner.rotation_mode != "QUATERNION":
            summary.skipped.append(f"{owner_label(owner)}: rotation mode is {owner.rotation_mode}")
            continue
        found = _readable(owner, summary)
        if found is None:
            continue
        channels, curves = found
        union = _union_keys(_read_all(curves))
        frames = union.frames
        values = fcurves.evaluate_channels(channels, frames)
        try:
            clean = ok.quat_normalize(values)
            if continuous:
                summary.sign_flips_fixed += sign_flips(clean)
                clean = ok.quat_make_continuous(clean)
        except ValueError as ex:
            raise ValueError(f"{owner_label(owner)}: {ex}") from None
        modes = union.interpolation
        plans.append(_Plan(owner, channels, [frames] * 4, list(clean.T), [modes] * 4))
    return plans, summary


def plan_convert_rotation_mode(ok, owners, mode, summary=None, tolerance=0.0):
    """Each owner's keyed rotation resampled in `mode`, same orientation, continuous values.

    tolerance 0: LINEAR keys at every frame of the keyed range and every key frame. tolerance
    > 0 (degrees): the fewest BEZIER keys within the tolerance of the original motion at every
    time: for keys an animator set (sparse; original key frames kept) the motion Blender plays,
    sampled every 1/SUBFRAMES frame; for dense keys (`dense_keys`: motion capture, whose
    per-channel in-betweens nobody keyed) the shortest path between the keys, as bake_rotation
    takes it (only the range ends and stepped segments' ends stay keys). Segments the original
    keys hold (CONSTANT) stay stepped. Owners without keys only change mode (Blender converts the
    current value). Quaternion keys with sign flips (see `sign_flips`) are converted as Blender
    plays them, the long way round, with a warning in the summary, except dense keys with a
    tolerance, which take the shortest path."""
    summary = summary or Summary("convert_rotation_mode")
    if tolerance > 0.0:
        summary.measures.setdefault("max_error_deg", 0.0)
    plans = []
    for owner in owners:
        channels = fcurves.rotation_channels(owner)
        curves = fcurves.find_fcurves(channels)
        if all(curve is None for curve in curves):
            plans.append(_Plan(owner, channels, [], [], []))
            continue
        reason = fcurves.skip_reason(channels)
        if reason is not None:
            summary.skipped.append(reason)
            continue
        all_keys = _read_all(curves)
        union = _union_keys(all_keys)
        keyed, stepped = union.frames, union.stepped
        samples_only = tolerance > 0.0 and dense_keys(keyed)
        if channels.mode == "QUATERNION" and not samples_only:
            flips = sign_flips(_keyed_values(channels, curves, all_keys, keyed))
            if flips:
                summary.warnings.append(
                    f"{flips} sign flips in the quaternion keys of '{owner_label(owner)}': "
                    "Blender plays the long way between them, and the conversion keeps that "
                    "motion; run Clean Quaternions first"
                )
        if samples_only:
            frames = keyed
        else:
            spacing = 1.0 / SUBFRAMES if tolerance > 0.0 else 1.0
            grid = np.arange(np.ceil(keyed[0]), np.floor(keyed[-1]) + spacing / 2, spacing)
            frames = np.union1d(grid, keyed)
            frames = frames[_clear_of_keys(frames, keyed)]
        # A sample inside (or starting) a held segment holds: CONSTANT.
        segment = np.clip(np.searchsorted(keyed, frames, side="right") - 1, 0, len(keyed) - 1)
        held = np.zeros(len(frames), dtype=bool)
        if len(stepped):
            held = (segment < len(stepped)) & stepped[np.minimum(segment, len(stepped) - 1)]
        values = fcurves.evaluate_channels(channels, frames)
        src, src_order, _ = representation(channels.mode)
        dst, dst_order, _ = representation(mode)
        try:
            out = ok.convert_rotation(
                to_native(channels.mode, values), src, dst, src_order, dst_order
            )
        except ValueError as ex:
            raise ValueError(f"{owner_label(owner)}: {ex}") from None
        target = fcurves.rotation_channels(owner, mode)
        n = target.count
        if tolerance > 0.0:
            on_key = _at_times(frames, keyed)
            kept = _at_times(frames, required_keys(union, "RELEASE")) if samples_only else on_key
            frames, out, modes, left, right, error = _fit(
                ok,
                frames,
                out,
                held & on_key,
                kept,
                dst,
                dst_order,
                tolerance,
                owner_label(owner),
            )
            summary.measures["max_error_deg"] = max(summary.measures["max_error_deg"], error)
            left, right = from_native(mode, left), from_native(mode, right)
            handles = [(left[:, i], right[:, i]) for i in range(n)]
        else:
            codes = fcurves.INTERPOLATION
            modes = np.where(held, codes["CONSTANT"], codes["LINEAR"])
            handles = None
        out = from_native(mode, out)
        plans.append(_Plan(owner, target, [frames] * n, list(out.T), [modes] * n, handles))
    return plans, summary


def write_conversions(plans, mode, summary):
    """Switch each owner to `mode`, replacing its old rotation F-curves by the planned ones."""
    for plan in plans:
        old = fcurves.rotation_channels(plan.owner)
        if plan.frames:
            if old.prop != plan.channels.prop:
                fcurves.remove_fcurves(old)
            curves = fcurves.ensure_fcurves(plan.channels)
            handles = plan.handles or [None] * len(curves)
            for curve, f, v, m, h in zip(
                curves, plan.frames, plan.values, plan.interpolation, handles, strict=True
            ):
                fcurves.write_keys(curve, f, v, m, h)
                summary.keys_written += len(f)
        plan.owner.rotation_mode = mode
        summary.mark_done(plan.owner)
    return summary


# Orthonormality error (max |MᵀM − I| of the column-normalized 3×3 part) up to which a matrix
# needs no repair: Blender stores matrices in float32, whose rounding alone leaves up to ~1e-7.
ORTHONORMAL_ERROR = 1e-6

# Column lengths within this of 1 are drift that orthonormalize resets (larger ones are an
# intended scale, kept): the default of the operator and the command line (jobs).
DEFAULT_SCALE_TOLERANCE = 0.01


def matrix_property(value):
    """The matrix a custom property value holds, as a float64 (3, 3) or (4, 4) array, or None.

    Assigning a mathutils.Matrix to a custom property stores its rows as a list of arrays up to
    Blender 4.x, and one flat array of its 9 or 16 values, column by column, from 5.0. A flat
    array of 16 values counts as a matrix only with the last row (0, 0, 0, 1) such an
    assignment gives an affine matrix."""
    if isinstance(value, list):
        if len(value) not in (3, 4):
            return None
        try:
            matrix = np.array([list(row) for row in value], dtype=np.float64)
        except (TypeError, ValueError):
            return None
        if matrix.shape != (len(value), len(value)):
            return None
    elif getattr(value, "typecode", None) in ("f", "d") and len(value) in (9, 16):
        n = 3 if len(value) == 9 else 4
        matrix = np.array(value[:], dtype=np.float64).reshape(n, n).T
        if n == 4 and not np.array_equal(matrix[3], [0.0, 0.0, 0.0, 1.0]):
            return None
    else:
        return None
    return matrix if np.all(np.isfinite(matrix)) else None


def matrix_properties(owner):
    """Names of the owner's custom properties holding a 3×3 or 4×4 matrix (`matrix_property`)."""
    return [name for name in owner.keys() if matrix_property(owner[name]) is not None]


def orthonormalize_owners(
    ok,
    owners,
    method="NEAREST",
    keep_scale=True,
    summary=None,
    scale_tolerance=None,
    parent_inverse=False,
    custom_matrices=False,
):
    """Repair the 3×3 part of each owner's matrix_basis, and with `parent_inverse` the
    matrix_parent_inverse of objects, with `custom_matrices` their matrix custom properties
    (see `matrix_properties`; translation kept). With `scale_tolerance` column lengths within it
    of 1 are drift and reset to 1, larger ones kept (the parent inverse and custom matrices
    always keep their intended scale; `keep_scale` is matrix_basis's). Only matrices that need a
    repair (orthonormality error above ORTHONORMAL_ERROR or a scale reset) are written. The
    worst error before and after goes into the summary, and how many matrices of each kind
    were repaired."""
    summary = summary or Summary("orthonormalize")
    editable = []
    for owner in owners:
        if fcurves.is_linked_or_override(owner.id_data):
            summary.skipped.append(f"{owner_label(owner)}: linked or library-override data")
        else:
            editable.append(owner)
    if not editable:
        return [], summary
    checked = {}
    for owner in editable:
        kind = "bone" if isinstance(owner, bpy.types.PoseBone) else "object"
        checked[kind] = checked.get(kind, 0) + 1
    summary.repairs["checked"] = _count_owners(checked)
    targets = [(owner, "matrix_basis", None) for owner in editable]
    extra = []
    for owner in editable:
        if parent_inverse and isinstance(owner, bpy.types.Object):
            extra.append((owner, "matrix_parent_inverse", None))
        if custom_matrices:
            extra += [
                (owner, "custom", name)
                for name in matrix_properties(owner)
                if _repairable(ok, matrix_property(owner[name]), method)
            ]
    pairs = []
    before_all, after_all = [0.0], [0.0]
    for group, keep in ((targets, keep_scale), (extra, True)):
        if not group:
            continue
        matrices = [_read_matrix(owner, kind, name) for owner, kind, name in group]
        full = np.array([np.eye(4) if m.shape == (3, 3) else m for m in matrices])
        for i, m in enumerate(matrices):
            if m.shape == (3, 3):
                full[i, :3, :3] = m
        try:
            result = ok.orthonormalize_scaled(
                full[:, :3, :3],
                method.lower(),
                keep_scale=keep,
                **({} if scale_tolerance is None else {"scale_tolerance": scale_tolerance}),
            )
        except ValueError as ex:
            raise ValueError(_owner_error(ex, [owner for owner, _, _ in group])) from None
        repaired, before, after = result.matrices, result.error_before, result.error_after
        reset = result.columns_reset
        drift, kept = _scale_counts(ok, full[:, :3, :3], method.lower(), reset, keep)
        for i, (owner, kind, name) in enumerate(group):
            needs = before[i] > ORTHONORMAL_ERROR or drift[i] > 0
            if kind == "matrix_basis":
                # Without a scale tolerance every owner's basis is written;
                # a quaternion off unit length is drift its matrix does not show.
                needs = needs or scale_tolerance is None or _off_unit(owner)
            if kept[i]:
                summary.repairs["scale_kept"] = summary.repairs.get("scale_kept", 0) + 1
            if not needs:
                continue
            before_all.append(float(before[i]))
            after_all.append(float(after[i]))
            if drift[i]:
                summary.repairs["scale_reset"] = summary.repairs.get("scale_reset", 0) + 1
            out = full[i].copy()
            out[:3, :3] = repaired[i]
            pairs.append((owner, kind, name, out if matrices[i].shape == (4, 4) else out[:3, :3]))
    summary.measures["error_before"] = max(before_all)
    summary.measures["error_after"] = max(after_all)
    return pairs, summary


def _repairable(ok, matrix, method):
    """Whether the 3×3 part of a custom property's matrix has a repair (no zero or parallel
    columns): a property that holds other numbers is left alone."""
    try:
        ok.orthonormalize_scaled(matrix[:3, :3], method.lower())
    except ValueError:
        return False
    return True


def _off_unit(owner):
    """True for a quaternion owner whose rotation_quaternion is not of unit length (writing its
    matrix_basis makes it so)."""
    if owner.rotation_mode != "QUATERNION":
        return False
    return abs(owner.rotation_quaternion.magnitude - 1.0) > ORTHONORMAL_ERROR


def _read_matrix(owner, kind, name):
    if kind == "custom":
        return matrix_property(owner[name])
    return np.array(getattr(owner, kind), dtype=np.float64)


def _scale_counts(ok, matrices, method, reset, keep_scale):
    """Per matrix: how many columns the repair resets to length 1 beyond float32 rounding
    (ORTHONORMAL_ERROR), and how many keep an intended scale, by the native module's own
    decomposition: `reset` counts the columns within the scale tolerance, an infinite tolerance
    every column off 1. Without keep_scale every length becomes 1 and none is kept."""
    off = ok.orthonormalize_scaled(matrices, method, scale_tolerance=np.inf).columns_reset
    rounding = ok.orthonormalize_scaled(
        matrices, method, scale_tolerance=ORTHONORMAL_ERROR
    ).columns_reset
    if not keep_scale:
        return off - rounding, np.zeros(len(off), dtype=int)
    return np.maximum(reset - rounding, 0), off - reset


def _owner_error(ex, owners):
    """A native batch error over `owners` as the user reads it: the owner at the error's first
    offending index (the InputError's `index`, one matrix per owner) leads the message."""
    index = getattr(ex, "index", None)
    if index is None or index >= len(owners):
        return f"{ex} (owners: {[owner_label(o) for o in owners]})"
    return f"{owner_label(owners[index])}: {ex}"


def write_matrices(pairs, summary):
    """Write the repaired matrices of `orthonormalize_owners` and count them by kind."""
    from mathutils import Matrix

    for owner, kind, name, matrix in pairs:
        value = Matrix(matrix.tolist())
        if kind == "custom":
            owner[name] = value
        else:
            setattr(owner, kind, value)
        summary.repairs["matrices"] = summary.repairs.get("matrices", 0) + 1
        summary.repairs[kind] = summary.repairs.get(kind, 0) + 1
        summary.mark_done(owner)
    return summary
