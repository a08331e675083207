"""The jobs, as the operators and the command line see them: each job's options class, from the
module that does the job (bake, repair, convert, clean, slerp_keys).

Each job has one options dataclass, and each of its fields is the one declaration of an option
(`options.option`: label, description, choices with their descriptions, unit, bounds): the
operators' properties and the scene's settings (`props`) and the command line's flags
(`options.add_flags`) are made from it, with its default. Angles are radians in the options as
in the operators (the command line takes degrees and converts). Building the options validates
them (ValueError says what is wrong). `options.plan(owners, summary)` reads and computes
everything (nothing written; ValueError on invalid keys), and the plan's `write()` writes it
(an `options.Plan`), inside a transaction.Transaction(owners, options.in_place);
`summary_class` is the summary the job reports in.

`sidebar` names the options the scene's settings hold (None: every one), each as
`sidebar_prefix` + its name; `UI_ONLY` declares the operators' properties that are not options
(interface choices, which fill options).
"""

import math
from dataclasses import dataclass, fields, replace

from . import bake, native
from .clean import CleanOptions
from .convert import ConvertOptions
from .options import FRAMES, TOLERANCE, Plan, check, choices, fitted, option
from .repair import OrthonormalizeOptions
from .slerp_keys import SlerpKeysOptions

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
