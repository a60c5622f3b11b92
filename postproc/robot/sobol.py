"""The Sobol low-discrepancy sequence in three dimensions, unscrambled, for the placement
search: the same points as ``scipy.stats.qmc.Sobol(3, scramble=False)`` (Joe and Kuo's
direction numbers, points in Gray-code order), without importing ``scipy.stats`` (a second
of the main job's start-up)."""

from __future__ import annotations

import numpy as np

#: bits of each coordinate: 2**30 points before the sequence repeats
BITS = 30


def _directions() -> np.ndarray:
    """(3, BITS) direction integers: the first coordinate the van der Corput sequence, the
    second and third from the primitive polynomials x + 1 and x² + x + 1 with initial
    numbers (1) and (1, 3)."""
    v = np.zeros((3, BITS), dtype=np.int64)
    for d, (s, a, first) in enumerate(((0, 0, ()), (1, 0, (1,)), (2, 1, (1, 3)))):
        m = [1] * BITS if s == 0 else list(first)
        for k in range(len(m), BITS):  # m_k = m_{k-s} ⊕ 2^s m_{k-s} ⊕ Σ_j a_j 2^j m_{k-j}
            x = m[k - s] ^ (m[k - s] << s)
            for j in range(1, s):
                if (a >> (s - 1 - j)) & 1:
                    x ^= m[k - j] << j
            m.append(x)
        v[d] = [m[k] << (BITS - 1 - k) for k in range(BITS)]
    return v


def sobol3(start: int, count: int) -> np.ndarray:
    """(count, 3) the points ``start`` … ``start + count − 1`` of the sequence, in [0, 1)."""
    v = _directions()
    x = np.zeros(3, dtype=np.int64)
    gray = start ^ (start >> 1)  # the point at ``start``: its Gray code's directions
    for k in range(BITS):
        if (gray >> k) & 1:
            x ^= v[:, k]
    out = np.empty((count, 3), dtype=np.int64)
    for i in range(count):
        out[i] = x
        n = start + i
        x = x ^ v[:, (~n & (n + 1)).bit_length() - 1]  # the lowest zero bit of n
    return out / float(1 << BITS)
