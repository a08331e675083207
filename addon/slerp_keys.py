"""Slerp Keys, one shot: the animator's own quaternion keys edited in place so that Blender's
playback of them is slerp (orientkit_native.slerp_keys does the mathematics).

Blender interpolates each quaternion channel on its own. For every selected quaternion owner this
job
- keys the channels missing at a frame where another of the four is keyed (the value the channel
  plays there now: on curves this job made already, the slerp of its neighbouring keys);
- negates keys whose dot product with the key before is negative (the same rotation), except
  across LINEAR (and other non-Bezier) segments, which keep their keys' relative sign and so
  their path;
- writes FREE handles on every BEZIER segment, at a third of the segment in time with slerp's end
  slopes, lengthened by the arc: each channel is then the cubic whose normalization stays on
  slerp's great circle (0.08° of speed error at most up to 179.9° between keys). CONSTANT and
  LINEAR segments keep their handles; where the error of a segment is above the tolerance, the
  fewest GENERATED keys (JITTER where Blender has no GENERATED key type) split it.
Key frames, values (up to sign, not normalized: Blender plays any length the same) and types stay
the animator's. The result is plain F-curve data that plays the same without the add-on.

Euler and axis-angle owners are fitted instead (slerp_fit): their keys plus the fewest GENERATED
keys, each channel a Bezier curve within the tolerance of the slerp between their keys'
orientations at every time (the bake's adaptive path, native fit_keys' bound).

Quaternion owners are skipped, with a reason, when they cannot be edited (fcurves.skip_reason),
key only some of the four channels, have F-curve modifiers other than Cycles, or whose channels
differ in interpolation at a key. Zero or non-finite key values raise ValueError while planning:
nothing is written.
"""

import math
from dataclasses import dataclass

import numpy as np

from . import bake, fcurves, keys, slerp_fit
from .fcurves import owner_label
from .native import orientkit_native
from .options import TOLERANCE, Plan, check, option
from .slerp_fit import GENERATED_TYPE
from .summary import Summary, plural

_BEZIER = keys.INTERPOLATION["BEZIER"]
_CONSTANT = keys.INTERPOLATION["CONSTANT"]
_CHANNELS = "WXYZ"


@dataclass
class SlerpSummary(Summary):
    """What slerp_keys did: also the segments made slerp, the keys it added and the signs fixed."""

    job: str = "slerp_keys"
    segments: int = 0  # BEZIER segments now playing slerp
    keys_added: int = 0  # GENERATED keys inserted (per owner, not per channel)
    fitted: int = 0  # owners fitted by the bake's path (Euler, axis-angle; any by another method)
    channel_keys: int = 0  # missing channel keys keyed
    sign_flips_fixed: int = 0
    method: str = "SLERP"  # what the keys play (SlerpKeysOptions.method)

    nothing = "No quaternion keys made to play slerp"

    def changed(self, owners):
        counts = [plural(self.segments, "segment")]
        if self.keys_added:
            counts.append(f"{plural(self.keys_added, GENERATED_TYPE.title() + ' key')} added")
        if self.channel_keys:
            counts.append(f"{plural(self.channel_keys, 'missing channel key')} keyed")
        if self.sign_flips_fixed:
            counts.append(f"{plural(self.sign_flips_fixed, 'sign flip')} fixed")
        kind = "rotation" if self.fitted else "quaternion"
        method = self.method.lower()
        return f"Made the {kind} keys of {owners} play {method} ({', '.join(counts)})"

    def counts(self):
        return {
            name: getattr(self, name)
            for name in ("segments", "keys_added", "channel_keys", "sign_flips_fixed")
        }


@dataclass
class _OwnerPlan:
    owner: object
    curves: list  # the four F-curves, W X Y Z
    result: object  # orientkit_native.SlerpKeysResult
    keyed: list  # per channel: (n_c,) output index of each of its keys, in its key order
    handles: list  # per channel: (left, right) (n_c, 2) as read
    modes: np.ndarray  # (N, 4) interpolation per output key and channel


def _readable(owner, summary, states, quaternion_only=True):
    """The owner's four quaternion F-curves, or None with a skip reason; _FIT for an Euler or
    axis-angle owner where `quaternion_only` is False (the bake's planning reads those)."""
    label = owner_label(owner)
    if owner.rotation_mode != "QUATERNION":
        if not quaternion_only:
            return _FIT
        summary.skipped.append(f"{label}: rotation mode {owner.rotation_mode}")
        return None
    channels = fcurves.rotation_channels(owner)
    key = channels.id.name_full
    if key not in states:
        states[key] = fcurves.IdState(channels.id)
    state = states[key]
    curves = fcurves.find_fcurves(channels, state.collection)
    reason = fcurves.skip_reason(channels, curves, state)
    if reason is not None:
        summary.skipped.append(reason)
        return None
    keyed = [c is not None and len(c.keyframe_points) > 0 for c in curves]
    if not any(keyed):
        summary.skipped.append(f"{label}: no rotation keys")
        return None
    if not all(keyed):
        names = ", ".join(_CHANNELS[i] for i, k in enumerate(keyed) if k)
        summary.skipped.append(
            f"{label}: only {names} of the quaternion channels keyed; key all four"
        )
        return None
    modifiers = sorted({m.type for c in curves for m in c.modifiers} - {"CYCLES"})
    if modifiers:
        summary.skipped.append(
            f"{label}: rotation_quaternion has F-curve modifiers ({', '.join(modifiers)}), "
            "which would change what the keys play"
        )
        return None
    return curves


def _plan_owner(owner, curves, tolerance, summary, span=None):
    label = owner_label(owner)
    read = [keys.read_keys(c) for c in curves]
    frames = np.unique(np.concatenate([k.frames for k in read]))
    m = len(frames)
    values = np.empty((m, 4))
    modes = np.empty((m, 4), dtype=keys.INTERPOLATION_DTYPE)
    at = []
    missing = 0
    for c, (curve, k) in enumerate(zip(curves, read, strict=True)):
        pos = np.searchsorted(frames, k.frames)
        at.append(pos)
        values[pos, c] = k.values
        have = np.zeros(m, dtype=bool)
        have[pos] = True
        for i in np.flatnonzero(~have):
            values[i, c] = curve.evaluate(frames[i])
            missing += 1
        # A missing key takes the interpolation of the segment it splits (before the
        # channel's first key: the first key's).
        before = np.maximum(np.searchsorted(k.frames, frames, side="right") - 1, 0)
        modes[:, c] = k.interpolation[before]
    lo, hi = 0, m  # the keys this job changes: those within the span
    if span is not None:
        lo = int(np.searchsorted(frames, span[0], side="left"))
        hi = int(np.searchsorted(frames, span[1], side="right"))
        if hi - lo < 2:
            summary.skipped.append(
                f"{label}: fewer than two rotation keys from frame {span[0]:g} to {span[1]:g}"
            )
            return None
    mixed = lo + np.flatnonzero((modes[lo : hi - 1] != modes[lo : hi - 1, :1]).any(axis=1))
    if len(mixed):
        i = mixed[0]
        kinds = ", ".join(sorted({_mode_name(code) for code in modes[i]}))
        summary.skipped.append(
            f"{label}: the quaternion channels differ in interpolation ({kinds}) at frame "
            f"{frames[i]:g}; give all four the same"
        )
        return None
    segment = modes[lo:hi, 0]
    try:
        result = orientkit_native.slerp_keys(
            frames[lo:hi],
            values[lo:hi],
            slerp=segment == _BEZIER,
            keep_sign=(segment != _BEZIER) & (segment != _CONSTANT),
            tolerance=tolerance,
            min_spacing=keys.KEY_MERGE_FRAMES,
        )
    except ValueError as ex:
        raise ValueError(f"{label}: {ex}") from None
    if (lo, hi) != (0, m):
        result = _Spanned(result, frames, values, lo, hi)
    union_out = np.flatnonzero(result.source >= 0)
    # Inserted keys are BEZIER; a channel's own keys keep their interpolation (the last one's
    # too, which no segment uses).
    out_modes = np.full((len(result.times), 4), _BEZIER, dtype=keys.INTERPOLATION_DTYPE)
    out_modes[union_out] = modes
    for c, (pos, k) in enumerate(zip(at, read, strict=True)):
        out_modes[union_out[pos], c] = k.interpolation
    summary.segments += int(np.count_nonzero(segment[:-1] == _BEZIER))
    summary.keys_added += int(np.count_nonzero(result.source < 0))
    summary.channel_keys += missing
    summary.sign_flips_fixed += int(np.count_nonzero(result.flipped))
    if len(result.segment_error):
        error = math.degrees(float(result.segment_error.max()))
        summary.measures["max_error_deg"] = max(summary.measures.get("max_error_deg", 0.0), error)
    handles = [keys.read_handles(c) for c in curves]
    keyed = [union_out[pos] for pos in at]
    return _OwnerPlan(owner, curves, result, keyed, handles, out_modes)


class _Spanned:
    """A slerp_keys result over the union keys lo..hi-1 extended to all m union keys: those
    outside keep their frames and values, are never flipped and own no handle side (so they
    keep theirs, `_write_channel`). The span's first key's left side and its last key's right
    side (where a key lies beyond) are pinned: FREE where they are, so that no automatic handle
    recalculation changes the segments outside the span."""

    def __init__(self, result, frames, values, lo, hi):
        m = len(frames)

        def around(inner, before, after):
            return np.concatenate([before, inner, after])

        def rows(inner):
            inner = np.asarray(inner)
            pad = [(lo, m - hi)] + [(0, 0)] * (inner.ndim - 1)
            return np.pad(inner, pad)

        self.times = around(result.times, frames[:lo], frames[hi:])
        self.values = around(result.values, values[:lo], values[hi:])
        self.handle_left, self.handle_right = rows(result.handle_left), rows(result.handle_right)
        self.free_left, self.free_right = rows(result.free_left), rows(result.free_right)
        source = np.where(result.source >= 0, result.source + lo, -1)
        self.source = around(source, np.arange(lo), np.arange(hi, m))
        self.flipped = rows(result.flipped)
        self.segment_error = result.segment_error
        n = len(self.times)
        self.pin_left, self.pin_right = np.zeros(n, dtype=bool), np.zeros(n, dtype=bool)
        last = lo + len(result.times) - 1
        self.pin_left[lo], self.pin_right[last] = lo > 0, hi < m
        # Those sides belong to the segments outside: never the native result's.
        self.free_left[self.pin_left] = self.free_right[self.pin_right] = False


def _mode_name(code):
    return next(name for name, value in keys.INTERPOLATION.items() if value == code).title()


_FIT = object()  # _readable's answer for an owner whose keys the bake's fit makes play slerp


def plan_slerp_keys(
    owners, tolerance, summary, quaternion_only=False, span=None, left_out=None, method="SLERP"
):
    """Read and compute every owner (nothing written); ValueError names the owner of bad keys.

    Quaternion owners get slerp handles (above). Euler and axis-angle owners (unless
    `quaternion_only`) are fitted by the bake's adaptive path: the slerp between their keys'
    orientations sampled every quarter frame, fitted with native fit_keys (its bound at every
    time within `tolerance`; the keyed turn between keys, more than half a turn kept as the
    bake's Keep Spins keeps it) keeping every key they have as a key, plus the fewest others,
    which are written with the GENERATED key type; their keys keep frames, values (the bake
    keeps keyed values) and key types. Tolerance 0 skips them (a fit needs a bound).

    span: (first, last) frame, or None (every key): only the keys from first to last and the
    segments between them change; every key outside keeps its frame, value, handles and type
    (an owner with fewer than two keys in the span is skipped with a reason).

    left_out: as bake.plan_bake's, for the fitted owners (Live's GENERATED keys, read as absent).

    method: one of the bake's production methods (bake.PRODUCTION_METHODS). Any other than
    SLERP fits every owner, quaternion ones too, to that method's motion through the keys (the
    bake's path as for Euler owners above); `quaternion_only` then skips the others."""
    states = {}
    plans = []
    to_fit = []
    for owner in owners:
        if method != "SLERP" and (owner.rotation_mode == "QUATERNION" or not quaternion_only):
            to_fit.append(owner)
            continue
        curves = _readable(owner, summary, states, quaternion_only)
        if curves is None:
            continue
        if curves is _FIT:
            to_fit.append(owner)
            continue
        plan = _plan_owner(owner, curves, tolerance, summary, span)
        if plan is not None:
            plans.append(plan)
    if to_fit:
        fit = slerp_fit.plan_fit(to_fit, tolerance, summary, states, span, left_out, method)
        if fit is not None:
            plans.append(fit)
    return plans


def planned_owners(plans):
    """The owners of plan_slerp_keys' plans, in plan order."""
    out = []
    for plan in plans:
        if isinstance(plan, slerp_fit.FitPlan):
            out.extend(p.owner for p in plan.plans)
        else:
            out.append(plan.owner)
    return out


def write_slerp_keys(plans, summary, progress=None):
    n = 0
    for plan in plans:
        if isinstance(plan, slerp_fit.FitPlan):
            slerp_fit.write_fit(plan, summary)
            n += len(plan.plans)
            if progress is not None:
                progress(n)
            continue
        for c, curve in enumerate(plan.curves):
            _write_channel(curve, plan, c)
        summary.keys_written += len(plan.result.times) * 4
        summary.mark_done(plan.owner)
        n += 1
        if progress is not None:
            progress(n)
    return summary


def _write_channel(curve, plan, c):
    """Write channel c's keys in place: the existing keys keep their order until
    `fcurve.update()` sorts in the added ones, which carry their handles with them."""
    r = plan.result
    n = len(r.times)
    old = plan.keyed[c]
    new = np.setdiff1d(np.arange(n), old)
    order = np.concatenate([old, new])  # output index of each point, in point order

    left = r.handle_left[:, c, :].copy()
    right = r.handle_right[:, c, :].copy()
    # The sides orientkit does not own keep what they had (a negated key: negated handles).
    sign = np.ones(n)
    source = r.source
    sign[source >= 0] = np.where(r.flipped[source[source >= 0]], -1.0, 1.0)
    old_left, old_right = plan.handles[c]
    for side, read, free in ((left, old_left, r.free_left), (right, old_right, r.free_right)):
        kept = ~free[old]
        side[old[kept], 0] = read[kept, 0]
        side[old[kept], 1] = read[kept, 1] * sign[old[kept]]

    co = np.column_stack([r.times, r.values[:, c]])
    points = curve.keyframe_points
    if len(new):
        points.add(len(new))
    points.foreach_set("co", co[order].astype(np.float32).ravel())
    points.foreach_set("interpolation", np.ascontiguousarray(plan.modes[order, c]))
    generated = source[order] < 0
    free_left, free_right = r.free_left[order], r.free_right[order]
    if isinstance(r, _Spanned):  # pinned sides: FREE types, their handles as read
        free_left, free_right = free_left | r.pin_left[order], free_right | r.pin_right[order]
    # Handle types key by key (Blender 3.4 ignores foreach_set on them), each read first: a
    # set recalculates the curve's handles, a read does not, and fitted keys are FREE already.
    for i in np.flatnonzero(free_left | free_right | generated).tolist():
        point = points[i]
        if free_left[i] and point.handle_left_type != "FREE":
            point.handle_left_type = "FREE"
        if free_right[i] and point.handle_right_type != "FREE":
            point.handle_right_type = "FREE"
        if generated[i]:
            point.type = GENERATED_TYPE
    points.foreach_set("handle_left", left[order].astype(np.float32).ravel())
    points.foreach_set("handle_right", right[order].astype(np.float32).ravel())
    curve.update()
    stored = keys.read_keys(curve).frames
    if not np.array_equal(stored, r.times.astype(np.float32)):
        raise RuntimeError(f"{curve.data_path}[{curve.array_index}]: keys merged while writing")


@dataclass(frozen=True)
class SlerpKeysOptions:
    """slerp_keys: the quaternion owners' own keys play slerp through their Bezier handles (see
    plan_slerp_keys). An operator only: the command line does not offer it yet. Its
    tolerance in the sidebar is the bake's (the Bake panel's Tolerance)."""

    job = "slerp_keys"
    command = "slerp-keys"
    in_place = True
    summary_class = SlerpSummary
    sidebar, sidebar_prefix = ("tolerance",), ""

    tolerance: float = option(
        math.radians(bake.DEFAULT_TOLERANCE_DEG),
        "Tolerance",
        "Largest angle between what the keys play and slerp at every time: a Bezier segment "
        "further off gets the fewest Generated keys within it (none up to 179 degrees between "
        f"keys at {bake.DEFAULT_TOLERANCE_DEG:g} degrees); 0 adds no key",
        **TOLERANCE,
    )

    method: str = option(
        "SLERP",
        "Method",
        "How the orientation moves from one key to the next: Slerp through Bezier handles "
        "(quaternion keys, no key added up to 179 degrees), or any of the bake's methods fitted "
        "within the tolerance with the fewest Generated keys",
        choices=bake.PRODUCTION_METHODS,
    )

    def __post_init__(self):
        check(self)

    def plan(self, owners, summary=None, span=None):
        """span: (first, last) frame: only the keys from first to last change (the selected keys
        in the animation editors), see plan_slerp_keys."""
        summary = summary or self.summary_class()
        summary.method = self.method
        plans = plan_slerp_keys(owners, self.tolerance, summary, span=span, method=self.method)
        return Plan(summary, lambda progress: write_slerp_keys(plans, summary, progress))
