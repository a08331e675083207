"""The jobs as options and plans, shared by the operators and the command line.

Each job has one options dataclass, and each of its fields is the one declaration of an option
(`options.option`: label, description, choices with their descriptions, unit, bounds): the
operators' properties and the scene's settings (`props`) and the command line's flags
(`options.add_flags`) are made from it, with its default. Angles are radians here as in the
operators (the command line takes degrees and converts). Building the options validates them
(ValueError says what is wrong). `options.plan(owners, summary)` reads and computes everything
(nothing written; ValueError on invalid keys), and the plan's `write()` writes it, inside a
transaction.Transaction(owners, options.in_place). Each job's code is its own module (bake,
repair, convert, clean, slerp_keys); `summary_class` is the summary it reports in.

`sidebar` names the options the scene's settings hold (None: every one), each as
`sidebar_prefix` + its name; `UI_ONLY` declares the operators' properties that are not options
(interface choices, which fill options).
"""

import math
from dataclasses import dataclass, fields, replace

from . import bake, clean, convert, fcurves, keys, native, repair, slerp_keys
from .options import ANGLE, FRAMES, check, fitted, option
from .summary import Summary


def _items(attribute, default, prefix=""):
    """Choices from one of the native module's name dicts (e.g. METHODS, name -> description):
    the upper-case name, its title and its description (after `prefix`); without the native
    module (every job then reports why it does not load) the default alone."""
    names = native.names(attribute) or {default.lower(): ""}
    return tuple(
        (name.upper(), name.replace("_", " ").title(), prefix + description)
        for name, description in names.items()
    )


# The production methods (the quaternion methods, INTERPOLATION_METHODS: the sidebar's) first,
# then the textbook ones kept for comparison.
_QUATERNION_METHODS = native.names("INTERPOLATION_METHODS") or {"slerp": ""}
PRODUCTION_METHODS = tuple(
    item for item in _items("METHODS", "SLERP") if item[0].lower() in _QUATERNION_METHODS
)
COMPARISON_METHODS = tuple(
    item
    for item in _items("METHODS", "SLERP", "Comparison: ")
    if item[0].lower() not in _QUATERNION_METHODS
)

_MODE_DESCRIPTIONS = {
    "QUATERNION": "Quaternion (W, X, Y, Z): no gimbal lock",
    "AXIS_ANGLE": "Axis Angle (W: angle, X, Y, Z: axis)",
}
ROTATION_MODES = tuple(
    (
        mode,
        convert.mode_name(mode),
        _MODE_DESCRIPTIONS.get(mode, f"Euler angles, applied in the order {', '.join(mode)}"),
    )
    for mode in fcurves.ROTATION_MODES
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

# A tolerance: radians, shown in degrees (Blender's ANGLE properties), up to 5 degrees dragged.
_ANGLE = {"unit": ANGLE, "min": 0.0, "soft_max": math.radians(5.0), "precision": 3}

# Operator properties (and settings) that are not job options, per job: the bake's frame_range
# chooses what frame_start and frame_end hold; its Keys (the default) is each owner's own key
# range, frame_start = frame_end = None.
UI_ONLY = {
    "bake_rotation": {
        "frame_range": option(
            "KEYS",
            "Range",
            "Which frames to bake",
            choices=(
                ("KEYS", "Keys", "From each owner's first rotation key to its last"),
                ("SCENE", "Scene", "The scene's frame range (its Start and End)"),
                (
                    "PREVIEW",
                    "Preview",
                    "The scene's preview range (the scene's frame range when no preview range "
                    "is set)",
                ),
                ("CUSTOM", "Custom", "The Start and End frames given here"),
            ),
        ),
    },
}


class Plan:
    """A job's computed result: `write(progress=None)` writes it and returns the summary.
    progress(n) is called after each owner written."""

    def __init__(self, summary, write):
        self.summary = summary
        self._write = write

    def write(self, progress=None):
        self._write(progress)
        return self.summary


@dataclass(frozen=True)
class BakeOptions:
    """bake_rotation: slerp/squad/... orientations between the rotation keys, baked onto the
    owners' rotation channels (see bake.plan_bake)."""

    job = "bake_rotation"
    command = "bake"
    summary_class = bake.BakeSummary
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
        math.radians(bake.DEFAULT_TOLERANCE_DEG),
        "Tolerance",
        "Largest angle between the written curves, as Blender plays them, and the exact motion "
        "(the slerp path between its samples) at every time: the fewest BEZIER keys that stay "
        "within it. 0 writes a LINEAR key every Step frames and keeps every original key",
        **_ANGLE,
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

    def plan(self, owners, summary=None, span=None):
        """span: (first, last) frame baked instead of frame_start and frame_end (the selected
        keys in the animation editors); every key outside it is kept."""
        options = self
        if span is not None:
            options = replace(self, frame_start=span[0], frame_end=span[1])
        plans, summary = bake.plan_bake(owners, options, summary or self.summary_class())
        return Plan(
            summary,
            lambda progress: bake.write_bakes(plans, summary, options.keep_original, progress),
        )


@dataclass(frozen=True)
class OrthonormalizeOptions:
    """orthonormalize: the owners' drifted rotation matrices repaired (see
    repair.orthonormalize_owners)."""

    job = "orthonormalize"
    command = "orthonormalize"
    summary_class = repair.RepairSummary
    sidebar, sidebar_prefix = ("scale_tolerance",), ""
    in_place = True

    method: str = option(
        "NEAREST",
        "Method",
        "How a drifted matrix becomes a rotation again",
        choices=_items("ORTHO_METHODS", "NEAREST"),
    )
    keep_scale: bool = option(
        True,
        "Keep Scale",
        "Keep the transform's intended scale (lengths off 1 by more than Scale Drift); off: "
        "every axis of the transform gets length 1",
    )
    scale_tolerance: float = option(
        repair.DEFAULT_SCALE_TOLERANCE,
        "Scale Drift",
        "Axis lengths within this of 1 are drift and are reset to 1; lengths further from 1 are "
        "an intended scale and are kept (0.01: 1 percent)",
        min=0.0,
        soft_max=0.1,
        precision=3,
        step=0.1,
    )
    parent_inverse: bool = option(
        True,
        "Parent Inverse",
        "Also repair the parent inverse matrix of the selected objects (its translation kept)",
    )
    custom_matrices: bool = option(
        True,
        "Matrix Properties",
        "Also repair custom properties holding a 3x3 or 4x4 matrix (the 3x3 part; the "
        "translation kept)",
    )
    animated: bool = option(
        False,
        "Animated",
        "Also repair every keyed frame of the rotation channels (quaternion keys are "
        "normalized; Euler and axis-angle keys are always rotations)",
    )

    def __post_init__(self):
        check(self)

    def plan(self, owners, summary=None):
        pairs, summary = repair.orthonormalize_owners(
            owners,
            self.method,
            self.keep_scale,
            summary or self.summary_class(),
            scale_tolerance=self.scale_tolerance,
            parent_inverse=self.parent_inverse,
            custom_matrices=self.custom_matrices,
        )
        cleaned = []
        if self.animated:
            quaternion_owners = [o for o in owners if o.rotation_mode == "QUATERNION"]
            cleaned, _ = clean.plan_clean_quaternions(
                quaternion_owners, Summary("keys"), continuous=False
            )

        def write(progress):
            repair.write_matrices(pairs, summary)
            keys.write_plans(cleaned, summary)

        return Plan(summary, write)


@dataclass(frozen=True)
class CleanOptions:
    """clean_quaternions: quaternion keys normalized and made sign-continuous (see
    clean.plan_clean_quaternions). It has no options."""

    job = "clean_quaternions"
    command = "clean"
    summary_class = clean.CleanSummary
    sidebar, sidebar_prefix = (), ""
    in_place = True

    def plan(self, owners, summary=None):
        plans, summary = clean.plan_clean_quaternions(owners, summary or self.summary_class())
        return Plan(summary, lambda progress: keys.write_plans(plans, summary, progress))


@dataclass(frozen=True)
class ConvertOptions:
    """convert_rotation_mode: the owners' keyed rotation converted to another rotation mode
    without changing the motion (see convert.plan_convert_rotation_mode)."""

    job = "convert_rotation_mode"
    command = "convert"
    summary_class = convert.ConvertSummary
    sidebar, sidebar_prefix = None, "convert_"
    in_place = True

    mode: str = option(
        "QUATERNION",
        "Mode",
        "The rotation mode to convert to",
        choices=ROTATION_MODES,
        noun="rotation mode",
    )
    tolerance: float = option(
        math.radians(convert.DEFAULT_TOLERANCE_DEG),
        "Tolerance",
        "Largest angle to the original motion at every frame and sub-frame: the fewest BEZIER "
        f"keys within it (default {convert.DEFAULT_TOLERANCE_DEG:g} degrees); 0: a LINEAR key "
        "every frame",
        **_ANGLE,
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
        plans, summary = convert.plan_convert_rotation_mode(owners, self, summary)
        return Plan(summary, lambda progress: convert.write_conversions(plans, self.mode, summary))


@dataclass(frozen=True)
class SlerpKeysOptions:
    """slerp_keys: the quaternion owners' own keys play slerp through their Bezier handles (see
    slerp_keys.plan_slerp_keys). An operator only: the command line does not offer it yet. Its
    tolerance in the sidebar is the bake's (the Bake panel's Tolerance)."""

    job = "slerp_keys"
    command = "slerp-keys"
    in_place = True
    summary_class = slerp_keys.SlerpSummary
    sidebar, sidebar_prefix = ("tolerance",), ""

    tolerance: float = option(
        math.radians(bake.DEFAULT_TOLERANCE_DEG),
        "Tolerance",
        "Largest angle between what the keys play and slerp at every time: a Bezier segment "
        "further off gets the fewest Generated keys within it (none up to 179 degrees between "
        f"keys at {bake.DEFAULT_TOLERANCE_DEG:g} degrees); 0 adds no key",
        **_ANGLE,
    )

    def __post_init__(self):
        check(self)

    def plan(self, owners, summary=None, span=None):
        """span: (first, last) frame: only the keys from first to last change (the selected keys
        in the animation editors), see slerp_keys.plan_slerp_keys."""
        summary = summary or self.summary_class()
        plans = slerp_keys.plan_slerp_keys(owners, self.tolerance, summary, span=span)
        return Plan(summary, lambda progress: slerp_keys.write_slerp_keys(plans, summary, progress))


# The command line's jobs, in its order.
OPTIONS = (BakeOptions, OrthonormalizeOptions, ConvertOptions, CleanOptions)
BY_COMMAND = {options.command: options for options in OPTIONS}
# Every job with an operator, the sidebar's settings made in this order (a setting two jobs
# share is the first one's: slerp_keys' tolerance is the bake's).
OPERATOR_JOBS = (*OPTIONS, SlerpKeysOptions)


def sidebar_settings(options_class):
    """{option or UI_ONLY name: scene setting name} of the options the sidebar holds."""
    names = [f.name for f in fields(options_class)] + list(UI_ONLY.get(options_class.job, ()))
    if options_class.sidebar is not None:
        names = [name for name in names if name in options_class.sidebar]
    return {name: options_class.sidebar_prefix + name for name in names}
