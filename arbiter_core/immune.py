"""The immune-network maths of Whitbrook, Aickelin and Garibaldi (Eqs. 3 and 6-14).

:func:`idiotypic_step` is one step of the idiotypic network, Eqs. 6-13 line by
line; :func:`strength_of_match` (Eq. 6) and :func:`ranked` are shared with the
probabilistic arbiters; :func:`reinforce` is Eq. 14.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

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
    """
    P, I, C = network.paratope, network.idiotope, network.concentrations
    N = P.shape[0]
    total = N if total is None else total
    S1 = _match(P, presentation)                         # Eq. 6 (with G of Eq. 3)
    alpha = _argmax(S1)                                  # Eq. 6: alpha, lowest index on ties
    H = S1 > 0                                           # competing antibodies: nonzero match ...
    H[alpha] = False                                     # ... other than alpha
    cc = H * (C * C[alpha])                              # H_i C(x_i) C(x_alpha)
    S2 = (I @ P[alpha]) * cc                             # Eq. 7: sum_m P[alpha, m] I[i, m] H_i C_i C_alpha
    S3 = ((1.0 - P) @ I[alpha]) * cc                     # Eq. 8: sum_p (1 - P[i, p]) I[alpha, p] H_i C_i C_alpha
    Sg = S1 - k1 * S2 + S3                               # Eq. 9
    C_next = C + (h * b) * Sg - (h * k2) * C             # Eq. 11 with step h: C + h (b Sg - k2 C)
    np.maximum(C_next, 0.0, out=C_next)                  # a concentration cannot be negative
    grown = C_next.sum()
    if grown > 0 and grown != np.inf:
        memory = float(np.minimum((1.0 - h * k2) * C, C_next).sum() / grown)  # carried share
        C_next /= grown                                  # Eq. 13 ...
        C_next *= total                                  # ... scaled so the sum is `total`
    elif grown == 0:
        memory = 0.0
        C_next = np.full(N, total / N)                   # every antibody died out: start again
    else:
        raise ArbiterInputError(
            "idiotypic step: concentrations became NaN or inf; expected finite paratope, "
            "idiotope and concentrations (and b small enough not to overflow)")
    beta = _argmax(C_next)                               # Eq. 12: beta, lowest index on ties
    return IdiotypicStep(S1, alpha, H, S2, S3, Sg, C_next, beta, memory)


def _match(P: np.ndarray, presentation: Presentation) -> np.ndarray:
    """S1 = sum_j P[i, j] G[i, j] without building G (the hot path of Eq. 6).

    G[i, d] P[i, d] is 2 P[i, d] where P[i, d] > 0 and 0 where P[i, d] = 0, i.e.
    2 P[i, d] either way since P >= 0; the other presenting columns weigh 0.25.
    """
    d = presentation.dominant
    S1 = DOMINANT_WEIGHT * P[:, d]
    others = [j for j in presentation.presenting if j != d]
    if len(others) == 1:
        S1 += PRESENTING_WEIGHT * P[:, others[0]]
    elif others:
        S1 += PRESENTING_WEIGHT * P[:, others].sum(axis=1)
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
