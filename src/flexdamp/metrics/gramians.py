"""Integrals of quadratic forms along the unsaturated closed loop (Lyapunov equations)."""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla
from numpy.typing import NDArray

from ..plant import Plant
from .forms import quadratic_forms

__all__ = ["BalancedSchur", "closed_loop_gramians", "loop_gramians", "lyapunov_many", "solve_lyapunov"]


class BalancedSchur:
    """One real Schur form of a balanced matrix, for every step that needs one.

    ``A_b = D^-1 A D`` with ``D`` a diagonal of powers of two (:func:`scipy.linalg.matrix_balance`,
    no permutation) and ``A_b = U T U'`` (SciPy's ``schur``, LAPACK's standardised real Schur
    form: 1x1 blocks and 2x2 blocks ``[[a, b], [c, a]]``, ``b c < 0``). A search decomposes each
    closed loop once and reads from it the eigenvalues (the design's stability check), the
    Lyapunov solutions (the indices, :meth:`lyapunov`) and the eigenvectors (the damping labels,
    :meth:`eigenvectors`), instead of an ``eigvals``, a ``schur`` and an ``eig`` of the same matrix.

    Parameters
    ----------
    A : ndarray
        Square matrix (a copy is kept as :attr:`matrix`, so a caller can check it is the one it means).
    """

    def __init__(self, A: NDArray) -> None:
        A = np.array(A, dtype=float)  # a copy: the caller's later edits cannot make it another matrix
        if A.size:
            _, (d, _) = sla.matrix_balance(A, permute=False, separate=True)
        else:
            d = np.ones(0)
        self.matrix = A
        self.d = d
        self.T, self.U = sla.schur(A / d[:, None] * d[None, :], output="real")
        self._eigenvalues: NDArray[np.complex128] | None = None

    def is_of(self, A: NDArray) -> bool:
        """Is this the form of ``A``, entry by entry (a caller's form is used only for its own matrix)?"""
        return self.matrix.shape == np.shape(A) and np.array_equal(self.matrix, A)

    @property
    def max_real(self) -> float:
        """Largest real part of the eigenvalues (the diagonal of the standardised form)."""
        return float(np.max(np.diag(self.T))) if self.T.size else -np.inf

    def _blocks(self) -> NDArray[np.int64]:
        """First row of each diagonal block (2x2 where the subdiagonal is nonzero; in the standardised
        form two such rows never touch)."""
        n = self.T.shape[0]
        second = np.zeros(n, dtype=bool)
        second[1:] = np.diag(self.T, -1) != 0  # the second row of a 2x2 block
        return np.nonzero(~second)[0]

    @property
    def eigenvalues(self) -> NDArray[np.complex128]:
        """Eigenvalues in the Schur form's order (``a +- i sqrt(|b| |c|)`` per 2x2 block, as LAPACK's ``dlanv2``)."""
        if self._eigenvalues is None:
            self._eigenvalues = self._read_eigenvalues()
        return self._eigenvalues.copy()

    def _read_eigenvalues(self) -> NDArray[np.complex128]:
        T = self.T
        lam = np.diag(T).astype(complex)
        k = np.nonzero(np.diag(T, -1) != 0)[0]  # first rows of the 2x2 blocks
        w = np.sqrt(np.abs(T[k, k + 1])) * np.sqrt(np.abs(T[k + 1, k]))
        lam[k] = T[k, k] + 1j * w
        lam[k + 1] = T[k, k] - 1j * w
        return lam

    def lyapunov(self, Cs: list[NDArray]) -> list[NDArray]:
        """Solve ``A X + X A' = C`` for every ``C`` in ``Cs`` (see :func:`lyapunov_many`)."""
        d, r, u = self.d, self.T, self.U
        trsyl = sla.get_lapack_funcs("trsyl", (r,))
        out = []
        for C in Cs:
            Cb = np.asarray(C, dtype=float) / d[:, None] / d[None, :]
            f = u.T.dot(Cb.dot(u))
            y, scale, info = trsyl(r, r, f, tranb="T")
            if info < 0:
                raise ValueError(f"?TRSYL: illegal value in argument {-info}")
            y *= scale
            out.append(u.dot(y).dot(u.T) * d[:, None] * d[None, :])
        return out

    def eigenvectors(self, keep: NDArray | None = None) -> tuple[NDArray[np.complex128], NDArray[np.complex128]]:
        """Eigenvalues and right eigenvectors of ``A`` (columns, unit 2-norm), like :func:`numpy.linalg.eig`.

        Back substitution in the quasi-triangular form (what LAPACK's ``dtrevc`` does), all the
        eigenvalues at once, block row by block row from the bottom; then ``x = D U y``.
        ``keep``: indices (into :attr:`eigenvalues`) of the eigenvectors wanted (default all).
        Near-equal eigenvalues get ``dtrevc``'s perturbation (``eps |lambda|``) in the divisor.
        """
        T = self.T
        n = T.shape[0]
        cols = np.arange(n) if keep is None else np.sort(np.asarray(keep, dtype=np.int64))
        lam = self.eigenvalues[cols]
        blocks = self._blocks()
        size = np.diff(np.append(blocks, n))
        bc = np.repeat(np.arange(len(blocks)), size)[cols]  # block of each wanted eigenvalue, ascending
        X = np.zeros((n, len(cols)), dtype=complex)
        eps = np.finfo(float).eps
        smin = np.maximum(eps * np.abs(lam), np.finfo(float).tiny / eps)
        for j in range(len(cols)):  # the eigenvector of the eigenvalue's own block
            s = blocks[bc[j]]
            if size[bc[j]] == 1:
                X[s, j] = 1.0
            else:  # [[a, b], [c, a]]: (b, lambda - a) is an eigenvector of the block
                X[s, j] = T[s, s + 1]
                X[s + 1, j] = lam[j] - T[s, s]
        first = np.searchsorted(bc, np.arange(len(blocks)), side="right")  # columns of blocks below b: first[b]:
        for b in range(len(blocks) - 1, -1, -1):
            j0 = first[b]
            if j0 == len(cols):
                continue
            s = blocks[b]
            lo = s + size[b]
            rhs = -(T[s:lo, lo:] @ X[lo:, j0:])
            mu, sm = lam[j0:], smin[j0:]
            if size[b] == 1:
                den = T[s, s] - mu
                X[s, j0:] = rhs[0] / np.where(np.abs(den) < sm, sm, den)
            else:
                a11, a12, a21, a22 = T[s, s] - mu, T[s, s + 1], T[s + 1, s], T[s + 1, s + 1] - mu
                det = a11 * a22 - a12 * a21
                det = np.where(np.abs(det) < sm * sm, sm * sm, det)
                X[s, j0:] = (a22 * rhs[0] - a12 * rhs[1]) / det
                X[s + 1, j0:] = (a11 * rhs[1] - a21 * rhs[0]) / det
        V = self.d[:, None] * (self.U @ X)
        V /= np.linalg.norm(V, axis=0)
        return lam, V


def lyapunov_many(A: NDArray, Cs: list[NDArray], schur: BalancedSchur | None = None) -> tuple[list[NDArray], float]:
    """Solve ``A X + X A' = C`` for every ``C`` in ``Cs`` with one Schur form of ``A``.

    ``A`` is first balanced, ``A_b = D^-1 A D`` with ``D`` a diagonal of powers of two
    (:func:`scipy.linalg.matrix_balance`, no permutation), and ``A_b X_b + X_b A_b' =
    D^-1 C D^-1`` is solved by SciPy's steps (real Schur form, ``trsyl``), ``X = D X_b D``.
    The scaling is exact, but the Schur form's backward error is ``eps ||A_b||`` instead
    of ``eps ||A||``: on the stiff motor plants, whose ``||A||`` is dominated by a few
    large entries, that is 1e5x less. On a 206-state closed loop the relative residual
    falls from 1e-8 to 1e-13 and ``J``, ``J_D`` come 100x closer to a 25-digit solution
    (4e-9); ``J_P``, ``J_R`` stay about 1e-5 of the initial energy off either way (the
    current is a small difference of large terms). The ``O(n^3)`` Schur decomposition is
    done once for all forms, or not at all when ``schur`` (a :class:`BalancedSchur` of
    this very ``A``, checked entry by entry) is given.

    Returns
    -------
    solutions : list of ndarray
    max_real : float
        Largest real part of the eigenvalues of ``A`` (the diagonal of LAPACK's
        standardised real Schur form).
    """
    A = np.asarray(A, dtype=float)
    if schur is None or not schur.is_of(A):
        schur = BalancedSchur(A)
    return schur.lyapunov(Cs), schur.max_real


def solve_lyapunov(A: NDArray, C: NDArray) -> NDArray[np.float64]:
    """Solve ``A X + X A' = C`` (balanced, see :func:`lyapunov_many`)."""
    return lyapunov_many(A, [C])[0][0]


def closed_loop_gramians(plant: Plant, K: NDArray, Q: NDArray, R: NDArray, names=None) -> dict[str, NDArray]:
    """``X`` per index with ``int_0^inf w'Ww dt = x0' X x0`` for ``V = -K x`` (no saturation).

    Solves ``Acl' X + X Acl + L' W L = 0`` with ``Acl = A - B K`` and ``L = [I; -K]``,
    all forms with one Schur decomposition of ``Acl'``.
    """
    forms = {k: W for k, W in quadratic_forms(plant, Q, R).items() if names is None or k in names}
    return loop_gramians(plant.A - plant.B @ K, K, forms)


def loop_gramians(Acl: NDArray, K: NDArray, forms: dict[str, NDArray]) -> dict[str, NDArray]:
    """``X`` per form ``W`` over ``w = [z; V]`` with ``int_0^inf w'Ww dt = z0' X z0`` along
    ``z' = Acl z``, ``V = -K z``: any linear loop (a plant under state feedback, or a plant and its
    compensator, :func:`~.augmented.augmented_gramians`)."""
    L = np.vstack([np.eye(Acl.shape[0]), -K])
    sols, max_real = lyapunov_many(Acl.T, [-(L.T @ W @ L) for W in forms.values()])
    if max_real >= 0:
        raise ValueError("closed loop is not asymptotically stable: the indices are infinite")
    return {name: 0.5 * (X + X.T) for name, X in zip(forms, sols)}
