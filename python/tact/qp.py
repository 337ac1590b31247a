"""solver-bench's recorded QPs from Python: ``load_recording`` reads a recording of format
``tact-solver-bench/3`` (or /2; solver-bench/README.md, solver-bench/src/format.rs) and gives every QP that
tact-qp's controller posed to Clarabel in it as numpy arrays (scipy sparse matrices on request), so
that any QP solver can be run on exactly the same problems (solver-bench/python/compare.py does).

Each QP is Clarabel's standard form, minimise ½xᵀPx + qᵀx subject to Ax + s = b, s ∈ K with K a
product of zero cones (rows with Ax = b) and nonnegative cones (rows with Ax ≤ b) in row order; the
same problem in OSQP's form is l ≤ Ax ≤ u. x = (u, slacks): the scaled torques u (τ = centre +
half_width ∘ u) first, then the problem's slacks.

Recordings are made by ``cargo run --release -p solver-bench -- record --out DIR`` (default folder
``target/solver-bench/recordings``).
"""

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Dict, Iterator, List, Optional, Tuple

import numpy as np

FORMAT = "tact-solver-bench/3"
# The QPs' layout is the same in both versions (/3 changed the QP problem's and inputs' form only).
FORMATS = ("tact-solver-bench/2", FORMAT)
OSQP_INFTY = 1e30

__all__ = ["FORMAT", "FORMATS", "QP", "Recording", "load_recording", "recordings"]


def _csc_dense(m: Dict[str, Any]) -> np.ndarray:
    out = np.zeros((m["nrows"], m["ncols"]))
    colptr, rowval, nzval = m["colptr"], m["rowval"], m["nzval"]
    for j in range(m["ncols"]):
        for k in range(colptr[j], colptr[j + 1]):
            out[rowval[k], j] += nzval[k]
    return out


def _csc_sparse(m: Dict[str, Any]):
    import scipy.sparse as sp

    return sp.csc_matrix(
        (np.asarray(m["nzval"], dtype=float), np.asarray(m["rowval"]), np.asarray(m["colptr"])),
        shape=(m["nrows"], m["ncols"]),
    )


@dataclass
class QP:
    """One QP of a recording, as Clarabel solved it in the recording run."""

    recording: str
    """The recording's name, e.g. ``tray-early-inattentive``."""
    cycle: int
    """The control cycle it belongs to (index into the recording's cycles)."""
    binding: bool
    """Whether a constraint bound the closed-loop torque in that cycle."""
    resolution: str
    """``strict`` (the cascade, levels in order) or ``weighted`` (level 1, then the weighted QP)."""
    problem: str
    """``hard``, ``safety``, ``task``, ``posture`` or ``weighted``."""
    P_upper: np.ndarray
    """P's upper triangle as stored (dense, n × n)."""
    q: np.ndarray
    A: np.ndarray
    """m × n, dense."""
    b: np.ndarray
    cones: List[Tuple[str, int]]
    """Row blocks in order: (``zero`` | ``nonnegative``, dim)."""
    l: np.ndarray
    u: np.ndarray
    clarabel: Dict[str, Any]
    """Clarabel's result in the recording run: ``status``, ``iterations``, ``solve_time_s``, ``x``
    (array), ``objective``."""
    _raw: Dict[str, Any] = field(default=None, repr=False)

    @property
    def n(self) -> int:
        return self.q.shape[0]

    @property
    def m(self) -> int:
        return self.b.shape[0]

    @property
    def P(self) -> np.ndarray:
        """P, symmetric (dense)."""
        return self.P_upper + np.triu(self.P_upper, 1).T

    def strictly_convex(self) -> bool:
        """Whether P is positive definite (a unique optimum), as solver-bench decides it
        (``ExportedQp::strictly_convex``): the Cholesky factor of P / max(diag P) has every pivot above
        1e-6."""
        P = self.P
        dmax = float(np.max(np.diag(P))) if self.n else 0.0
        if dmax <= 0.0:
            return False
        try:
            L = np.linalg.cholesky(P / dmax)
        except np.linalg.LinAlgError:
            return False
        return bool(np.all(np.diag(L) > 1e-6))

    def zero_rows(self) -> np.ndarray:
        """A boolean mask of the rows of the zero cones (equalities)."""
        mask = np.zeros(self.m, dtype=bool)
        row = 0
        for kind, dim in self.cones:
            if kind == "zero":
                mask[row : row + dim] = True
            row += dim
        return mask

    def standard_form(self):
        """(P, q, G, h, A_eq, b_eq), dense: minimise ½xᵀPx + qᵀx s.t. Gx ≤ h, A_eq x = b_eq (qpsolvers'
        form; G or A_eq is None when it has no row)."""
        eq = self.zero_rows()
        G, h = self.A[~eq], self.b[~eq]
        Ae, be = self.A[eq], self.b[eq]
        return (
            self.P,
            self.q,
            G if G.shape[0] else None,
            h if G.shape[0] else None,
            Ae if Ae.shape[0] else None,
            be if Ae.shape[0] else None,
        )

    def sparse(self):
        """(P upper triangle, A) as scipy CSC matrices with the recorded sparsity pattern (explicit zeros
        kept), as Clarabel holds them."""
        return _csc_sparse(self._raw["P"]), _csc_sparse(self._raw["A"])

    def objective(self, x) -> float:
        """½xᵀPx + qᵀx."""
        x = np.asarray(x, dtype=float)
        return float(0.5 * x @ self.P @ x + self.q @ x)

    def violation(self, x) -> float:
        """The largest violation of the rows at x: |Ax − b| on zero rows, max(Ax − b, 0) on the others."""
        r = self.A @ np.asarray(x, dtype=float) - self.b
        eq = self.zero_rows()
        worst = 0.0
        if eq.any():
            worst = max(worst, float(np.max(np.abs(r[eq]))))
        if (~eq).any():
            worst = max(worst, float(np.max(np.maximum(r[~eq], 0.0))))
        return worst


@dataclass
class Recording:
    """A recording: its run (what was simulated), the QP problem's constants, and its QPs."""

    path: Path
    run: Dict[str, Any]
    n: int
    task_dim: int
    problem: Dict[str, Any]
    cycles: int
    qp_cycles: int
    qps: List[QP]

    def __iter__(self) -> Iterator[QP]:
        return iter(self.qps)

    def __len__(self) -> int:
        return len(self.qps)


def _qp(name: str, cycle: Dict[str, Any], resolution: str, raw: Dict[str, Any]) -> QP:
    c = dict(raw["clarabel"])
    c["x"] = np.asarray(c["x"], dtype=float)
    return QP(
        recording=name,
        cycle=cycle["k"],
        binding=bool(cycle["binding"]),
        resolution=resolution,
        problem=raw["problem"],
        P_upper=_csc_dense(raw["P"]),
        q=np.asarray(raw["q"], dtype=float),
        A=_csc_dense(raw["A"]),
        b=np.asarray(raw["b"], dtype=float),
        cones=[(c_["type"], int(c_["dim"])) for c_ in raw["cones"]],
        l=np.asarray(raw["l"], dtype=float),
        u=np.asarray(raw["u"], dtype=float),
        clarabel=c,
        _raw=raw,
    )


def load_recording(path, resolutions=("strict", "weighted"), limit: Optional[int] = None) -> Recording:
    """Reads a solver-bench recording (``tact-solver-bench/3`` or ``/2``) and returns its QPs, in the order of the
    recording's QP cycles (each cycle's strict cascade, then its weighted QPs). ``resolutions`` selects
    the strict and/or weighted ones; ``limit`` keeps the first ``limit`` QPs. A file of another format
    raises ValueError."""
    path = Path(path)
    with open(path) as f:
        doc = json.load(f)
    if not isinstance(doc, dict) or doc.get("format") not in FORMATS:
        found = doc.get("format") if isinstance(doc, dict) else type(doc).__name__
        raise ValueError(
            f"{path}: not a solver-bench recording of format {' or '.join(FORMATS)} (format: {found!r})"
        )
    for r in resolutions:
        if r not in ("strict", "weighted"):
            raise ValueError(f"resolutions: {r!r} is neither 'strict' nor 'weighted'")
    name = doc["run"]["name"]
    qps: List[QP] = []
    for cycle in doc["qp_cycles"]:
        for r in resolutions:
            for raw in cycle[r]:
                qps.append(_qp(name, cycle, r, raw))
                if limit is not None and len(qps) >= limit:
                    break
        if limit is not None and len(qps) >= limit:
            break
    return Recording(
        path=path,
        run=doc["run"],
        n=doc["n"],
        task_dim=doc["task_dim"],
        problem=doc["problem"],
        cycles=len(doc["cycles"]),
        qp_cycles=len(doc["qp_cycles"]),
        qps=qps,
    )


def recordings(folder) -> List[Path]:
    """The recordings (``*.json``) in ``folder``, by name."""
    return sorted(Path(folder).glob("*.json"))
