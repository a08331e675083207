"""convert_rotation_mode: each owner's keyed rotation converted to another rotation mode without
changing the motion."""

import math
from dataclasses import dataclass

import numpy as np

from . import fcurves, keys, sampling
from .native import orientkit_native
from .options import TOLERANCE, Plan, check, fitted, option
from .summary import Summary, plural
from .transaction import ROTATION_STATE


def mode_name(mode):
    """A rotation mode as Blender's interface names it: Quaternion, Axis Angle, XYZ Euler."""
    if mode in fcurves.EULER_MODES:
        return f"{mode} Euler"
    return (mode or "").replace("_", " ").title()


@dataclass
class ConvertSummary(Summary):
    """A conversion's summary: also the rotation mode it wrote."""

    job: str = "convert_rotation_mode"
    mode: str = None

    nothing = "Nothing converted"

    def changed(self, owners):
        text = f"Converted the rotation of {owners} to {mode_name(self.mode)}"
        if self.keys_written:
            text += f" ({plural(self.keys_written, 'key')})"
        return text


# convert_rotation_mode's default tolerance (degrees; ConvertOptions holds it in radians):
# the fewest BEZIER keys within it of the motion Blender plays, as the bake does
# (bake.DEFAULT_TOLERANCE_DEG).
DEFAULT_TOLERANCE_DEG = 0.1
# The share of a conversion's tolerance the check times may depart from what Blender plays
# (sampling.refine_samples); the fit gets the rest, so the two together stay within it.
SOURCE_SHARE = 0.25


@dataclass
class _ConvertRead:
    """One owner's keys as a conversion reads them (RNA work only), then its samples."""

    owner: object
    channels: object  # fcurves.RotationChannels
    curves: list  # per channel: (FCurve-or-None, keys.CurveKeys-or-None, held value)
    union: sampling.UnionKeys
    frames: np.ndarray  # the sample times
    held: np.ndarray  # (S,) samples inside (or starting) a held segment
    samples_only: bool
    flips: bool  # quaternion keys checked for sign flips
    deviation: float = 0.0  # radians: bound of the played motion's angle to the check times' slerp
    values: np.ndarray = None  # (S, C) native layout at `frames`, if the refinement evaluated them


def _held(frames, union):
    """Flags of the sample `frames` inside (or starting) a segment the keys hold: CONSTANT."""
    keyed, stepped = union.frames, union.stepped
    if not stepped.any():
        return np.zeros(len(frames), dtype=bool)
    segment = np.clip(np.searchsorted(keyed, frames, side="right") - 1, 0, len(keyed) - 1)
    held = np.zeros(len(frames), dtype=bool)
    if len(stepped):
        held = (segment < len(stepped)) & stepped[np.minimum(segment, len(stepped) - 1)]
    return held


def _grid_with_keys(grid, keyed, spacing):
    """The sorted union of the sample `grid` (steps of `spacing`, a power of two, from an
    integer frame) and the key frames, less the grid times too close to a key to be keyed
    (sampling.clear_of_keys). Key frames on the grid (what keyframe_insert at frames gives) are
    the grid itself, without the union's sort."""
    steps = (keyed - grid[0]) / spacing
    if len(grid) and (steps == np.round(steps)).all() and steps[0] >= 0 and steps[-1] < len(grid):
        return grid
    frames = np.union1d(grid, keyed)
    return frames[sampling.clear_of_keys(frames, keyed)]


def _read_convert(owner, fitted, summary, states):
    """A _ConvertRead of the owner, a keys.Plan that only changes its mode (no rotation keys),
    or None (and a skip reason)."""
    channels = fcurves.rotation_channels(owner)
    key = channels.id.name_full
    state = states.get(key)
    if state is None:
        state = states[key] = fcurves.IdState(channels.id)
    curves = fcurves.find_fcurves(channels, state.collection)
    if all(curve is None for curve in curves):
        return keys.Plan(owner, channels, [], [], [])
    reason = fcurves.skip_reason(channels, curves, state)
    if reason is not None:
        summary.skipped.append(reason)
        return None
    reads = [None if curve is None else sampling.read_curve(curve) for curve in curves]
    current = None
    if any(read is None for read in reads):
        current = np.asarray(getattr(owner, channels.prop), dtype=np.float64)
    triples = [
        (curve, read, None if read is not None else current[i])
        for i, (curve, read) in enumerate(zip(curves, reads, strict=True))
    ]
    union = sampling.union_keys([None if read is None else read.keys() for read in reads])
    keyed = union.frames
    samples_only = fitted and sampling.dense_keys(keyed)
    if samples_only:
        frames = keyed
    else:
        spacing = 1.0 / sampling.SUBFRAMES if fitted else 1.0
        grid = np.arange(np.ceil(keyed[0]), np.floor(keyed[-1]) + spacing / 2, spacing)
        frames = _grid_with_keys(grid, keyed, spacing)
    flips = channels.mode == "QUATERNION" and not samples_only
    held = _held(frames, union)
    return _ConvertRead(owner, channels, triples, union, frames, held, samples_only, flips)


def _refine(reads, tolerance):
    """Each fitted owner's check times refined until Blender's playback of its keys stays within
    SOURCE_SHARE of `tolerance` of their slerp (one native call per source mode). Dense keys
    (their reference is the shortest path between the keys) and owners with curves Blender
    evaluates itself (modifiers, other interpolations) keep theirs."""
    by_source = {}
    for read in reads:
        if not read.samples_only and all(
            keys_ is None or keys_.native for _, keys_, _ in read.curves
        ):
            by_source.setdefault(read.channels.mode, []).append(read)
    for source, group in by_source.items():
        times, deviation, values = sampling.refine_samples(
            source,
            [read.curves for read in group],
            [read.frames for read in group],
            [read.held for read in group],
            SOURCE_SHARE * tolerance,
        )
        for read, frames, bound, at in zip(group, times, deviation, values, strict=True):
            read.frames, read.held, read.deviation = frames, _held(frames, read.union), float(bound)
            read.values = at


def plan_convert_rotation_mode(owners, options, summary=None):
    """Each owner's keyed rotation resampled in options.mode (`options` a ConvertOptions),
    same orientation, continuous values.

    Not options.fitted (tolerance 0): LINEAR keys at every frame of the keyed range and every
    key frame. Fitted (options.tolerance above 0, radians; default DEFAULT_TOLERANCE_DEG): the
    fewest BEZIER keys within the tolerance, at every time, of the original motion: for keys an
    animator set (sparse; original key frames kept) the motion Blender plays (its F-curves
    evaluated as it evaluates them, then normalised or composed), checked every
    1/sampling.SUBFRAMES frame and where the playback departs from the slerp of those check
    times by more than SOURCE_SHARE of the tolerance in between (sampling.refine_samples), and
    fitted within the rest; for dense keys (sampling.dense_keys: motion capture, whose
    per-channel in-betweens nobody keyed) the shortest path between the keys, as bake_rotation
    takes it (only the range ends and stepped segments' ends stay keys). Segments the original
    keys hold (CONSTANT) stay stepped. Owners without keys only change mode (Blender converts
    the current value). Quaternion keys with sign flips (sampling.sign_flips) are converted as
    Blender plays them, the long way round, with a warning in the summary, except dense keys
    fitted, which take the shortest path.

    One pass over all owners: every owner's keys are read (the only RNA work), every F-curve is
    sampled in one native call (sampling.sample_curves), the owners of one source mode are
    converted in one native call, and all owners are fitted in one."""
    mode, fitted = options.mode, options.fitted
    summary = summary or ConvertSummary(mode=mode)
    if fitted:
        summary.measures.setdefault("max_error_deg", 0.0)
    states = {}
    found = [_read_convert(owner, fitted, summary, states) for owner in owners]
    reads = [read for read in found if isinstance(read, _ConvertRead)]
    if fitted:
        try:
            _refine(reads, options.tolerance)
        except ValueError as ex:
            raise ValueError(sampling.owner_error(ex, reads)) from None
    # The samples the refinement did not evaluate; for quaternion keys, the values at the key
    # frames (among the samples) give the sign flips.
    unsampled = [read for read in reads if read.values is None]
    sampled = sampling.sample_curves(
        [read.curves for read in unsampled], [read.frames for read in unsampled]
    )
    for read, values in zip(unsampled, sampled, strict=True):
        read.values = sampling.to_native(read.channels.mode, values)
    for read in reads:
        if not read.flips:
            continue
        flips = sampling.sign_flips(read.values[sampling.at_times(read.frames, read.union.frames)])
        if flips:
            summary.warnings.append(
                f"{flips} sign flips in the quaternion keys of "
                f"'{fcurves.owner_label(read.owner)}': Blender plays the long way between "
                "them, and the conversion keeps that motion; run Clean Quaternions first"
            )
    dst, dst_order, _ = sampling.representation(mode)
    converted = [None] * len(reads)
    by_source = {}
    for j, read in enumerate(reads):
        by_source.setdefault(read.channels.mode, []).append(j)
    for source, members in by_source.items():
        src, src_order, _ = sampling.representation(source)
        group = [reads[j] for j in members]
        offsets = sampling.row_offsets([len(read.frames) for read in group])
        try:
            out = orientkit_native.convert_rotation(
                np.concatenate([reads[j].values for j in members]),
                src,
                dst,
                src_order,
                dst_order,
                offsets=offsets,
            )
        except ValueError as ex:
            raise ValueError(sampling.owner_error(ex, group)) from None
        for j, start, end in zip(members, offsets[:-1], offsets[1:], strict=True):
            converted[j] = out[start:end]
    target_plans = _target_plans(reads, converted, mode, dst, dst_order, options, summary)
    written = iter(target_plans)
    plans = [
        read if isinstance(read, keys.Plan) else next(written) for read in found if read is not None
    ]
    return plans, summary


def _target_plans(reads, converted, mode, dst, dst_order, options, summary):
    """The keys.Plan of each owner's converted samples: LINEAR (CONSTANT where held) keys unless
    options.fitted, else the fewest BEZIER keys within options.tolerance (one fit_keys call for
    all owners)."""
    targets = [fcurves.rotation_channels(read.owner, mode) for read in reads]
    if not reads:
        return []
    if not options.fitted:
        codes = keys.INTERPOLATION
        held = np.concatenate([read.held for read in reads])
        return _plans(
            reads,
            targets,
            np.concatenate([read.frames for read in reads]),
            sampling.from_native(mode, np.concatenate(converted)),
            np.where(held, codes["CONSTANT"], codes["LINEAR"]),
            sampling.row_offsets([len(read.frames) for read in reads]),
        )
    required, constant = [], []
    for read in reads:
        on_key = sampling.at_times(read.frames, read.union.frames)
        kept = on_key
        if read.samples_only:
            kept = sampling.at_times(read.frames, sampling.required_keys(read.union, "RELEASE"))
        required.append(kept)
        constant.append(read.held & on_key)
    # The fit's share: the tolerance less the largest departure of the check times' slerp from
    # the playback (at most SOURCE_SHARE of it where the refinement reached it).
    deviation = np.array([read.deviation for read in reads])
    spent = min(SOURCE_SHARE * options.tolerance, float(deviation.max()))
    try:
        fit, modes = sampling.fit(
            np.concatenate([read.frames for read in reads]),
            np.concatenate(converted),
            dst,
            dst_order,
            options.tolerance - spent,
            np.concatenate(required),
            np.concatenate(constant),
            offsets=sampling.row_offsets([len(read.frames) for read in reads]),
        )
    except ValueError as ex:
        raise ValueError(sampling.owner_error(ex, reads)) from None
    error = float(np.degrees(np.max(fit.max_error + deviation)))
    summary.measures["max_error_deg"] = max(summary.measures["max_error_deg"], error)
    handles = (
        sampling.from_native(mode, fit.handle_left),
        sampling.from_native(mode, fit.handle_right),
    )
    values = sampling.from_native(mode, fit.values)
    return _plans(reads, targets, fit.times, values, modes, fit.offsets, handles)


def _plans(reads, targets, times, values, modes, offsets, handles=None):
    """The keys.Plan of each owner's keys: owner j's are rows offsets[j]:offsets[j + 1] of
    times, values (Blender's layout), modes and handles (None, or (left, right), (N, C, 2)
    each). The write buffers of all owners are made at once (keys.owner_buffers); where a check
    fails, each owner's own keys.channel_buffers names the failing owner."""
    buffers = None
    if np.diff(offsets).all():
        buffers = keys.owner_buffers(times, values, modes, offsets, handles=handles)
    plans = []
    for j, (read, target) in enumerate(zip(reads, targets, strict=True)):
        if buffers is not None:
            owner = buffers[j]
        else:
            rows = slice(offsets[j], offsets[j + 1])
            owner = keys.channel_buffers(
                times[rows],
                values[rows],
                modes[rows],
                f"{fcurves.owner_label(read.owner)}: {target.data_path}",
                None if handles is None else (handles[0][rows], handles[1][rows]),
            )
        plans.append(keys.Plan(read.owner, target, [], [], [], buffers=owner))
    return plans


def write_conversions(plans, mode, summary):
    """Switch each owner to `mode`, replacing its old rotation F-curves by the planned ones.
    Each ID's F-curve container is looked up (or made) once for all its owners."""
    containers = {}
    for plan in plans:
        old = fcurves.rotation_channels(plan.owner)
        if plan.frames or plan.buffers:
            key = plan.channels.id.name_full
            container = containers.get(key)
            if container is None:
                container = containers[key] = fcurves.fcurve_container(plan.channels.id, True)
            if old.prop != plan.channels.prop:
                collection = container.fcurves
                for fcurve in fcurves.find_fcurves(old, collection):
                    if fcurve is not None:
                        collection.remove(fcurve)
            curves = fcurves.ensure_fcurves(plan.channels, container)
            summary.keys_written += keys.write_plan(plan, curves)
        plan.owner.rotation_mode = mode
        summary.mark_done(plan.owner)
    return summary


_MODE_DESCRIPTIONS = {
    "QUATERNION": "Quaternion (W, X, Y, Z): no gimbal lock",
    "AXIS_ANGLE": "Axis Angle (W: angle, X, Y, Z: axis)",
}
ROTATION_MODES = tuple(
    (
        mode,
        mode_name(mode),
        _MODE_DESCRIPTIONS.get(mode, f"Euler angles, applied in the order {', '.join(mode)}"),
    )
    for mode in fcurves.ROTATION_MODES
)


@dataclass(frozen=True)
class ConvertOptions:
    """convert_rotation_mode: the owners' keyed rotation converted to another rotation mode
    without changing the motion (see convert.plan_convert_rotation_mode)."""

    job = "convert_rotation_mode"
    command = "convert"
    summary_class = ConvertSummary
    sidebar, sidebar_prefix = None, "convert_"
    in_place = True
    # The job sets the owners' rotation modes only (write_conversions), so its Transaction
    # keeps their rotation modes and values, not their other properties.
    writes_owners = ROTATION_STATE

    mode: str = option(
        "QUATERNION",
        "Mode",
        "The rotation mode to convert to",
        choices=ROTATION_MODES,
        noun="rotation mode",
    )
    tolerance: float = option(
        math.radians(DEFAULT_TOLERANCE_DEG),
        "Tolerance",
        "Largest angle to the original motion at every frame and sub-frame: the fewest BEZIER "
        f"keys within it (default {DEFAULT_TOLERANCE_DEG:g} degrees); 0: a LINEAR key "
        "every frame",
        **TOLERANCE,
    )

    def __post_init__(self):
        check(self)

    @property
    def fitted(self):
        """The fewest BEZIER keys within the tolerance (True), or LINEAR keys every frame
        (False: tolerance 0); see options.fitted."""
        return fitted(self.tolerance)

    def plan(self, owners, summary=None):
        summary = summary or self.summary_class()
        summary.mode = self.mode
        plans, summary = plan_convert_rotation_mode(owners, self, summary)
        return Plan(summary, lambda progress: write_conversions(plans, self.mode, summary))
