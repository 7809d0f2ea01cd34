"""Stereo pairing by timestamp: the rule of the C++ reader (core/session.cc, Session::Pairs), so a
session pairs the same way in every command: each left frame with the right frame nearest in time
when the two are each other's nearest neighbours and |t_right - t_left| <= tolerance."""
from bisect import bisect_left


def _nearest(times, t):
    j = bisect_left(times, t)
    if j == len(times):
        return j - 1
    if j > 0 and t - times[j - 1] <= times[j] - t:
        return j - 1
    return j


def pair(left, right, tolerance_ns):
    """Pairs (i, j) of indices into the sorted timestamp lists `left` and `right`."""
    pairs = []
    if not left or not right:
        return pairs
    for i, t in enumerate(left):
        j = _nearest(right, t)
        if _nearest(left, right[j]) != i:
            continue
        if abs(right[j] - t) <= tolerance_ns:
            pairs.append((i, j))
    return pairs


def nearest_dt_ns(times, t):
    """Signed distance to the nearest entry of the sorted list `times` (None when empty)."""
    if not times:
        return None
    return times[_nearest(times, t)] - t
