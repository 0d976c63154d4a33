"""Plain references for the simulator's kernels: navfn's propagation and path, ray casting."""

from __future__ import annotations

import math

import numpy as np

from dwatune.simulate.navfn import COST_NEUTRAL, COST_OBS, INVSQRT2, POT_HIGH, PRIORITYBUFSIZE


def navfn_potential(
    cost: np.ndarray, source: tuple[int, int], target: tuple[int, int]
) -> np.ndarray:
    """navfn's setupNavFn + propNavFnDijkstra(atStart=True), line by line, in Python lists."""
    ny, nx = cost.shape
    ns = nx * ny
    c = [int(v) for v in cost.reshape(-1)]
    f32 = np.float32
    pot = [f32(POT_HIGH)] * ns
    pending = [False] * ns
    blocks: dict[str, list[int]] = {"cur": [], "next": [], "over": []}

    def push(name: str, n: int) -> None:
        if (
            0 <= n < ns
            and not pending[n]
            and c[n] < COST_OBS
            and len(blocks[name]) < PRIORITYBUFSIZE
        ):
            blocks[name].append(n)
            pending[n] = True

    def update(n: int, cur_t: np.float32) -> None:
        left, right, up, down = pot[n - 1], pot[n + 1], pot[n - nx], pot[n + nx]
        tc = left if left < right else right
        ta = up if up < down else down
        if c[n] >= COST_OBS:
            return
        hf = f32(c[n])
        dc = f32(tc - ta)
        if dc < 0:
            dc, ta = f32(-dc), tc
        if dc >= hf:
            new = f32(ta + hf)
        else:
            d = f32(dc / hf)
            new = f32(
                ta + f32(hf * f32(-0.2301 * float(d) * float(d) + 0.5307 * float(d) + 0.7040))
            )
        if not new < pot[n]:
            return
        pot[n] = new
        name = "next" if new < cur_t else "over"
        for m in (n - 1, n + 1, n - nx, n + nx):
            if pot[m] > f32(new + f32(INVSQRT2 * float(c[m]))):
                push(name, m)

    pot[source[1] * nx + source[0]] = f32(0.0)
    s = source[1] * nx + source[0]
    for m in (s + 1, s - 1, s - nx, s + nx):
        push("cur", m)
    cur_t = f32(COST_OBS)
    t = target[1] * nx + target[0]
    for _ in range(max(nx * ny // 20, nx + ny)):
        if not blocks["cur"] and not blocks["next"]:
            break
        for n in blocks["cur"]:
            pending[n] = False
        for n in list(blocks["cur"]):
            update(n, cur_t)
        blocks["cur"], blocks["next"] = blocks["next"], []
        if not blocks["cur"]:
            cur_t = f32(cur_t + f32(2 * COST_NEUTRAL))
            blocks["cur"], blocks["over"] = blocks["over"], []
        if pot[t] < POT_HIGH:
            break
    return np.asarray(pot, dtype=np.float32).reshape(ny, nx)


def descend(pot: np.ndarray, start: tuple[int, int], source: tuple[int, int]) -> np.ndarray:
    """Steepest descent over the 8 neighbours, as navfn's grid-following path."""
    ny, nx = pot.shape
    x, y = start
    out = []
    for _ in range(4 * nx):
        if pot[y, x] < COST_NEUTRAL:
            out.append(source)
            return np.asarray(out, dtype=np.int64).reshape(-1, 2)
        if y == 0 or y * nx + x > nx * ny - nx:
            break
        out.append((x, y))
        best, best_p = (x, y), pot[y, x]
        for dy, dx in ((-1, -1), (-1, 0), (-1, 1), (0, -1), (0, 1), (1, -1), (1, 0), (1, 1)):
            if pot[y + dy, x + dx] < best_p:
                best, best_p = (x + dx, y + dy), pot[y + dy, x + dx]
        if best == (x, y):
            break
        x, y = best
    return np.zeros((0, 2), dtype=np.int64)


def cast(
    occupied: np.ndarray, res: float, pose: np.ndarray, angles: np.ndarray, range_max: float
) -> np.ndarray:
    """Ray against every occupied cell's square (slab method); the nearest entry wins."""
    rows, cols = np.nonzero(occupied)
    out = []
    for a in angles:
        dx, dy = math.cos(pose[2] + a), math.sin(pose[2] + a)
        best = math.inf
        for j, i in zip(rows, cols, strict=True):
            lo, hi = 0.0, range_max
            ok = True
            for p, d, c in ((pose[0], dx, i), (pose[1], dy, j)):
                if d == 0.0:
                    if not c * res <= p < (c + 1) * res:
                        ok = False
                    continue
                t1, t2 = (c * res - p) / d, ((c + 1) * res - p) / d
                lo, hi = max(lo, min(t1, t2)), min(hi, max(t1, t2))
            if ok and lo <= hi:
                best = min(best, lo)
        out.append(best)
    return np.asarray(out)
