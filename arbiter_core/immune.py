"""The immune-network maths of Whitbrook, Aickelin and Garibaldi (Eqs. 3 and 6-14).

:func:`idiotypic_step` is one step of the idiotypic network, Eqs. 6-13 line by
line; :func:`strength_of_match` (Eq. 6) and :func:`ranked` are shared with the
probabilistic arbiters; :func:`reinforce` is Eq. 14.

Sums over antibodies or antigens are taken left to right (:func:`row_sums`,
:func:`total_of`), the order of the compiled kernel
(:func:`arbiter_core.kernels.idiotypic`) that runs :func:`idiotypic_step` unless
``ARBITER_KERNELS=numpy``: both give the same bits.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

from . import kernels
from .errors import ArbiterInputError
from .network import ImmuneNetwork, Presentation, Selection
from .validation import check_index, check_number

#: G's value for the dominant antigen where P[i, d] > 0 (Eq. 3).
DOMINANT_WEIGHT = 2.0
#: G's value for every other presenting antigen (Eq. 3).
PRESENTING_WEIGHT = 0.25


def antigen_array(paratope: np.ndarray, presentation: Presentation) -> np.ndarray:
    """G of Eq. 3: 2 for the dominant antigen where P[i, d] > 0 (else 0), 0.25 for
    the other presenting antigens, 0 for antigens not presenting."""
    G = np.zeros_like(paratope)
    others = [j for j in presentation.presenting if j != presentation.dominant]
    if others:
        G[:, others] = PRESENTING_WEIGHT
    d = presentation.dominant
    G[:, d] = np.where(paratope[:, d] > 0, DOMINANT_WEIGHT, 0.0)
    return G


def strength_of_match(paratope: np.ndarray, presentation: Presentation) -> np.ndarray:
    """S1 of Eq. 6: sum_j P[i, j] G[i, j], the match of each antibody to the antigens."""
    return _match(paratope, presentation)


def ranked(scores: np.ndarray) -> np.ndarray:
    """Antibody indices by descending score, lowest index first on ties (rank 0 = alpha)."""
    return np.argsort(-scores, kind="stable")


class IdiotypicStep(NamedTuple):
    """Every intermediate of one idiotypic step, for inspection and tests.

    ``memory`` is the share of the new concentrations carried over from C(t): the
    sum over i of min((1 - h k2) C_i(t), C_i(t+1)) over the sum of C_i(t+1), with
    C(t+1) the Eq. 11 values clamped at 0, before Eq. 13 (0 when all are 0).
    """

    S1: np.ndarray
    alpha: int
    H: np.ndarray
    S2: np.ndarray
    S3: np.ndarray
    Sg: np.ndarray
    concentrations: np.ndarray
    beta: int
    memory: float


def idiotypic_step(network: ImmuneNetwork, presentation: Presentation,
                   b: float, k1: float, k2: float, *, h: float = 1.0,
                   total: float | None = None) -> IdiotypicStep:
    """One step of the idiotypic network (Eqs. 6-13); does not modify ``network``.

    Eq. 11 is integrated with step ``h``: C(t+1) = C(t) + h (b Sg(t) - k2 C(t)).
    After Eq. 13 the concentrations are scaled to sum to ``total`` (N when None;
    1 is Eq. 13 literally). S2 and S3 use the concentrations from before this step.
    The compiled kernel runs it unless ``ARBITER_KERNELS=numpy``; the code below is its oracle.
    """
    P, I, C = network.paratope, network.idiotope, network.concentrations
    N = P.shape[0]
    total = N if total is None else total
    if kernels.COMPILED:
        return _compiled_step(P, I, C, presentation, float(b), float(k1), float(k2), float(h), float(total))
    S1 = _match(P, presentation)                         # Eq. 6 (with G of Eq. 3)
    alpha = _argmax(S1)                                  # Eq. 6: alpha, lowest index on ties
    H = S1 > 0                                           # competing antibodies: nonzero match ...
    H[alpha] = False                                     # ... other than alpha
    cc = H * (C * C[alpha])                              # H_i C(x_i) C(x_alpha)
    S2 = row_sums(I * P[alpha]) * cc                     # Eq. 7: sum_m P[alpha, m] I[i, m] H_i C_i C_alpha
    S3 = row_sums((1.0 - P) * I[alpha]) * cc             # Eq. 8: sum_p (1 - P[i, p]) I[alpha, p] H_i C_i C_alpha
    Sg = S1 - k1 * S2 + S3                               # Eq. 9
    C_next = C + (h * b) * Sg - (h * k2) * C             # Eq. 11 with step h: C + h (b Sg - k2 C)
    np.maximum(C_next, 0.0, out=C_next)                  # a concentration cannot be negative
    grown = total_of(C_next)
    if grown > 0 and grown != np.inf:
        memory = float(total_of(np.minimum((1.0 - h * k2) * C, C_next)) / grown)  # carried share
        C_next /= grown                                  # Eq. 13 ...
        C_next *= total                                  # ... scaled so the sum is `total`
    elif grown == 0:
        memory = 0.0
        C_next = np.full(N, total / N)                   # every antibody died out: start again
    else:
        _overflow()
    beta = _argmax(C_next)                               # Eq. 12: beta, lowest index on ties
    return IdiotypicStep(S1, alpha, H, S2, S3, Sg, C_next, beta, memory)


def _overflow() -> None:
    raise ArbiterInputError(
        "idiotypic step: concentrations became NaN or inf; expected finite paratope, "
        "idiotope and concentrations (and b small enough not to overflow)")


#: The presenting antigens other than the dominant one, ascending, per presentation.
_OTHERS: dict[Presentation, np.ndarray] = {}


def _others(presentation: Presentation) -> np.ndarray:
    hit = _OTHERS.get(presentation)
    if hit is None:
        if len(_OTHERS) > 4096:
            _OTHERS.clear()
        d = presentation.dominant
        hit = _OTHERS[presentation] = np.array(sorted(j for j in presentation.presenting if j != d),
                                               dtype=np.int64)
    return hit


def _compiled_step(P: np.ndarray, I: np.ndarray, C: np.ndarray, presentation: Presentation,
                   b: float, k1: float, k2: float, h: float, total: float) -> IdiotypicStep:
    S1, alpha, H, S2, S3, Sg, C_next, beta, memory, ok = kernels.idiotypic(
        P, I, C, presentation.dominant, _others(presentation), b, k1, k2, h, total)
    if not ok:
        _overflow()
    return IdiotypicStep(S1, alpha, H, S2, S3, Sg, C_next, beta, memory)


class Choice(NamedTuple):
    """What an arbiter needs from one idiotypic step: alpha, beta, C(t+1) and the memory share."""

    alpha: int
    beta: int
    concentrations: np.ndarray
    memory: float


def idiotypic_choice(network: ImmuneNetwork, presentation: Presentation,
                     b: float, k1: float, k2: float, *, h: float = 1.0,
                     total: float | None = None) -> Choice:
    """:func:`idiotypic_step`'s alpha, beta, concentrations and memory, without the other
    intermediates (the compiled kernel then hands fewer arrays back to Python)."""
    if not kernels.COMPILED:
        step = idiotypic_step(network, presentation, b, k1, k2, h=h, total=total)
        return Choice(step.alpha, step.beta, step.concentrations, step.memory)
    P, C = network.paratope, network.concentrations
    N = P.shape[0]
    C_next = np.empty(N)
    alpha, beta, memory, ok = kernels.idiotypic_into(
        P, network.idiotope, C, presentation.dominant, _others(presentation), float(b), float(k1),
        float(k2), float(h), float(N if total is None else total), C_next)
    if not ok:
        _overflow()
    return Choice(alpha, beta, C_next, memory)


def row_sums(A: np.ndarray) -> np.ndarray:
    """sum_j A[i, j] for each row, added left to right (the compiled kernels' order)."""
    return np.add.accumulate(A, axis=1)[:, -1]


def total_of(values: np.ndarray) -> float:
    """The sum of ``values``, added left to right (the compiled kernels' order)."""
    return float(np.add.accumulate(values)[-1])


def _match(P: np.ndarray, presentation: Presentation) -> np.ndarray:
    """S1 = sum_j P[i, j] G[i, j] without building G (the hot path of Eq. 6).

    G[i, d] P[i, d] is 2 P[i, d] where P[i, d] > 0 and 0 where P[i, d] = 0, i.e.
    2 P[i, d] either way since P >= 0; the other presenting columns weigh 0.25.
    """
    d = presentation.dominant
    others = _others(presentation)
    if kernels.COMPILED:
        S1 = np.empty(P.shape[0])
        kernels.match_into(P, d, others, S1)
        return S1
    S1 = DOMINANT_WEIGHT * P[:, d]
    if len(others) == 1:
        S1 += PRESENTING_WEIGHT * P[:, others[0]]
    elif len(others):
        S1 += PRESENTING_WEIGHT * row_sums(P[:, others])
    return S1


def _argmax(values: np.ndarray) -> int:
    """Index of the largest value, lowest index on ties (faster than np.argmax on 16 values)."""
    as_list = values.tolist()
    return as_list.index(max(as_list))


def check_presentation(network: ImmuneNetwork, presentation: Presentation) -> None:
    """Raise :class:`ArbiterInputError` unless ``presentation`` fits ``network``."""
    L = network.paratope.shape[1]
    for j in presentation.presenting:
        if not 0 <= j < L:
            raise ArbiterInputError(f"presentation: antigen index {j} out of range, expected 0..{L - 1}")


def reinforce(network: ImmuneNetwork, selection: Selection | int, dominant: int, tau: float,
              *, p_max: float = 1.0) -> float:
    """Eq. 14: P[chosen, d] <- min(p_max, max(0, P[chosen, d] + tau)); returns the new value.

    Also records ``tau`` as ``network.last_tau`` so the next selection can see the
    previous iteration's RL outcome.
    """
    N, L = network.paratope.shape
    chosen = check_index("chosen", selection.chosen if isinstance(selection, Selection) else selection, N,
                         "antibody index")
    dominant = check_index("dominant", dominant, L, "antigen index")
    tau = check_number("tau", tau)
    value = min(p_max, max(0.0, network.paratope[chosen, dominant] + tau))
    network.paratope[chosen, dominant] = value
    network.last_tau = tau
    return value
