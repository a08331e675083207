"""clean_quaternions: quaternion keys normalized and made sign-continuous, at the frames and with
the interpolation they have."""

from dataclasses import dataclass

from . import fcurves, keys, sampling
from .native import orientkit_native
from .options import Plan
from .summary import Summary, plural


@dataclass
class CleanSummary(Summary):
    """A clean's summary: also the sign flips it fixed."""

    job: str = "clean_quaternions"
    sign_flips_fixed: int = None  # consecutive quaternion keys made sign-continuous

    nothing = "No quaternion keys cleaned"

    def changed(self, owners):
        return (
            f"Cleaned the quaternion keys of {owners} ({plural(self.keys_written, 'key')}): "
            f"{plural(self.sign_flips_fixed or 0, 'sign flip')} fixed"
        )

    def counts(self):
        return {} if self.sign_flips_fixed is None else {"sign_flips_fixed": self.sign_flips_fixed}


def plan_clean_quaternions(owners, summary=None, continuous=True):
    """Normalized (and with `continuous`, sign-continuous) quaternion keys at every keyed frame
    of each quaternion owner, keeping each frame's interpolation. With `continuous` the summary
    counts the sign flips fixed: consecutive keys with a negative dot product, over all owners."""
    summary = summary or CleanSummary()
    if continuous and summary.sign_flips_fixed is None:
        summary.sign_flips_fixed = 0
    plans = []
    for owner in owners:
        if owner.rotation_mode != "QUATERNION":
            label = fcurves.owner_label(owner)
            summary.skipped.append(f"{label}: rotation mode is {owner.rotation_mode}")
            continue
        found = sampling.readable(owner, summary)
        if found is None:
            continue
        channels, curves, _ = found
        union = sampling.union_keys(keys.read_many(curves))
        frames = union.frames
        values = keys.evaluate_channels(channels, frames)
        try:
            clean = orientkit_native.quat_normalize(values)
            if continuous:
                summary.sign_flips_fixed += sampling.sign_flips(clean)
                clean = orientkit_native.quat_make_continuous(clean)
        except ValueError as ex:
            raise ValueError(f"{fcurves.owner_label(owner)}: {ex}") from None
        modes = union.interpolation
        plans.append(keys.Plan(owner, channels, [frames] * 4, list(clean.T), [modes] * 4))
    return plans, summary


@dataclass(frozen=True)
class CleanOptions:
    """clean_quaternions: quaternion keys normalized and made sign-continuous (see
    plan_clean_quaternions). It has no options."""

    job = "clean_quaternions"
    command = "clean"
    summary_class = CleanSummary
    sidebar, sidebar_prefix = (), ""
    in_place = True

    def plan(self, owners, summary=None):
        plans, summary = plan_clean_quaternions(owners, summary or self.summary_class())
        return Plan(summary, lambda progress: keys.write_plans(plans, summary, progress))
