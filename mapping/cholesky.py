"""Sparse Cholesky factorisation of an information matrix, by CHOLMOD (through cvxopt).

The covariance columns (``mapping.covariance``) are solves with the information matrix
of a looped pose graph, whose factor fills in heavily; CHOLMOD's supernodal Cholesky with
its AMD ordering is several times faster there than scipy's SuperLU (docs/design.md
§6.11).
"""

from __future__ import annotations

import cvxopt  # type: ignore[import-untyped]  # cvxopt has no type stubs
import numpy as np
import scipy.sparse
from cvxopt import cholmod

from ontology.errors import InternalError


class SparseCholesky:
    """L Lᵀ = P A Pᵀ of a sparse symmetric positive definite A, for solves A X = B."""

    def __init__(self, matrix: scipy.sparse.spmatrix) -> None:
        """``matrix``: symmetric positive definite; only its lower triangle is read."""
        lower = scipy.sparse.tril(matrix, format="coo")
        self.size = matrix.shape[0]
        self._matrix = cvxopt.spmatrix(
            cvxopt.matrix(lower.data.astype(float)),
            cvxopt.matrix(lower.row.astype(np.int64)),
            cvxopt.matrix(lower.col.astype(np.int64)), (self.size, self.size))
        self._factor = cholmod.symbolic(self._matrix)
        try:
            cholmod.numeric(self._matrix, self._factor)
        except ArithmeticError as error:
            raise InternalError(f"the {self.size} x {self.size} information matrix is not "
                                f"positive definite ({error})") from error

    def solve(self, rhs: np.ndarray) -> np.ndarray:
        """X with A X = ``rhs`` ((size, k), left unchanged)."""
        solution = cvxopt.matrix(np.asfortranarray(rhs, dtype=float))
        cholmod.solve(self._factor, solution)
        return np.array(solution)
