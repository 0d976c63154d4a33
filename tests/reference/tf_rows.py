"""The rules by which a tf buffer keeps edges from rows of transforms, on frame names, with plain
loops: the reference for ``TfBuffer.from_rows`` (which works on frame codes, vectorised)."""

from __future__ import annotations


def edges_from_rows(times, parent, child, poses, static):
    """The edges kept from rows given as equal-length lists (row ``i``: ``parent[i] ->
    child[i]`` at ``times[i]`` with pose ``poses[i]``, ``static[i]`` if it is on /tf_static).

    Returns ``(edges, dropped)``: ``edges`` as ``(parent, child, static, times, poses)`` in the
    order they are kept, ``dropped`` as ``(child, parent dropped, parent kept)`` in turn.
    """
    rows_of = {}  # (parent, child) -> its rows, pairs in the order first seen
    for i in range(len(times)):
        key = (parent[i], child[i])
        if key not in rows_of:
            rows_of[key] = []
        rows_of[key].append(i)
    # most rows first; pairs with as many rows stay in the order first seen (a stable sort)
    ranked = sorted(rows_of, key=lambda key: -len(rows_of[key]))
    kept_parent = {}
    edges, dropped = [], []
    for par, chi in ranked:
        if chi in kept_parent:
            dropped.append((chi, par, kept_parent[chi]))
            continue
        rows = rows_of[(par, chi)]
        is_static = False
        for i in rows:
            if static[i]:
                is_static = True
        if is_static:
            rows = [i for i in rows if static[i]]
        rows = sorted(rows, key=lambda i: times[i])  # stable: equal times stay in row order
        kept_parent[chi] = par
        edges.append((par, chi, is_static, [times[i] for i in rows], [poses[i] for i in rows]))
    return edges, dropped
