"""Writes the QP files of qp_mat_scipy_test.cc with scipy.io.savemat into a folder.

Usage: write_scipy_round_trip.py FOLDER. Each problem has n = 3 and m = 2; P and A have
0, 1 or many nonzeros, written uncompressed (`NAME.mat`) and compressed (`NAME_z.mat`).
The corrupt ones hold a compressed-column structure scipy would not build itself.
"""

import sys

import numpy as np
import scipy.io
import scipy.sparse

P_MANY = np.array([[4.0, 1.0, 0.0], [1.0, 3.0, 0.5], [0.0, 0.5, 2.0]])
A_MANY = np.array([[1.0, 0.0, 2.0], [0.0, -3.0, 1.0]])


def one(shape, row, col, value):
    m = np.zeros(shape)
    m[row, col] = value
    return m


def problem(P, A):
    return {
        "P": scipy.sparse.csc_matrix(P),
        "q": np.array([1.0, -2.0, 0.5]),
        "A": scipy.sparse.csc_matrix(A),
        "l": np.array([-1.0, -np.inf]),
        "u": np.array([1.0, 4.0]),
        "r": 0.25,
    }


def corrupt(indptr=None, indices=None):
    """A problem whose A (2 × 3, nonzeros at (0,0), (1,0), (1,2)) is changed after
    scipy built it."""
    p = problem(P_MANY, np.array([[1.0, 0.0, 0.0], [2.0, 0.0, 3.0]]))
    A = p["A"]
    if indptr is not None:
        A.indptr = np.array(indptr, dtype=A.indptr.dtype)
    if indices is not None:
        A.indices = np.array(indices, dtype=A.indices.dtype)
        A.has_sorted_indices = True  # savemat would sort them otherwise
    return p


def main(folder):
    cases = {
        "nnz0": problem(np.zeros((3, 3)), np.zeros((2, 3))),
        "nnz1": problem(one((3, 3), 1, 1, 2.5), one((2, 3), 1, 2, -1.0)),
        "many": problem(P_MANY, A_MANY),
    }
    for name, p in cases.items():
        scipy.io.savemat(f"{folder}/{name}.mat", p)
        scipy.io.savemat(f"{folder}/{name}_z.mat", p, do_compression=True)
    # indptr [0, 2, 2, 3] is the valid one.
    bad = {
        "jc_from_1": corrupt(indptr=[1, 2, 2, 3]),
        "jc_decreasing": corrupt(indptr=[0, 2, 1, 3]),
        "ir_not_increasing": corrupt(indices=[1, 0, 1]),
        "ir_repeated": corrupt(indices=[1, 1, 1]),
        "ir_out_of_range": corrupt(indices=[0, 2, 1]),
    }
    for name, p in bad.items():
        scipy.io.savemat(f"{folder}/{name}.mat", p)


if __name__ == "__main__":
    main(sys.argv[1])
