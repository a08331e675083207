"""bake_rotation: slerp/squad/... orientations between each owner's rotation keys, baked onto its
rotation channels in its current rotation mode; its options are BakeOptions.

Atomic as every job: `plan_bake` reads and computes everything first (native module), and
`write_bakes` only writes. Owners that cannot be edited are skipped with a reason.
"""

import math
from dataclasses import dataclass, field, replace

from . import bake_groups, keys, native, rebake, sampling
from .options import FRAMES, TOLERANCE, Plan, check, choices, fitted, option
from .summary import Summary, plural

# bake_rotation's tolerance (degrees) unless one is given: the operator, plan_bake and the CLI.
# The fit holds it against the slerp path between samples at every time, where LINEAR keys
# (tolerance 0) follow that path only at the samples themselves. 0.5 degree reduces every real
# capture of tests/realdata (test2, turning up to 99 degrees a frame: 260 370 keys to 195 351;
# 0.1 degree needs 460 833 there) and is far below what an eye sees on a turning limb.
DEFAULT_TOLERANCE_DEG = 0.5


@dataclass
class BakeSummary(Summary):
    """A bake's summary: also the original keys it released, the bakes it replaced (see
    rebake) and the frames it baked."""

    job: str = "bake_rotation"
    keys_removed: int = None  # original keys at frames that hold no key afterwards
    replaced: list = field(default_factory=list)  # (earlier bake, its name, new bake): rebakes
    baked_range: tuple = None  # (first, last) frame baked over its owners

    nothing = "Nothing baked"

    def changed(self, owners):
        text = f"Baked the rotation of {owners} ({plural(self.keys_written, 'key')})"
        if self.actions:
            text += " into " + ", ".join(f"'{name}'" for name in self.actions)
        if self.keys_removed:
            text += f"; {plural(self.keys_removed, 'original key')} released"
        return text

    def counts(self):
        return {} if self.keys_removed is None else {"keys_removed": self.keys_removed}


# The production methods (the quaternion methods, INTERPOLATION_METHODS: the sidebar's) first,
# then the textbook ones kept for comparison.
_METHODS = native.names("METHODS") or {"slerp": ""}

_QUATERNION_METHODS = native.names("INTERPOLATION_METHODS") or {"slerp": ""}

PRODUCTION_METHODS = choices({k: v for k, v in _METHODS.items() if k in _QUATERNION_METHODS})

COMPARISON_METHODS = choices(
    {k: v for k, v in _METHODS.items() if k not in _QUATERNION_METHODS}, "Comparison: "
)

# Which original key frames a bake with a tolerance keeps as keys (sampling.required_keys).
ORIGINAL_KEYS = (
    (
        "AUTO",
        "Auto",
        "Release the keys of an owner keyed densely (at least one key per frame on average "
        "over its keyed range: motion capture), keep an animator's sparser keys",
    ),
    ("KEEP", "Keep", "Every original key frame stays a key"),
    (
        "RELEASE",
        "Release",
        "Only the range ends and the ends of stepped (Constant) segments stay keys; the "
        "tolerance bounds the angle to the original motion at every time",
    ),
)

# How fast a bake moves along the path between two keys.
TIMINGS = (
    ("UNIFORM", "Uniform", "Constant angular speed within each segment"),
    ("KEYS", "Keys", "Slerp path, paced by the easing of the original curves between the keys"),
)


@dataclass(frozen=True)
class BakeOptions:
    """bake_rotation: slerp/squad/... orientations between the rotation keys, baked onto the
    owners' rotation channels (see plan_bake)."""

    job = "bake_rotation"
    command = "bake"
    summary_class = BakeSummary
    sidebar, sidebar_prefix = None, ""

    method: str = option(
        "SLERP",
        "Method",
        "How the orientation moves from one key to the next",
        choices=PRODUCTION_METHODS + COMPARISON_METHODS,
        sidebar=tuple(item[0] for item in PRODUCTION_METHODS),
    )
    frame_start: int = option(
        None,
        "Start",
        "First frame baked (a Custom range; without it each owner's first key, and the "
        "operator shows the frames it baked here)",
        kind=int,
        unit=FRAMES,
        shown=1,
    )
    frame_end: int = option(
        None,
        "End",
        "Last frame baked (a Custom range; without it each owner's last key, and the "
        "operator shows the frames it baked here)",
        kind=int,
        unit=FRAMES,
        shown=250,
    )
    step: int = option(
        1,
        "Step",
        "Frames between the LINEAR keys of a bake with Tolerance 0 (a bake with a tolerance "
        "samples every quarter frame)",
        unit=FRAMES,
        min=1,
    )
    tolerance: float = option(
        math.radians(DEFAULT_TOLERANCE_DEG),
        "Tolerance",
        "Largest angle between the written curves, as Blender plays them, and the exact motion "
        "(the slerp path between its samples) at every time: the fewest BEZIER keys that stay "
        "within it. 0 writes a LINEAR key every Step frames and keeps every original key",
        **TOLERANCE,
    )
    keep_original: bool = option(
        True,
        "Keep Original",
        "Bake into the action '<original> (orientkit)' and keep the original action (with a "
        "fake user); a rebake replaces its earlier bake. Off: the rotation keys are replaced in "
        "place",
    )
    keep_spins: bool = option(
        True,
        "Keep Spins",
        "Keep keyed turns of more than half a turn instead of the shortest path",
    )
    original_keys: str = option(
        "AUTO",
        "Original Keys",
        "Which original key frames stay keys of a bake with a tolerance (with Tolerance 0 "
        "every original key is kept)",
        choices=ORIGINAL_KEYS,
    )
    timing: str = option(
        "UNIFORM",
        "Timing",
        "How fast the orientation moves along the path between two keys",
        choices=TIMINGS,
    )

    def __post_init__(self):
        check(self)
        start, end = self.frame_start, self.frame_end
        if start is not None and end is not None and end < start:
            raise ValueError(f"frame_end {float(end)} is before frame_start {float(start)}")

    @property
    def fitted(self):
        """The fewest BEZIER keys within the tolerance (True), or LINEAR keys every step frames
        (False: tolerance 0); see options.fitted."""
        return fitted(self.tolerance)

    @property
    def in_place(self):
        """The job edits the assigned actions (see transaction.Transaction)."""
        return not self.keep_original

    # The job writes keys only, never an owner's own properties: its Transaction keeps the
    # state of each ID, not of each owner (see transaction.Transaction's owner_state).
    writes_owners = False

    def plan(self, owners, summary=None, span=None):
        """span: (first, last) frame baked instead of frame_start and frame_end (the selected
        keys in the animation editors); every key outside it is kept."""
        options = self
        if span is not None:
            options = replace(self, frame_start=span[0], frame_end=span[1])
        plans, summary = plan_bake(owners, options, summary or self.summary_class())
        return Plan(
            summary,
            lambda progress: write_bakes(plans, summary, options.keep_original, progress),
        )


def plan_bake(owners, options, summary=None, *, left_out=None, wraps=True):
    """Compute the baked keys of every owner; returns (plans, summary). `options` is a
    BakeOptions (validated when it was built); raises ValueError on invalid keys, before
    anything is written. An owner whose ID has an earlier bake assigned is planned from that
    bake's original action (rebake.reading_originals), so a rebake bakes the animator's keys
    again, not the earlier bake.

    options.fitted (options.tolerance, radians, above 0) chooses the keys: not fitted (tolerance
    0) writes LINEAR keys every `step` frames plus every key, which follow the exact motion at
    those samples only (Blender plays straight lines between them); fitted writes the fewest
    BEZIER keys whose curves, as Blender stores and evaluates them, stay within the tolerance
    of the exact motion (sampled every 1/sampling.SUBFRAMES frame, the slerp path between
    samples) at every time; `step` is then unused. Quaternion keys baked by slerp at uniform
    speed over their own key range take the animator's keys with Slerp Keys' handles instead:
    unsampled where those alone stay within the tolerance and every key frame stays a key
    (`bake_groups.keyed_slerp`), else where those with inserted keys need fewer keys than the
    fit (`bake_groups.slerp_handles`).

    options.original_keys (fitted; see ORIGINAL_KEYS): which original key frames stay
    keys. Not fitted, every original key frame is always a key. The summary counts the original
    keys removed: those at frames where the written channel holds no key.

    One pass over all owners (bake_groups): every owner's keys are read, then the owners of one
    representation and axis order are sampled together and fitted together (in batches of
    about bake_groups.BATCH_SAMPLES samples), then each owner's write buffers are built.

    left_out: {owner label: per channel a boolean mask over its keys} of keys the bake reads as
    if they were not there (Live's GENERATED keys: its own earlier fit, not the animator's).

    wraps: with Keep Spins, whether a keyed turn of more than half a turn may be a wrap of dense
    samples, baked the shortest way (native bake_rotation's); off for keys whose angles must
    stay as keyed (Slerp Keys)."""
    with rebake.reading_originals(owners):
        return _plan_bake(owners, options, summary or BakeSummary(), left_out or {}, wraps)


def _plan_bake(owners, options, summary, left_out, wraps):
    if summary.keys_removed is None:
        summary.keys_removed = 0
    step = options.step
    if options.fitted:
        step = 1.0 / sampling.SUBFRAMES
        summary.measures.setdefault("max_error_deg", 0.0)
    states = {}
    found = bake_groups.read_owners(owners, summary, states, left_out)
    found = [item for item in found if item is not None]
    reads = bake_groups.read_bakes(found, options.frame_start, options.frame_end)
    # The reads alone hold the keys read now: each lets go of them once its buffers are made.
    del found
    if reads:
        summary.baked_range = (min(r.start for r in reads), max(r.end for r in reads))
    method = options.method.lower()
    uniform_slerp = method == "slerp" and options.timing == "UNIFORM"
    pending = reads
    if options.fitted and uniform_slerp:
        # Keyed quaternion owners whose keys with slerp handles need no other key: no samples.
        pending, error = bake_groups.keyed_slerp(reads, options.original_keys, options.tolerance)
        error = math.degrees(error)
        summary.measures["max_error_deg"] = max(summary.measures["max_error_deg"], error)
    groups = {}
    for read in pending:
        groups.setdefault((read.rep, read.order), []).append(read)
    for group in groups.values():
        for batch in bake_groups.batches(group, step):
            result = bake_groups.bake_group(
                batch, method, float(step), options.keep_spins, options.timing, wraps
            )
            kept = bake_groups.keep_samples(batch, result)
            del result  # the samples live on in `kept` (views where every sample is kept)
            if options.fitted:
                error = bake_groups.fit_group(
                    batch, options.original_keys, options.tolerance, *kept
                )
                del kept
                if uniform_slerp and batch[0].rep == "quaternion":
                    error = bake_groups.slerp_handles(batch, options.tolerance)
                summary.measures["max_error_deg"] = max(summary.measures["max_error_deg"], error)
            else:
                bake_groups.group_buffers(batch, *kept)
                del kept  # the batch's float64 samples go before the next batch is baked
    return [bake_groups.bake_plan(read, summary) for read in reads], summary


def write_bakes(plans, summary, keep_original, progress=None):
    """Write planned bakes. keep_original: each owner's ID gets one new action before its first
    write (rebake.new_bake_action), so the original action stays as it was."""
    first_of_id = (lambda id_: rebake.new_bake_action(id_, summary)) if keep_original else None
    return keys.write_plans(plans, summary, progress, first_of_id)
