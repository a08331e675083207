"""How a job option is declared, once: its field in the job's options dataclass (each job's module
declares one; `jobs` lists them) carries an `Option` (label, description, choices with their
descriptions, unit, bounds), and everything else is made from it: the operators' properties and
the scene's settings (`props`), the command line's flags (`add_flags`, `from_flags`) and the
check of every value (`check`). A job's `plan(owners)` returns a `Plan`.

Units change at the edge only: an ANGLE option holds radians in the dataclass, the operators and
the settings (Blender's ANGLE properties show degrees) and takes degrees on the command line.

No Blender and no other module of the add-on here: the command line's parser is built from
these declarations alone.
"""

import argparse
import math
from dataclasses import MISSING, dataclass, field, fields

ANGLE = "ANGLE"  # radians inside, degrees where a person reads or types them
FRAMES = "FRAMES"  # a frame count or frame number
# A tolerance option's declaration: radians, shown in degrees, up to 5 degrees dragged.
TOLERANCE = {"unit": ANGLE, "min": 0.0, "soft_max": math.radians(5.0), "precision": 3}


@dataclass(frozen=True)
class Option:
    """One option's declaration. `choices`: ((identifier, name, description), ...), the
    accepted values in order; `sidebar`: the identifiers the sidebar offers (default: all);
    `kind`: the value's type where a None default does not tell it; `shown`: what the
    operator's property holds for a None default; `noun`: the option in error messages
    (default: its name). min/max are checked; soft_max, precision and step are the interface's
    (Blender's own units: radians for an ANGLE)."""

    label: str
    description: str
    choices: tuple = None
    sidebar: tuple = None
    unit: str = None
    min: float = None
    max: float = None
    soft_max: float = None
    precision: int = None
    step: float = None
    kind: type = None
    shown: object = None
    noun: str = None


def option(default, label, description, **declaration):
    """A dataclass field that is a job option (see Option for `declaration`)."""
    return field(default=default, metadata={"option": Option(label, description, **declaration)})


def declaration(option_field):
    """The Option of a dataclass field made by `option`."""
    return option_field.metadata["option"]


def option_fields(options):
    """The option fields of a job's options class (or instance)."""
    return fields(options)


def default(option_field):
    """An option field's default value."""
    return None if option_field.default is MISSING else option_field.default


def kind(option_field):
    """The type of an option's values: bool, int, float or str."""
    value = default(option_field)
    return declaration(option_field).kind or type(value)


def identifiers(choices):
    return tuple(item[0] for item in choices)


def check(options):
    """ValueError naming the first option of `options` (a dataclass instance) whose value is
    not one of its choices or is out of its bounds; None (where the default is None) passes."""
    for option_field in fields(options):
        value = getattr(options, option_field.name)
        decl = declaration(option_field)
        name = option_field.name
        if value is None:
            continue
        if decl.choices is not None and value not in identifiers(decl.choices):
            noun = decl.noun or name
            accepted = ", ".join(identifiers(decl.choices))
            raise ValueError(f"unknown {noun} {value!r} (one of {accepted})")
        if decl.min is not None and not value >= decl.min:
            raise ValueError(f"{name} must be {_bound_text(decl)}, got {_value_text(decl, value)}")
        if decl.max is not None and not value <= decl.max:
            raise ValueError(f"{name} must be at most {decl.max}, got {_value_text(decl, value)}")


def _bound_text(decl):
    if decl.unit == ANGLE and decl.min == 0.0:
        return "0 or a positive angle"
    if decl.min == 0:
        return "0 or more"
    unit = " frame" + ("s" if decl.min != 1 else "") if decl.unit == FRAMES else ""
    return f"at least {decl.min}{unit}"


def _value_text(decl, value):
    return f"{math.degrees(value)} degrees" if decl.unit == ANGLE else f"{value}"


def fitted(tolerance):
    """A resampling job's choice between its two kinds of keys: True (a tolerance above 0) for
    the fewest BEZIER keys within the tolerance at every time, False (0) for LINEAR keys at
    every sample."""
    return tolerance > 0.0


# --- the command line ---


def flag(name):
    """The command line's flag of an option: `--frame-start` for frame_start."""
    return "--" + name.replace("_", "-")


def _help(command, option_field):
    decl = declaration(option_field)
    text = decl.description
    if decl.choices is not None:
        text += " (" + ", ".join(identifiers(decl.choices)) + ")"
    value = default(option_field)
    if decl.unit == ANGLE:
        text += f"; in degrees, default {math.degrees(value):g}"
    elif value is not None and not isinstance(value, bool):
        text += f"; default {value}"
    elif isinstance(value, bool):
        text += "; default " + ("on" if value else "off")
    return f"{command}: {text}"


def add_flags(parser, jobs, checked_by_job=()):
    """One flag per option of the job options classes `jobs` (each with a `command`), named
    after it (booleans also as `--no-...`). An option of several jobs (--method, --tolerance) is
    one flag, None unless given (each job's default); the others have their default, except
    angles (None: from_flags takes the default in radians). `checked_by_job`: options whose
    choices the flag does not check (the job does: an invalid value fails each file, not the
    command line)."""
    by_name = {}
    for options in jobs:
        for option_field in fields(options):
            by_name.setdefault(option_field.name, []).append((options.command, option_field))
    for name, uses in by_name.items():
        option_field = uses[0][1]
        decl = declaration(option_field)
        shared = len(uses) > 1
        text = "; ".join(_help(command, f) for command, f in uses)
        value = None if shared or decl.unit == ANGLE else default(option_field)
        if kind(option_field) is bool:
            action = argparse.BooleanOptionalAction
            parser.add_argument(flag(name), action=action, default=value, help=text)
            continue
        flag_type = kind(option_field)
        checks = decl.choices is not None and name not in checked_by_job
        parser.add_argument(
            flag(name),
            type=str.upper if flag_type is str else flag_type,
            default=value,
            choices=identifiers(decl.choices) if checks else None,
            help=text,
        )


def from_flags(options_class, values):
    """The options of `options_class` from parsed flags `values` (a dict by option name; None:
    not given, the default): angles are given in degrees."""
    given = {}
    for option_field in fields(options_class):
        value = values.get(option_field.name)
        if value is None:
            continue
        given[option_field.name] = (
            math.radians(value) if declaration(option_field).unit == ANGLE else value
        )
    return options_class(**given)


def choices(names, prefix=""):
    """An option's choices from a name -> description dict (e.g. one of the native module's,
    METHODS): the upper-case name, its title and its description (after `prefix`)."""
    return tuple(
        (name.upper(), name.replace("_", " ").title(), prefix + description)
        for name, description in names.items()
    )


class Plan:
    """A job's computed result (every job's `options.plan(owners)` returns one): `write(progress=
    None)` writes it and returns the summary. progress(n) is called after each owner written."""

    def __init__(self, summary, write):
        self.summary = summary
        self._write = write

    def write(self, progress=None):
        self._write(progress)
        return self.summary
