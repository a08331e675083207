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

from dataclasses import fields

from .bake import BakeOptions
from .clean import CleanOptions
from .convert import ConvertOptions
from .options import option
from .repair import OrthonormalizeOptions
from .slerp_keys import SlerpKeysOptions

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
