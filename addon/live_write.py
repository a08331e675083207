"""Live's writes of a refitted window: values and FREE handles through foreach_set, handle types
key by key only where they may not be FREE (see live.py for the whole design)."""

import numpy as np

from .live_cache import ATTRS, CACHE, PROBLEMS, STATS, problem, read_state


def write_fast(item, fitted):
    """Write one set's whole refit (load, enable, an owner first seen, a window a negated key
    extended): values and FREE handles of every key through one foreach_set of co, handle_left
    and handle_right per F-curve; the sides not orientkit's keep what they hold (negated with a
    negated key). The changed keys it knows of (`check`) get FREE types first, key by key; then
    the F-curves are updated and read back, and a FREE side that Blender recalculated (its type
    was not FREE) gets the FREE type, key by key, and is written once more; the cache takes what
    the F-curves hold in the end. A refit that would write what the curves hold already writes
    nothing. Returns whether it wrote."""
    w = item.window
    n = item.keys[1].shape[1]
    f, new, free_left, free_right = _refitted([(item, fitted)], n, w.lo, w.hi)
    f, new = f[0], new[0]
    if new.view(np.int32).tobytes() == f.view(np.int32).tobytes():
        # The curves hold their refit already (a fitted file opened): nothing to write.
        PROBLEMS.pop(item.key, None)
        CACHE[item.key] = item.state
        return False
    free = np.zeros((3, n), dtype=bool)
    free[1, w.lo : w.hi] = free_left[0]
    free[2, w.lo : w.hi] = free_right[0]
    free[0] = True
    if w.check is not None and len(w.check):  # changed keys: a type Blender may not recalc
        _free_types(item.curves, w.check, free[1, w.check], free[2, w.check])
    for attempt in range(2):
        for c, curve in enumerate(item.curves):
            points = curve.keyframe_points
            for k, name in enumerate(ATTRS):
                points.foreach_set(name, new[c, k].ravel())
            curve.update()
        state = read_state(item.curves)
        stored = state[1].reshape(4, 3, n, 2)
        wrong = (stored != new).any(axis=3) & free[None]  # (4, 3, n)
        if not wrong.any() or attempt == 1:
            break
        for c, curve in enumerate(item.curves):
            points = curve.keyframe_points
            for i in np.flatnonzero(wrong[c, 1]):
                points[int(i)].handle_left_type = "FREE"
            for i in np.flatnonzero(wrong[c, 2]):
                points[int(i)].handle_right_type = "FREE"
    PROBLEMS.pop(item.key, None)
    CACHE[item.key] = state
    STATS.refits += 1
    return True


def write_fast_many(done):
    """Write each (item, fitted) pair of `done`: a whole refit by write_fast, the windows of
    changed keys by _write_windows, those that span the same keys [lo, hi) of the same key count
    with one native result computed together in stacked arrays. Returns the items written."""
    written = []
    groups = {}
    for item, fitted in done:
        w = item.window
        if w.whole:
            try:
                if write_fast(item, fitted):
                    written.append(item)
            except Exception as ex:  # noqa: BLE001 - one owner's failure never stops the rest
                problem(item.key, f"{item.key[0]}: {item.key[2]}: {ex}")
        else:
            n = item.keys[1].shape[1]
            groups.setdefault((n, w.lo, w.hi, id(fitted[0])), []).append((item, fitted))
    for (n, lo, hi, _result), group in groups.items():
        _write_windows(group, n, lo, hi, written)
    return written


def _refitted(group, n, lo, hi):
    """The keys of the sets of `group` ((item, fitted) pairs of sets of n keys, one native
    result, each refitted on keys [lo, hi)) as they hold them, `f`, and as refitted, `new`
    (both (sets, 4 curves, 3 attributes, n, 2)), with the FREE sides of the window's keys,
    `free_left` and `free_right` ((sets, hi - lo)): the values and FREE handles are the
    result's, the sides not orientkit's keep what they hold (negated with a negated key)."""
    result = group[0][1][0]
    size = hi - lo
    rows = np.stack([np.arange(a, a + size) for _, (_, a, _b, _, _) in group])
    keys_in = np.stack([np.arange(k0, k0 + size) for _, (_, _, _, k0, _) in group])
    f = np.stack([item.keys[0] for item, _ in group])
    new = f.copy()
    free_left = result.free_left[rows]
    free_right = result.free_right[rows]
    if lo > 0:
        free_left[:, 0] = False
    if hi < n:
        free_right[:, -1] = False
    sign = np.where(result.flipped[keys_in], np.float32(-1.0), np.float32(1.0))
    new[:, :, 0, lo:hi, 1] = result.values[rows].transpose(0, 2, 1)
    for side, handles, free in (
        (1, result.handle_left[rows], free_left),
        (2, result.handle_right[rows], free_right),
    ):
        part = new[:, :, side, lo:hi]  # (sets, 4, keys, 2): a view of this side's handles
        part[..., 1] *= sign[:, None, :]  # every side negated with its key; FREE ones set next
        part[...] = np.where(free[:, None, :, None], handles.transpose(0, 2, 1, 3), part)
    return f, new, free_left, free_right


def _write_windows(group, n, lo, hi, written):
    """Write the windows [lo, hi) of changed keys of the sets of `group` (see _refitted): the
    changed keys whose handle types may not be FREE (a new key, a type the animator changed)
    are read and set key by key; only the attributes whose bits change are set (foreach_set
    runs no update of its own, and nothing else recalculates handles), so the cache takes what
    was written."""
    f, new, free_left, free_right = _refitted(group, n, lo, hi)
    same = (new.view(np.int32) == f.view(np.int32)).all(axis=(3, 4))  # (sets, 4 curves, 3 attrs)
    for j, (item, _fitted) in enumerate(group):
        try:
            check = item.window.check
            check = check[(check >= lo) & (check < hi)]
            if len(check):
                _free_types(item.curves, check, free_left[j, check - lo], free_right[j, check - lo])
            for c, curve in enumerate(item.curves):
                points = curve.keyframe_points
                for k, name in enumerate(ATTRS):
                    if not same[j, c, k]:
                        points.foreach_set(name, new[j, c, k].ravel())
        except Exception as ex:  # noqa: BLE001 - one owner's failure never stops the rest
            problem(item.key, f"{item.key[0]}: {item.key[2]}: {ex}")
            continue
        PROBLEMS.pop(item.key, None)
        CACHE[item.key] = (item.state[0], new[j].ravel(), item.state[2])
        STATS.refits += 1
        written.append(item)


def _free_types(curves, indices, left, right):
    """FREE handle types on the keys `indices` of every curve, on the sides flagged in
    `left` and `right` (one flag per index), each read first and set only where it is not."""
    for curve in curves:
        points = curve.keyframe_points
        for i, on_left, on_right in zip(indices.tolist(), left, right, strict=True):
            point = points[i]
            if on_left and point.handle_left_type != "FREE":
                point.handle_left_type = "FREE"
            if on_right and point.handle_right_type != "FREE":
                point.handle_right_type = "FREE"
