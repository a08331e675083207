"""Live's session state and change detection: what the handler did (STATS, PROBLEMS), the cache
of what each managed channel set held when it was last fitted, and the windows of keys that
differ from it (see live.py for the whole design).

A set's state is read with foreach_get (co, handles, interpolation of its F-curves) and compared
bit for bit with the cache, so an update that changed nothing is found without any fit. The sets
of one action's slot are read together into buffers kept between updates (read_changed). Each
of the four attributes is read on every F-curve because each can change alone (a handle drag
leaves co as it was, an Interpolation Mode change co and handles) and Blender names only the
action in an update, not its F-curves.
"""

import math

import bpy
import numpy as np

from . import fcurves
from .bake import DEFAULT_TOLERANCE_DEG

# The tolerance of live refits where a scene has no orientkit settings: slerp_keys' default (no
# key added up to 179 degrees between keys). Otherwise the scene's Tolerance (`tolerance()`).
DEFAULT_TOLERANCE = math.radians(DEFAULT_TOLERANCE_DEG)


class Stats:
    """What the handler did since the add-on was enabled (tests and the sidebar read it)."""

    def __init__(self):
        self.reset()

    def reset(self):
        self.calls = 0  # handler calls that touched an action
        self.refits = 0  # channel sets refitted and written
        self.windowed = 0  # Euler and axis-angle sets planned over a window of their keys
        self.deferred = 0  # structural refits postponed while a modal operator ran
        self.skipped = 0  # channel sets left alone for bad input
        self.shifted = 0  # channel sets whose keys all moved by one time offset: nothing written


STATS = Stats()
# (action name, slot, data path) -> the problem last found there (printed once).
PROBLEMS = {}
LAST_PROBLEM = [""]

CACHE = {}  # (action name, slot, data path) -> tuple of per-F-curve state arrays
PLAYERS = {}  # object name -> the managed action it played at the last refit
BUSY = [False]
_retry_pending = [False]


ATTRS = ("co", "handle_left", "handle_right")


def read_state(curves):
    """co, handles and interpolation of the F-curves: (key counts, one float32 buffer of every
    curve's co, handle_left and handle_right, one int8 buffer of their interpolations), each
    curve read by foreach_get into its own slices (curve c's block of 6 n floats holds its co,
    then handle_left, then handle_right, each n (frame, value) pairs)."""
    points = _points([curves])
    buffers = _SetBuffers(_counts(points))
    _read(points, buffers.views)
    return buffers.counts, buffers.floats, buffers.modes


def _points(curve_sets):
    return [None if c is None else c.keyframe_points for curves in curve_sets for c in curves]


def _counts(points):
    return tuple([-1 if p is None else len(p) for p in points])


def _read(points, views):
    """foreach_get of co, handles and interpolation of every curve's points into its views."""
    for p, view in zip(points, views, strict=True):
        if view is not None:
            get = p.foreach_get
            get("co", view[0])
            get("handle_left", view[1])
            get("handle_right", view[2])
            get("interpolation", view[3])


class _SetBuffers:
    """The buffers one set of F-curves with key counts `counts` is read into (read_state's
    layout) and per curve its views: co, handle_left, handle_right, interpolation (None for a
    missing curve)."""

    __slots__ = ("counts", "floats", "modes", "views")

    def __init__(self, counts):
        self.counts = counts
        total = sum(n for n in counts if n > 0)
        self.floats = np.empty(6 * total, dtype=np.float32)
        self.modes = np.empty(total, dtype=np.int8)
        self.views = []
        at = 0
        for n in counts:
            if n <= 0:
                self.views.append(None)
                continue
            base, two = 6 * at, 2 * n
            self.views.append(
                (
                    self.floats[base : base + two],
                    self.floats[base + two : base + 2 * two],
                    self.floats[base + 2 * two : base + 3 * two],
                    self.modes[at : at + n],
                )
            )
            at += n


class _Table:
    """The buffers of the sets of one action's slot (read_changed), kept between updates so that
    a read allocates and slices nothing while the key counts stay: per set its _SetBuffers, and
    every curve's views in the order of the sets. Where counts change (a key inserted or
    deleted), only the sets whose own counts are not those of the set at their place in `old`
    (the table before) get new buffers: a read writes every byte of its buffers."""

    __slots__ = ("counts", "sets", "views")

    def __init__(self, counts, sizes, old):
        self.counts = counts
        before = [] if old is None else old.sets
        self.sets = []
        at = 0
        for j, size in enumerate(sizes):
            set_counts = counts[at : at + size]
            at += size
            buffers = before[j] if j < len(before) else None
            if buffers is None or buffers.counts != set_counts:
                buffers = _SetBuffers(set_counts)
            self.sets.append(buffers)
        self.views = [view for buffers in self.sets for view in buffers.views]


# (action name, slot) -> the _Table its sets were last read into.
LAYOUTS = {}


def read_changed(table, curve_sets, cached):
    """read_state of several sets (`curve_sets`, each a list of F-curves) in one pass into the
    buffers of `table` (one foreach_get per attribute and F-curve, no allocation while the key
    counts stay): per set its state where it differs from `cached` (the states to compare
    with, None where there is none), None where it holds the same bits."""
    points = _points(curve_sets)
    counts = _counts(points)
    layout = LAYOUTS.get(table)
    if layout is None or layout.counts != counts:
        sizes = [len(curves) for curves in curve_sets]
        layout = LAYOUTS[table] = _Table(counts, sizes, layout)
    _read(points, layout.views)
    out = []
    for buffers, old in zip(layout.sets, cached, strict=True):
        f, m = buffers.floats, buffers.modes
        if (
            old is not None
            and old[0] == buffers.counts
            and old[1].tobytes() == f.tobytes()
            and old[2].tobytes() == m.tobytes()
        ):
            out.append(None)
        else:
            out.append((buffers.counts, f.copy(), m.copy()))
    return out


def shifted(old, state):
    """Whether `state` is the cached state `old` with every key and handle moved by one and the
    same non-zero time offset (values, key counts and interpolations the same bits; times
    within float32 rounding of the offset, as Blender stores a moved key). A fit plays the
    keys' slerp at every time by the keys' time differences alone, so such a state is the fit
    of its keys shifted in time: every bound of the fit holds for it."""
    if old is None or old[0] != state[0] or old[2].tobytes() != state[2].tobytes():
        return False
    old_floats, floats = old[1], state[1]
    if not len(floats) or old_floats[1::2].tobytes() != floats[1::2].tobytes():
        return False
    before = old_floats[0::2].astype(np.float64)
    after = floats[0::2].astype(np.float64)
    offsets = after - before
    offset = offsets[0]
    if offset == 0:
        return False
    # float32 rounding of a moved time: half a float32 step at the larger magnitude, twice
    # over (the offset is itself read from a rounded time).
    step = float(np.spacing(np.float32(max(np.abs(before).max(), np.abs(after).max()))))
    return bool(np.abs(offsets - offset).max() <= step)


def _key_count(state):
    """The key count of a state whose four channels hold the same number of keys (above 0),
    else None."""
    counts = state[0]
    n = counts[0]
    return n if len(counts) == 4 and n > 0 and counts.count(n) == 4 else None


def _aligned(f, m):
    """Per set of stacked keys f (sets, 4, 3, n, 2) and modes m (sets, 4, n): whether its four
    channels hold keys at the same frames with the same interpolation at every key but the last."""
    frames = f[:, :, 0, :, 0]
    ok = (frames[:, 1:] == frames[:, :1]).all(axis=(1, 2))
    if m.shape[2] > 1:
        ok &= (m[:, 1:, :-1] == m[:, :1, :-1]).all(axis=(1, 2))
    return ok


def keys_of(state):
    """(floats (4, 3, n, 2), modes (4, n)) of a state whose four channels hold keys at the same
    frames with the same interpolation at every key but the last; None otherwise."""
    n = _key_count(state)
    if n is None:
        return None
    f = state[1].reshape(1, 4, 3, n, 2)
    m = state[2].reshape(1, 4, n)
    return (f[0], m[0]) if _aligned(f, m)[0] else None


def keys_of_many(states):
    """keys_of of each state (None where a state is None); the states of one key count are
    checked together (the keys returned are views of one stacked copy)."""
    out = [None] * len(states)
    groups = {}
    for i, state in enumerate(states):
        n = None if state is None else _key_count(state)
        if n is not None:
            groups.setdefault(n, []).append(i)
    for n, members in groups.items():
        if len(members) == 1:  # one set: no stacked copy
            out[members[0]] = keys_of(states[members[0]])
            continue
        f = np.stack([states[i][1] for i in members]).reshape(len(members), 4, 3, n, 2)
        m = np.stack([states[i][2] for i in members]).reshape(len(members), 4, n)
        for j in np.flatnonzero(_aligned(f, m)).tolist():
            out[members[j]] = (f[j], m[j])
    return out


def windows_of(olds, found):
    """window_of(old, f, m) of each pair of `olds` and `found` ((f, m) pairs); the pairs whose
    cached keys have the key count of the current ones are compared together."""
    out = [None] * len(found)
    known = keys_of_many(olds)
    groups = {}
    for i, (old, k, (f, m)) in enumerate(zip(olds, known, found, strict=True)):
        if k is not None and k[1].shape[1] == m.shape[1]:
            groups.setdefault(m.shape[1], []).append(i)
        else:
            out[i] = window_of(old, f, m)
    for members in groups.values():
        if len(members) == 1:  # one set: no stacked copy
            i = members[0]
            out[i] = window_of(olds[i], *found[i])
            continue
        f = np.stack([found[i][0] for i in members])
        m = np.stack([found[i][1] for i in members])
        of = np.stack([known[i][0] for i in members])
        om = np.stack([known[i][1] for i in members])
        for i, window in zip(members, _changed_windows(f, m, of, om), strict=True):
            out[i] = window
    return out


def _changed_windows(f, m, of, om):
    """Per set of stacked keys f (sets, 4, 3, n, 2) and modes m (sets, 4, n) against its cached
    ones of the same key count, of and om: the window of the keys that differ (None where none
    does); a changed key whose handles kept their offsets from it is not checked (window_of)."""
    n = m.shape[2]
    differs = (f.view(np.int32) != of.view(np.int32)).any(axis=(1, 2, 4))
    differs |= (m != om).any(axis=1)
    offsets = f[:, :, 1:] - f[:, :, :1]
    known_offsets = of[:, :, 1:] - of[:, :, :1]
    moved = (offsets != known_offsets).any(axis=(1, 2, 4))
    out = []
    for j in range(len(f)):
        changed = differs[j].nonzero()[0]
        if not len(changed):
            out.append(None)
            continue
        first, end = int(changed[0]), int(changed[-1]) + 1
        check = first + moved[j, first:end].nonzero()[0]
        out.append(_window(first, end, n, check))
    return out


def _window(first, end, n, check):
    """The window of the changed keys [first, end) of n: one key more on either side, at least
    two keys."""
    lo = max(first - 1, 0)
    hi = min(end + 1, n)
    if hi - lo < 2:
        lo = max(min(lo, n - 2), 0)
        hi = min(lo + 2, n)
    return Window(lo, hi, first, end, check)


def _rows(f, m):
    """One row per key: the bits of its co and handles on the four channels and its modes."""
    n = m.shape[1]
    bits = np.ascontiguousarray(f.transpose(2, 0, 1, 3)).reshape(n, 24).view(np.int32)
    return np.concatenate([bits, m.T.astype(np.int32)], axis=1)


class Window:
    """The keys [lo, hi) whose segments are refitted, the keys [first, end) that changed, and
    which of those may have handle types that are not FREE (`check`: None for all of them)."""

    __slots__ = ("lo", "hi", "first", "end", "check", "whole")

    def __init__(self, lo, hi, first, end, check=None, whole=False):
        self.lo, self.hi, self.first, self.end = lo, hi, first, end
        self.check, self.whole = check, whole


def whole(n):
    return Window(0, n, 0, n, None, True)


def window_of(old, f, m):
    """The window of a set: the keys that differ from the cached state `old` (the longest equal
    runs at both ends stay) and one key on either side, at least two keys; all keys when the
    cache cannot be compared. A changed key keeps its handle types (FREE) where the key count
    is the cache's and its handles keep their offsets from the key (what moving a key with its
    handles does); the others are checked."""
    n = m.shape[1]
    known = keys_of(old) if old is not None else None
    if known is None:
        return whole(n)
    of, om = known
    if om.shape[1] == n:
        return _changed_windows(f[None], m[None], of[None], om[None])[0]
    new_rows, old_rows = _rows(f, m), _rows(of, om)
    k = min(n, len(old_rows))
    differs = (new_rows[:k] != old_rows[:k]).any(axis=1)
    first = int(np.argmax(differs)) if differs.any() else k
    tail = (new_rows[::-1][: k - first] != old_rows[::-1][: k - first]).any(axis=1)
    same_tail = int(np.argmax(tail)) if tail.any() else k - first
    end = max(n - same_tail, first)
    return _window(first, end, n, np.arange(first, end))


def find_curves(action_id, path):
    collection = fcurves.fcurve_collection(action_id)
    if collection is None:
        return [None] * 4
    return [collection.find(path, index=i) for i in range(4)]


def channel_curves(collection, paths):
    """{data path: its F-curves of array index 0 to 3 (None where missing)} for every path of
    `paths` in `collection`: the curves collection.find gives (the first of a path and index).
    Where the paths are many beside the collection's length, one pass over the collection
    reads them, instead of four searches of it per path."""
    if collection is None:
        return {path: [None] * 4 for path in paths}
    if len(collection) > 16 * len(paths):
        return {path: [collection.find(path, index=i) for i in range(4)] for path in paths}
    found = {path: [None] * 4 for path in paths}
    for curve in collection:
        slots = found.get(curve.data_path)
        if slots is not None:
            index = curve.array_index
            if 0 <= index < 4 and slots[index] is None:
                slots[index] = curve
    return found


def problem(key, message):
    STATS.skipped += 1
    if PROBLEMS.get(key) != message:
        PROBLEMS[key] = message
        LAST_PROBLEM[0] = message
        print(f"orientkit live: {message}; nothing written")


def modal_running():
    """True while a modal operator (a transform drag) runs in any window; False where Blender
    does not list them (Window.modal_operators is 4.2+)."""
    wm = getattr(bpy.context, "window_manager", None)
    if wm is None:
        return False
    return any(len(getattr(window, "modal_operators", ())) for window in wm.windows)


def tolerance(scene=None):
    """The tolerance of live refits: the scene's (the sidebar's Tolerance, radians), else the
    add-on's default."""
    scene = scene if scene is not None else getattr(bpy.context, "scene", None)
    settings = getattr(scene, "orientkit", None) if scene is not None else None
    value = getattr(settings, "tolerance", None)
    return float(value) if value is not None else DEFAULT_TOLERANCE
