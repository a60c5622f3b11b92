"""The LSCM system's solver candidates side by side, on the normal equations scanpost builds.

    pip install ".[bench]" && python benchmarks/bench_solvers.py [--faces 100000,1000000]
    (cholespy and pyamg are tried where they are installed)

For the wavy sheet of ``bench_lscm`` with two pinned vertices, the complex V×V Hermitian
system (C_f^H C_f) U = r is solved by

- ``superlu-mmd``: scipy's SuperLU in symmetric mode with its minimum-degree order
  (scanpost's solver before the nested-dissection order);
- ``superlu-nd``: the same with scanpost's nested-dissection order
  (:func:`postproc.geometry.flatten.dissection_order`), what ``lscm`` uses;
- ``cholespy``: CHOLMOD (bundled, with METIS) on the real 2V×2V form;
- ``pyamg-cg``: conjugate gradients on the real form, smoothed-aggregation AMG preconditioner,
  warm-started from the solution of the mesh with a quarter of the faces, to a relative
  residual of 1e-10 (at most 500 iterations).

Each prints its seconds (order and factor included, assembly not) and its conformal energy
against ``superlu-mmd``'s; the last line is ``ratio=<superlu-nd s / superlu-mmd s>`` at the
largest size.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))


def system(vertices: np.ndarray, faces: np.ndarray):
    """(normal (csc, complex), rhs, free mask, pinned complex positions) of the LSCM problem."""
    import scipy.sparse as sp

    from postproc.geometry.flatten import face_coefficients, far_boundary_pair

    pins = far_boundary_pair(vertices, faces)
    z_pin = np.zeros(len(vertices), dtype=np.complex128)
    z_pin[pins[1]] = np.linalg.norm(vertices[pins[1]] - vertices[pins[0]])
    free = np.ones(len(vertices), dtype=bool)
    free[pins] = False
    c = face_coefficients(vertices, faces)
    rows = np.repeat(np.arange(len(faces)), 3)
    cmat = sp.csr_matrix((c.ravel(), (rows, faces.ravel())), shape=(len(faces), len(vertices)))
    cf, cp = cmat[:, np.flatnonzero(free)], cmat[:, np.flatnonzero(~free)]
    return (cf.conj().T @ cf).tocsc(), -(cf.conj().T @ (cp @ z_pin[~free])), free, z_pin


def real_form(normal):
    """The real 2V×2V symmetric form [[A, −B], [B, A]] of A + iB, as COO arrays."""
    coo = normal.tocoo()
    n = normal.shape[0]
    ii = np.r_[coo.row, coo.row + n, coo.row, coo.row + n]
    jj = np.r_[coo.col, coo.col + n, coo.col + n, coo.col]
    return ii, jj, np.r_[coo.data.real, coo.data.real, -coo.data.imag, coo.data.imag]


def superlu(normal, rhs, order=None):
    from scipy.sparse.linalg import splu
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=1, user_api="blas"):
        if order is None:
            return splu(normal, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                        options=dict(SymmetricMode=True)).solve(rhs)
        rank = np.empty(len(order), dtype=np.int64)
        rank[order] = np.arange(len(order))
        lu = splu(normal[order][:, order].tocsc(), permc_spec="NATURAL", diag_pivot_thresh=0.0,
                  options=dict(SymmetricMode=True))
        return lu.solve(rhs[order])[rank]


def main(argv: list[str] | None = None) -> int:
    import scipy.sparse as sp
    from bench_lscm import wavy_grid

    from postproc.geometry.flatten import conformal_energy, dissection_order

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--faces", default="100000,1000000", help="comma-separated mesh sizes")
    args = ap.parse_args(argv)
    ratio = float("nan")
    for size in sorted(int(s) for s in args.faces.split(",")):
        vertices, faces = wavy_grid(size)
        normal, rhs, free, z_pin = system(vertices, faces)

        def energy(z_free: np.ndarray) -> float:
            z = z_pin.copy()
            z[free] = z_free
            return conformal_energy(vertices, faces, np.stack([z.real, z.imag], 1))

        index = np.cumsum(free) - 1
        edges = faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2)
        edges = index[edges[free[edges[:, 0]] & free[edges[:, 1]]]]
        results = {}
        t0 = time.perf_counter()
        results["superlu-mmd"] = (superlu(normal, rhs), time.perf_counter() - t0)
        t0 = time.perf_counter()
        results["superlu-nd"] = (superlu(normal, rhs, dissection_order(vertices[free], edges)),
                                 time.perf_counter() - t0)
        try:
            import cholespy
        except ImportError:
            print("cholespy: not installed")
        else:
            t0 = time.perf_counter()
            ii, jj, vals = real_form(normal)
            n = normal.shape[0]
            solver = cholespy.CholeskySolverD(2 * n, ii.astype(np.int32), jj.astype(np.int32), vals,
                                              cholespy.MatrixType.COO)
            x = np.zeros(2 * n)
            solver.solve(np.r_[rhs.real, rhs.imag], x)
            results["cholespy"] = (x[:n] + 1j * x[n:], time.perf_counter() - t0)
        try:
            import pyamg
        except ImportError:
            print("pyamg: not installed")
        else:
            from scipy.sparse.linalg import cg

            t0 = time.perf_counter()
            coarse_v, coarse_f = wavy_grid(max(1000, size // 4))
            c_normal, c_rhs, c_free, _ = system(coarse_v, coarse_f)
            c_z = np.zeros(len(coarse_v), dtype=np.complex128)
            c_z[c_free] = superlu(c_normal, c_rhs)
            # the coarse map on the fine vertices: nearest coarse vertex (the same sheet)
            from scipy.spatial import cKDTree

            guess = c_z[cKDTree(coarse_v).query(vertices[free])[1]]
            ii, jj, vals = real_form(normal)
            n = normal.shape[0]
            a = sp.csr_matrix((vals, (ii, jj)), shape=(2 * n, 2 * n))
            ml = pyamg.smoothed_aggregation_solver(a)
            x, info = cg(a, np.r_[rhs.real, rhs.imag], x0=np.r_[guess.real, guess.imag], rtol=1e-10,
                         maxiter=500, M=ml.aspreconditioner())
            results["pyamg-cg"] = (x[:n] + 1j * x[n:], time.perf_counter() - t0)
            if info:
                print(f"pyamg-cg: not converged after 500 iterations (info {info})")
        e_ref = energy(results["superlu-mmd"][0])
        print(f"{len(faces)} faces, {normal.shape[0]} unknowns")
        for name, (z, seconds) in results.items():
            print(f"  {name:<12} {seconds:7.2f} s  energy diff {(energy(z) - e_ref) / e_ref:+.2e}", flush=True)
        ratio = results["superlu-nd"][1] / results["superlu-mmd"][1]
    print(f"ratio={ratio:.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
