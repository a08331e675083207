"""orthonormalize: drifted rotation matrices repaired (each owner's matrix_basis, objects'
parent inverses, matrix custom properties), and the matrix custom properties recognized."""

from dataclasses import dataclass, field

import bpy
import numpy as np

from . import clean, fcurves, keys, native
from .native import orientkit_native
from .options import Plan, check, choices, option
from .summary import Summary, count_owners, plural


@dataclass
class RepairSummary(Summary):
    """An orthonormalization's summary: also how many matrices of each kind it checked,
    repaired, reset or kept."""

    job: str = "orthonormalize"
    repairs: dict = field(default_factory=dict)  # matrices repaired by kind

    def headline(self, owners):
        parts = []
        repaired = [
            plural(self.repairs[kind], *label)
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
            matrices = plural(self.repairs["scale_reset"], "matrix", "matrices")
            parts.append(f"reset the drifted scale of {matrices} to 1")
        if self.keys_written:
            parts.append(f"normalized {plural(self.keys_written, 'quaternion key')}")
        kept = self.repairs.get("scale_kept")
        if not parts:
            text = f"Nothing needed repair: {self.repairs.get('checked', owners)} checked"
            kept_text = f"; kept the intended scale of {plural(kept, 'matrix', 'matrices')}"
            return text + (kept_text if kept else "")
        if kept:
            parts.append(f"kept the intended scale of {plural(kept, 'matrix', 'matrices')}")
        return f"Orthonormalized {owners}: " + "; ".join(parts)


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
    summary = summary or RepairSummary()
    editable = []
    for owner in owners:
        if fcurves.is_linked_or_override(owner.id_data):
            label = fcurves.owner_label(owner)
            summary.skipped.append(f"{label}: linked or library-override data")
        else:
            editable.append(owner)
    if not editable:
        return [], summary
    checked = {}
    for owner in editable:
        kind = "bone" if isinstance(owner, bpy.types.PoseBone) else "object"
        checked[kind] = checked.get(kind, 0) + 1
    summary.repairs["checked"] = count_owners(checked)
    targets = [(owner, "matrix_basis", None) for owner in editable]
    extra = []
    for owner in editable:
        if parent_inverse and isinstance(owner, bpy.types.Object):
            extra.append((owner, "matrix_parent_inverse", None))
        if custom_matrices:
            extra += [
                (owner, "custom", name)
                for name in matrix_properties(owner)
                if _repairable(matrix_property(owner[name]), method)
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
            result = orientkit_native.orthonormalize_scaled(
                full[:, :3, :3],
                method.lower(),
                keep_scale=keep,
                **({} if scale_tolerance is None else {"scale_tolerance": scale_tolerance}),
            )
        except ValueError as ex:
            raise ValueError(_owner_error(ex, [owner for owner, _, _ in group])) from None
        repaired, before, after = result.matrices, result.error_before, result.error_after
        reset = result.columns_reset
        drift, kept = _scale_counts(full[:, :3, :3], method.lower(), reset, keep)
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


def _repairable(matrix, method):
    """Whether the 3×3 part of a custom property's matrix has a repair (no zero or parallel
    columns): a property that holds other numbers is left alone."""
    try:
        orientkit_native.orthonormalize_scaled(matrix[:3, :3], method.lower())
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


def _scale_counts(matrices, method, reset, keep_scale):
    """Per matrix: how many columns the repair resets to length 1 beyond float32 rounding
    (ORTHONORMAL_ERROR), and how many keep an intended scale, by the native module's own
    decomposition: `reset` counts the columns within the scale tolerance, an infinite tolerance
    every column off 1. Without keep_scale every length becomes 1 and none is kept."""
    off = orientkit_native.orthonormalize_scaled(
        matrices, method, scale_tolerance=np.inf
    ).columns_reset
    rounding = orientkit_native.orthonormalize_scaled(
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
        return f"{ex} (owners: {[fcurves.owner_label(o) for o in owners]})"
    return f"{fcurves.owner_label(owners[index])}: {ex}"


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


@dataclass(frozen=True)
class OrthonormalizeOptions:
    """orthonormalize: the owners' drifted rotation matrices repaired (see
    orthonormalize_owners)."""

    job = "orthonormalize"
    command = "orthonormalize"
    summary_class = RepairSummary
    sidebar, sidebar_prefix = ("scale_tolerance",), ""
    in_place = True

    method: str = option(
        "NEAREST",
        "Method",
        "How a drifted matrix becomes a rotation again",
        choices=choices(native.names("ORTHO_METHODS") or {"nearest": ""}),
    )
    keep_scale: bool = option(
        True,
        "Keep Scale",
        "Keep the transform's intended scale (lengths off 1 by more than Scale Drift); off: "
        "every axis of the transform gets length 1",
    )
    scale_tolerance: float = option(
        DEFAULT_SCALE_TOLERANCE,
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
        pairs, summary = orthonormalize_owners(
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
            write_matrices(pairs, summary)
            keys.write_plans(cleaned, summary)

        return Plan(summary, write)
