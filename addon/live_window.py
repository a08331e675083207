"""Live's windows for Euler and axis-angle sets (live_fitted): which keys a refit plans, and how
its keys are glued to the ones the curves hold.

A set whose curves hold Live's fit of its keys at the same tolerance (the cached state is one
Live wrote or found equal to its fit) is refitted over a window of its animator's keys around
the keys that changed (`window`), glued to the keys it holds outside (`glued`): equal, bit for
bit, to the whole refit of the same keys. That rests on two facts. The native fit keeps every
animator key and fits each segment between two of them from that segment's samples alone
(fit.hpp). The bake samples a segment from its two keys, its keyed turn and whether it is a spin
(is_wrap: the turns of the segments beside it), each row the equivalent nearest the row before
(and not on the sign the keys' chain of quaternion signs gives a sample: canonical_sign in
bake.cpp): so a segment's fit depends on the keys one before to two after it, and on the row at
its first key. The changed segments are then the segments next to a changed key and one more on
either side; the window holds one segment more again on either side (its own first and last
segment miss a neighbour), samples on the whole's grid (key frames on quarter frames), and is
glued at keys where it wrote the value the curves hold (the row the chain of samples passes
through is the same). The cached state must be a fit that kept every animator key's value: a
fit that writes a key's value at another turn (the chain of samples reaching it the other way
round) holds keys it was not fitted from, and their refit may differ anywhere, so the refit
after it is whole. Where any of that does not hold, the set is refitted whole. Not covered: the
fit's budget of inserted samples is the whole curve's (fit.hpp), which only a tolerance float32
cannot hold exhausts.
"""

import numpy as np

from . import sampling
from .live_cache import CACHE

# (action name, slot, data path) -> (state, tolerance): the cached states that are Live's fit of
# their keys at that tolerance (a window is glued only to such a state).
FITTED = {}


def mark_fitted(key, state, tol, kept):
    """The cached `state` is Live's fit at `tol` where the fit kept every animator key's value:
    its animator keys are then the keys it was fitted from, so a refit of them writes it again
    (a fit that moved a key's value by whole turns is followed by a whole refit)."""
    if kept:
        FITTED[key] = (state, tol)
    else:
        FITTED.pop(key, None)


def keeps_values(masks, planned, current):
    """Every animator key of the current buffers (those `masks` does not flag) is a planned key
    with the same value bits."""
    for mask, (co, *_), (c_co, *_) in zip(masks, planned, current, strict=True):
        frames, values = co[0::2], co[1::2].view(np.int32)
        mine = ~mask
        wanted, bits = c_co[0::2][mine], c_co[1::2].view(np.int32)[mine]
        at = np.minimum(np.searchsorted(frames, wanted), len(frames) - 1)
        if not ((frames[at] == wanted) & (values[at] == bits)).all():
            return False
    return True


class _Window:
    """A set's window: per channel the mask of keys the plan reads as absent (GENERATED ones
    and those outside the window), and the frames of the keys it is glued at (None: the first
    or last animator key is in the window, which then holds that end as the whole does)."""

    __slots__ = ("masks", "lo", "hi")

    def __init__(self, masks, lo, hi):
        self.masks, self.lo, self.hi = masks, lo, hi


def window(read, tol):
    """The _Window of a set whose cached state is Live's fit at `tol` (see the module doc), or
    None (refitted whole): no such state, no change found, or a window that is the whole."""
    old = CACHE.get(read.key)
    fitted = FITTED.get(read.key)
    if old is None or fitted is None or fitted[0] is not old or fitted[1] != tol:
        return None
    dirty = _changed_frames(old, read.state)
    if dirty is None:
        return None
    frames = [_state_frames(read.state, c) for c in range(len(read.curves))]
    mine = np.unique(np.concatenate([f[~m] for f, m in zip(frames, read.masks, strict=True)]))
    n = len(mine)
    if n < 2:
        return None
    # Segment j runs from key j to key j + 1; keys a and b are the last before and the first
    # after the changed frames; segments a - 1 to b change.
    a = int(np.searchsorted(mine, dirty[0], side="left")) - 1
    b = int(np.searchsorted(mine, dirty[1], side="right"))
    first, last = a - 2, b + 2
    lo = hi = None
    if first > 0:
        lo = mine[a - 1]
        # The window's samples on the whole's grid: both start on a quarter frame.
        grid = np.array([mine[0], mine[first]]) * sampling.SUBFRAMES
        if not (grid == np.round(grid)).all():
            return None
    else:
        first = 0
    if last < n - 1:
        hi = mine[b + 1]
    else:
        last = n - 1
    if lo is None and hi is None:
        return None
    start, end = mine[first], mine[last]
    masks = [m | (f < start) | (f > end) for f, m in zip(frames, read.masks, strict=True)]
    return _Window(masks, lo, hi)


def _state_frames(state, c):
    """The key frames (float64) of channel c of a live_cache state."""
    counts, floats, _ = state
    at = sum(n for n in counts[:c] if n > 0)
    n = counts[c]
    return floats[6 * at : 6 * at + 2 * n : 2].astype(np.float64)


def _changed_frames(old, new):
    """(first, last) frame of the keys (co, handles or interpolation) that differ between two
    live_cache states of one set, at their old and new frames; None where none differ or the
    channels keyed are not the same ones (a state lists absent channels with count -1)."""
    counts_old, counts_new = old[0], new[0]
    keyed = [n > 0 for n in counts_old]
    if keyed != [n > 0 for n in counts_new] or not any(keyed):
        return None
    found = []
    for c in np.flatnonzero(keyed).tolist():
        rows_old, frames_old = _key_rows(old, c)
        rows_new, frames_new = _key_rows(new, c)
        if len(rows_old) == len(rows_new):  # keys edited in place: compared by index
            differs = np.flatnonzero((rows_old != rows_new).any(axis=1))
            if len(differs):
                found += [frames_old[differs[[0, -1]]].min(), frames_old[differs[[0, -1]]].max()]
                found += [frames_new[differs[[0, -1]]].min(), frames_new[differs[[0, -1]]].max()]
            continue
        for rows, frames, others in (
            (rows_old, frames_old, rows_new),
            (rows_new, frames_new, rows_old),
        ):
            known = {row.tobytes() for row in others}
            found += [f for row, f in zip(rows, frames, strict=True) if row.tobytes() not in known]
    if not found:
        return None
    return min(found), max(found)


def _key_rows(state, c):
    """Channel c of a live_cache state: one row of bits per key (co, handles, interpolation)
    and the key frames."""
    counts, floats, modes = state
    at = sum(n for n in counts[:c] if n > 0)
    n = counts[c]
    block = floats[6 * at : 6 * at + 6 * n].view(np.int32).reshape(3, n, 2)
    rows = np.column_stack([block.transpose(1, 0, 2).reshape(n, 6), modes[at : at + n]])
    return rows, _state_frames(state, c)


def glued(window, planned, current):
    """Per channel the window's planned buffers between its glue keys and the current ones
    outside them: at the left glue key its left handle, at the right one its right handle and
    interpolation stay the curve's. None where a glue key is not a key of both with the same
    value bits (the chains of samples differ there: refit whole)."""
    out = []
    for (co, modes, left, right), (c_co, c_modes, c_left, c_right) in zip(
        planned, current, strict=True
    ):
        frames, c_frames = co[0::2], c_co[0::2]
        take = np.ones(len(modes), dtype=bool)
        before = np.zeros(len(c_modes), dtype=bool)
        after = np.zeros(len(c_modes), dtype=bool)
        glue = []
        for frame, side in ((window.lo, 0), (window.hi, 1)):
            if frame is None:
                continue
            i = np.flatnonzero(frames == np.float32(frame))
            j = np.flatnonzero(c_frames == np.float32(frame))
            if len(i) != 1 or len(j) != 1:
                return None
            i, j = int(i[0]), int(j[0])
            if co[2 * i + 1].view(np.int32) != c_co[2 * j + 1].view(np.int32):
                return None
            glue.append((i, j, side))
            if side == 0:
                take &= frames >= frames[i]
                before = c_frames < c_frames[j]
            else:
                take &= frames <= frames[i]
                after = c_frames > c_frames[j]
        modes, left, right = modes.copy(), left.copy(), right.copy()
        for i, j, side in glue:
            if side == 0:
                left[2 * i : 2 * i + 2] = c_left[2 * j : 2 * j + 2]
            else:
                right[2 * i : 2 * i + 2] = c_right[2 * j : 2 * j + 2]
                modes[i] = c_modes[j]
        pairs = np.repeat(take, 2)
        c_before, c_after = np.repeat(before, 2), np.repeat(after, 2)
        out.append(
            (
                np.concatenate([c_co[c_before], co[pairs], c_co[c_after]]),
                np.concatenate([c_modes[before], modes[take], c_modes[after]]),
                np.concatenate([c_left[c_before], left[pairs], c_left[c_after]]),
                np.concatenate([c_right[c_before], right[pairs], c_right[c_after]]),
            )
        )
    return out
