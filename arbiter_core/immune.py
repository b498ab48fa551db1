"""The immune-network maths of Whitbrook, Aickelin and Garibaldi (Eqs. 3 and 6-14).

:func:`matching` is Eq. 6 once per iteration: the presentation checked, S1 and alpha, the
:class:`Match` every arbiter is given; :func:`idiotypic_step` is one step of the idiotypic
network, Eqs. 6-13 line by line (:func:`idiotypic_choice` goes on from a match, Eqs. 7-13);
:func:`strength_of_match` (Eq. 6) and :func:`ranked` are shared with the probabilistic
arbiters; :func:`reinforce` is Eq. 14.

The step and S1 are kernels (:mod:`arbiter_core.kernels`): :func:`network_step_numpy`
and :func:`match_numpy` are the numpy oracles, Eqs. 6-13 as written; :func:`network_step`
and :func:`match` their compiled twins, the same arithmetic in the same order one antibody
at a time. Sums over antibodies or antigens are taken left to right (:func:`row_sums`,
:func:`total_of`), the order a loop follows, so both give the same bits.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from .errors import ArbiterInputError
from .kernels import jitable, kernel
from .network import ImmuneNetwork, Presentation, Selection
from .validation import check_index, check_number

#: G's value for the dominant antigen where P[i, d] > 0 (Eq. 3).
DOMINANT_WEIGHT = 2.0
#: G's value for every other presenting antigen (Eq. 3).
PRESENTING_WEIGHT = 0.25
#: The readings of Eq. 8's stimulation term: ``complement`` compares alpha's idiotope with
#: 1 - P[i, p] (Eq. 8 as printed), ``paratope`` with P[i, p] (the idiotope matched to the
#: paratope directly). Their codes (the index here) are what the kernel takes.
STIMULATIONS = ("complement", "paratope")
#: The error of a step whose concentrations became NaN or inf.
OVERFLOW_MESSAGE = ("idiotypic step: concentrations became NaN or inf; expected finite paratope, "
                    "idiotope and concentrations (and b small enough not to overflow)")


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
    """S1 of Eq. 6: sum_j P[i, j] G[i, j], the match of each antibody to the antigens (:func:`match`)."""
    S1 = np.empty(paratope.shape[0])
    match(paratope, presentation.dominant, _others(presentation), S1)
    return S1


def ranked(scores: np.ndarray) -> np.ndarray:
    """Antibody indices by descending score, lowest index first on ties (rank 0 = alpha)."""
    return np.argsort(-scores, kind="stable")


@dataclass(frozen=True, slots=True, eq=False)
class Match:
    """One iteration's presentation and its match to the antibodies: what an arbiter is given.

    ``presentation`` has every antigen index in 0..L-1 (checked); ``S1`` is Eq. 6 for
    every antibody (a read-only array); ``alpha`` the antibody of best match, the lowest
    index on ties (Eq. 6).
    """

    presentation: Presentation
    S1: np.ndarray
    alpha: int

    @property
    def dominant(self) -> int:
        """The dominant antigen d (the presenting one of highest priority)."""
        return self.presentation.dominant

    @property
    def presenting(self) -> frozenset[int]:
        """The presenting antigens."""
        return self.presentation.presenting


def matching(network: ImmuneNetwork, presentation: Presentation) -> Match:
    """Eq. 6 for one iteration: ``presentation`` checked against ``network``
    (:meth:`Presentation.validate`, the one check), S1 and alpha. The episode makes it once
    and hands it to :meth:`arbiter_core.Arbiter.choose`, so no arbiter does it again."""
    presentation.validate(network.n_antigens)
    S1 = strength_of_match(network.paratope, presentation)
    S1.setflags(write=False)
    return Match(presentation, S1, _argmax(S1))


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
                   total: float | None = None, stimulation: str = "complement") -> IdiotypicStep:
    """One step of the idiotypic network (Eqs. 6-13); does not modify ``network``.

    Eq. 11 is integrated with step ``h``: C(t+1) = C(t) + h (b Sg(t) - k2 C(t)).
    After Eq. 13 the concentrations are scaled to sum to ``total`` (N when None;
    1 is Eq. 13 literally). S2 and S3 use the concentrations from before this step.
    ``stimulation`` is the reading of Eq. 8 (:data:`STIMULATIONS`).
    :func:`network_step` computes it (its oracle, :func:`network_step_numpy`, is the
    equations line by line).
    """
    S1 = strength_of_match(network.paratope, presentation)   # Eq. 6 (with G of Eq. 3)
    alpha = _argmax(S1)                                  # Eq. 6: alpha, lowest index on ties
    out, beta, memory = _step(network, S1, alpha, b, k1, k2, h, total, stimulation)
    H = S1 > 0                                           # competing antibodies: nonzero match ...
    H[alpha] = False                                     # ... other than alpha
    return IdiotypicStep(S1, alpha, H, out[0], out[1], out[2], out[3], beta, memory)


class Choice(NamedTuple):
    """What an arbiter needs from one idiotypic step: alpha, beta, C(t+1) and the memory share."""

    alpha: int
    beta: int
    concentrations: np.ndarray
    memory: float


def idiotypic_choice(network: ImmuneNetwork, match: Match,
                     b: float, k1: float, k2: float, *, h: float = 1.0,
                     total: float | None = None, stimulation: str = "complement") -> Choice:
    """:func:`idiotypic_step` from the iteration's :class:`Match` (its S1 and alpha, Eq. 6,
    already made): Eqs. 7-13's beta, concentrations and memory, without the other
    intermediates."""
    out, beta, memory = _step(network, match.S1, match.alpha, b, k1, k2, h, total, stimulation)
    return Choice(match.alpha, beta, out[3], memory)


def stimulation_code(stimulation: str) -> int:
    """The kernels' code of a reading of Eq. 8 (its index in :data:`STIMULATIONS`)."""
    if stimulation not in STIMULATIONS:
        raise ArbiterInputError(f"stimulation: expected one of {', '.join(STIMULATIONS)}, got {stimulation!r}")
    return STIMULATIONS.index(stimulation)


def _step(network: ImmuneNetwork, S1: np.ndarray, alpha: int, b: float, k1: float, k2: float,
          h: float, total: float | None, stimulation: str) -> tuple[np.ndarray, int, float]:
    P = network.paratope
    N = P.shape[0]
    out = np.empty((4, N))
    beta, memory, ok = network_step(P, network.idiotope, network.concentrations, S1, alpha, float(b), float(k1),
                                    float(k2), float(h), float(N if total is None else total),
                                    stimulation_code(stimulation), out)
    if not ok:
        raise ArbiterInputError(OVERFLOW_MESSAGE)
    return out, beta, memory


def network_terms(P: np.ndarray, I: np.ndarray, C: np.ndarray, S1: np.ndarray, alpha: int, k1: float,
                  stimulation: int, out: np.ndarray) -> None:
    """Eqs. 7-9 given S1 and alpha into ``out`` = [S2, S3, Sg] (three rows of N), with the
    concentrations C before the step; ``stimulation`` the code of Eq. 8's reading
    (:func:`stimulation_code`). :func:`network_step_numpy`'s first half, and what ``arbiter
    analyze`` recomputes from a trace."""
    H = S1 > 0                                           # competing antibodies: nonzero match ...
    H[alpha] = False                                     # ... other than alpha
    cc = H * (C * C[alpha])                              # H_i C(x_i) C(x_alpha)
    out[0] = row_sums(I * P[alpha]) * cc                 # Eq. 7: sum_m P[alpha, m] I[i, m] H_i C_i C_alpha
    Q = P if stimulation else 1.0 - P                    # Eq. 8 as printed: 1 - P[i, p]; or P[i, p]
    out[1] = row_sums(Q * I[alpha]) * cc                 # Eq. 8: sum_p Q[i, p] I[alpha, p] H_i C_i C_alpha
    out[2] = S1 - k1 * out[0] + out[1]                   # Eq. 9


def network_step_numpy(P: np.ndarray, I: np.ndarray, C: np.ndarray, S1: np.ndarray, alpha: int,
                       b: float, k1: float, k2: float, h: float, total: float, stimulation: int,
                       out: np.ndarray) -> tuple[int, float, bool]:
    """Eqs. 7-13 from S1 and alpha (Eq. 6) into ``out`` = [S2, S3, Sg, C(t+1)]: (beta,
    memory, ok), ok False when the concentrations became NaN or inf; ``stimulation``:
    Eq. 8's reading (0 as printed, 1 the paratope itself; :func:`stimulation_code`). The
    oracle of :func:`network_step`."""
    N = P.shape[0]
    C_next = out[3]
    network_terms(P, I, C, S1, alpha, k1, stimulation, out[0:3])   # Eqs. 7-9
    C_next[:] = C + (h * b) * out[2] - (h * k2) * C      # Eq. 11 with step h: C + h (b Sg - k2 C)
    np.maximum(C_next, 0.0, out=C_next)                  # a concentration cannot be negative
    grown = total_of(C_next)
    if grown > 0 and grown != np.inf:
        memory = float(total_of(np.minimum((1.0 - h * k2) * C, C_next)) / grown)  # carried share
        C_next /= grown                                  # Eq. 13 ...
        C_next *= total                                  # ... scaled so the sum is `total`
    elif grown == 0:
        memory = 0.0
        C_next[:] = total / N                            # every antibody died out: start again
    else:
        return 0, 0.0, False
    return _argmax(C_next), memory, True                 # Eq. 12: beta, lowest index on ties


@kernel(oracle=network_step_numpy)
def network_step(P, I, C, S1, alpha, b, k1, k2, h, total, stimulation, out):
    """:func:`network_step_numpy` one antibody at a time, in the same order of operations."""
    N, L = P.shape
    S2, S3, Sg, C_next = out[0], out[1], out[2], out[3]
    hb, hk2 = h * b, h * k2
    grown = 0.0
    for i in range(N):
        cc = C[i] * C[alpha] if (S1[i] > 0 and i != alpha) else 0.0
        a2 = I[i, 0] * P[alpha, 0]
        a3 = (P[i, 0] if stimulation else 1.0 - P[i, 0]) * I[alpha, 0]
        for m in range(1, L):
            a2 += I[i, m] * P[alpha, m]
            a3 += (P[i, m] if stimulation else 1.0 - P[i, m]) * I[alpha, m]
        S2[i], S3[i] = a2 * cc, a3 * cc
        Sg[i] = S1[i] - k1 * S2[i] + S3[i]
        c = C[i] + hb * Sg[i] - hk2 * C[i]
        C_next[i] = c if (c >= 0.0 or c != c) else 0.0
        grown = C_next[0] if i == 0 else grown + C_next[i]
    if not (grown > 0 and grown != np.inf):
        if grown == 0:
            for i in range(N):
                C_next[i] = total / N
            return _first_max(C_next), 0.0, True
        return 0, 0.0, False
    keep = 1.0 - hk2
    carried = 0.0
    for i in range(N):
        old = keep * C[i]
        low = old if (old <= C_next[i] or old != old) else C_next[i]
        carried = low if i == 0 else carried + low
        C_next[i] = C_next[i] / grown * total
    return _first_max(C_next), carried / grown, True


@jitable
def _first_max(values):
    best = 0
    for i in range(1, len(values)):
        if values[i] > values[best]:
            best = i
    return best


def _others(presentation: Presentation) -> np.ndarray:
    """The presenting antigens other than the dominant one, ascending (the match kernel's input)."""
    return np.fromiter(sorted(presentation.presenting - {presentation.dominant}), np.int64)


def row_sums(A: np.ndarray) -> np.ndarray:
    """sum_j A[i, j] for each row, added left to right (the compiled kernels' order)."""
    return np.add.accumulate(A, axis=1)[:, -1]


def total_of(values: np.ndarray) -> float:
    """The sum of ``values``, added left to right (the compiled kernels' order)."""
    return float(np.add.accumulate(values)[-1])


def match_numpy(P: np.ndarray, dominant: int, others: np.ndarray, S1: np.ndarray) -> None:
    """S1 = sum_j P[i, j] G[i, j] into ``S1``, without building G (the oracle of :func:`match`).

    G[i, d] P[i, d] is 2 P[i, d] where P[i, d] > 0 and 0 where P[i, d] = 0, i.e.
    2 P[i, d] either way since P >= 0; the other presenting columns weigh 0.25.
    """
    S1[:] = DOMINANT_WEIGHT * P[:, dominant]
    if len(others) == 1:
        S1 += PRESENTING_WEIGHT * P[:, others[0]]
    elif len(others):
        S1 += PRESENTING_WEIGHT * row_sums(P[:, others])


@kernel(oracle=match_numpy)
def match(P, dominant, others, S1):
    """:func:`match_numpy` one antibody at a time, the other columns added left to right."""
    for i in range(P.shape[0]):
        S1[i] = DOMINANT_WEIGHT * P[i, dominant]
        if len(others):
            acc = P[i, others[0]]
            for q in range(1, len(others)):
                acc += P[i, others[q]]
            S1[i] += PRESENTING_WEIGHT * acc


def _argmax(values: np.ndarray) -> int:
    """Index of the largest value, lowest index on ties (faster than np.argmax on 16 values)."""
    as_list = values.tolist()
    return as_list.index(max(as_list))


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
