"""What a job did, and the report an operator shows of it.

`Summary` holds what every job counts; each job's own summary (bake.BakeSummary,
convert.ConvertSummary, clean.CleanSummary, repair.RepairSummary) adds its numbers and writes
the first sentence of its report (`headline`). The rest of the report is the same for every job:
the largest error where the job measures one, the owners chosen on the user's behalf, then the
owners skipped with their reasons.
"""

from dataclasses import dataclass, field

from . import fcurves


@dataclass
class Summary:
    """What a job did: owners changed, keys written, owners skipped with their reasons, and
    job-specific numbers (e.g. the largest error of a fit)."""

    job: str
    done: list = field(default_factory=list)
    keys_written: int = 0
    skipped: list = field(default_factory=list)
    measures: dict = field(default_factory=dict)
    warnings: list = field(default_factory=list)  # the motion as keyed may not be what was meant
    notes: list = field(default_factory=list)  # owners chosen on the user's behalf
    kinds: dict = field(default_factory=dict)  # "object"/"bone": how many of `done` are which
    actions: list = field(default_factory=list)  # names of the actions the keys went into
    # The labels of `done` as a set, for mark_done's membership test (rebuilt when `done` was
    # changed without mark_done).
    _done_labels: set = field(default_factory=set, repr=False, compare=False)

    # The report's first sentence when no owner changed.
    nothing = "Nothing changed"

    def mark_done(self, owner):
        """Count an owner (Object or PoseBone) as changed, once however many parts of it a job
        writes. O(1) per owner: the labels counted are a set beside `done`."""
        labels = self._done_labels
        if len(labels) != len(self.done):
            labels.clear()
            labels.update(self.done)
        label = fcurves.owner_label(owner)
        if label not in labels:
            labels.add(label)
            self.done.append(label)
            kind = "bone" if isinstance(owner, fcurves.POSE_BONE) else "object"
            self.kinds[kind] = self.kinds.get(kind, 0) + 1

    def headline(self, owners):
        """The report's first sentence: what changed (`changed`), or `nothing`. owners: the
        owners changed, counted ("1 object and 3 bones")."""
        return self.changed(owners) if self.done else self.nothing

    def changed(self, owners):
        """The first sentence of a report where owners changed: each job says its own."""
        return f"{self.job}: {owners}, {plural(self.keys_written, 'key')} written"

    def message(self):
        """The report an operator shows: one sentence saying what changed (or that nothing
        did), the numbers that matter, then the owners skipped with their reasons."""
        text = self.headline(count_owners(self.kinds))
        if "max_error_deg" in self.measures and self.done:
            text += f"; largest error {self.measures['max_error_deg']:.3g}\u00b0"
        if self.notes:
            text += "; " + "; ".join(self.notes)
        if self.skipped:
            text += f"; {len(self.skipped)} skipped: " + "; ".join(self.skipped)
        return text

    def counts(self):
        """The job's own counts for `as_dict`, by name (none here)."""
        return {}

    def as_dict(self):
        """The summary as JSON data; the job's own counts, warnings and notes only where the
        job has them."""
        data = {"job": self.job, "owners": self.done, "keys_written": self.keys_written}
        data.update(self.counts())
        data["skipped"] = self.skipped
        for name in ("warnings", "notes"):
            if getattr(self, name):
                data[name] = getattr(self, name)
        return {**data, **self.measures}


def plural(n, noun, nouns=None):
    """ "1 key", "2 keys"; nouns: the plural where it is not noun + "s"."""
    return f"{n} {noun}" if n == 1 else f"{n} {nouns or noun + 's'}"


def count_owners(kinds):
    """ "2 objects", "1 bone", "1 object and 3 bones"."""
    parts = [plural(kinds[kind], kind) for kind in ("object", "bone") if kinds.get(kind)]
    return " and ".join(parts) or "0 objects"
