"""The HMM over states S = {G_1..G_g, G_?, G_x}: transition model, online Viterbi and forward filter.

The transition matrix T (row = from, column = to) is sparse and structured (docs/design.md, step 7), so both
recursions run in O(g) per update instead of O(g^2) and never build T; :meth:`Transition.matrix` builds
it for inspection and for comparing against a generic decoder.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from hair.errors import InvalidInputError

__all__ = ["ForwardFilter", "Transition", "ViterbiDecoder"]

_NEG_INF = -math.inf


def _log(p: float) -> float:
    return math.log(p) if p > 0.0 else _NEG_INF


@dataclass(frozen=True)
class Transition:
    """Transition probabilities of the HAIR HMM.

    Attributes:
        alpha: P(goal -> unknown): the worker changes their mind.
        beta: P(unknown -> each goal): how fast a goal is committed to. With ``per_goal``, beta is the
            total P(unknown -> any goal), split evenly (beta / g each), so any number of goals is valid.
        gamma: P(unknown -> irrational).
        delta: P(irrational -> unknown): how readily the model leaves "irrational".
        from_start: The chain moves by T before its first emission too (δ_1 = (Π T) ⊙ B_1), so the first
            update can take mass from unknown; False: the paper's δ_1 = Π ⊙ B_1, where it cannot.
    """

    alpha: float
    beta: float
    gamma: float
    delta: float
    per_goal: bool = False
    transposed: bool = False
    from_start: bool = False

    def __post_init__(self) -> None:
        for name in ("alpha", "beta", "gamma", "delta"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or not 0.0 <= value <= 1.0:
                raise InvalidInputError(f"{name} must be a probability in [0, 1], got {value!r}")

    @property
    def max_goals(self) -> int | None:
        """Largest g for which T is stochastic (g·beta + gamma <= 1); None when unbounded (beta = 0)."""
        if self.beta == 0.0 or self.per_goal:
            return None
        return math.floor((1.0 - self.gamma) / self.beta + 1e-12)

    def beta_each(self, g: int) -> float:
        """P(unknown -> one goal) for g goals."""
        return self.beta / g if (self.per_goal and g) else self.beta

    def check(self, g: int) -> None:
        """Raise if T is not stochastic for g goals."""
        if self.per_goal and self.beta + self.gamma > 1.0 + 1e-12:
            raise InvalidInputError(
                f"beta={self.beta} (total, per_goal) and gamma={self.gamma} sum to more than 1")
        limit = self.max_goals
        if limit is not None and g > limit:
            raise InvalidInputError(
                f"beta={self.beta} and gamma={self.gamma} make the transition matrix non-stochastic for "
                f"{g} goals (g*beta + gamma = {g * self.beta + self.gamma:g} > 1); these parameters allow "
                f"at most {limit} goals"
            )

    def matrix(self, g: int) -> np.ndarray:
        """The full transition matrix T for g goals (transposed with ``transposed``). Shape (g + 2, g + 2);
        rows sum to 1 unless transposed."""
        self.check(g)
        t = np.zeros((g + 2, g + 2))
        u, x = g, g + 1
        t[np.arange(g), np.arange(g)] = 1.0 - self.alpha
        t[:g, u] = self.alpha
        b = self.beta_each(g)
        t[u, :g] = b
        t[u, u] = max(0.0, 1.0 - g * b - self.gamma)
        t[u, x] = self.gamma
        t[x, u] = self.delta
        t[x, x] = 1.0 - self.delta
        return t.T.copy() if self.transposed else t


class _Terms:
    """Log and linear transition terms for one goal count, as plain floats for the per-update loop.

    ``k`` > 0 scales time: the terms are those of k steps of the chain's continuous-time equivalent (a
    state kept with probability p per step is kept with p**k; unknown's exits keep their proportions),
    so the probabilities may be stated per unit of time and applied to updates of any interval."""

    def __init__(self, tr: Transition, g: int, k: float = 1.0) -> None:
        tr.check(g)
        self.g = g
        alpha, u2g, u2x, delta = tr.alpha, tr.beta_each(g), tr.gamma, tr.delta
        if k != 1.0:
            alpha, delta = 1.0 - (1.0 - alpha) ** k, 1.0 - (1.0 - delta) ** k
            out = g * u2g + u2x
            if out > 0.0:
                scale = (1.0 - (1.0 - min(out, 1.0)) ** k) / out
                u2g, u2x = u2g * scale, u2x * scale
        self.stay, self.g2u = 1.0 - alpha, alpha
        self.u2g, self.u2x = u2g, u2x
        self.u2u = max(0.0, 1.0 - g * self.u2g - self.u2x)
        self.x2u, self.x2x = delta, 1.0 - delta
        if tr.transposed:  # T[i][j] read as T[j][i]: the off-diagonal pairs swap
            self.g2u, self.u2g = self.u2g, self.g2u
            self.u2x, self.x2u = self.x2u, self.u2x
        self.l_stay, self.l_g2u, self.l_u2g = _log(self.stay), _log(self.g2u), _log(self.u2g)
        self.l_u2u, self.l_u2x = _log(self.u2u), _log(self.u2x)
        self.l_x2u, self.l_x2x = _log(self.x2u), _log(self.x2x)


class _Timed:
    """The transition terms of a decoder, for the time scale of the next update (cached per scale)."""

    def _timed(self, transition: Transition, g: int) -> None:
        self._tr = transition
        self._k = 1.0
        self._cache: dict[float, _Terms] = {}
        self._terms = _Terms(transition, g)

    def interval(self, k: float) -> None:
        """The next updates come ``k`` time units apart (1: the per-step T, as the paper)."""
        if k != self._k:
            if k not in self._cache:
                if len(self._cache) > 64:
                    self._cache.clear()
                self._cache[k] = _Terms(self._tr, self._terms.g, k)
            self._terms, self._k = self._cache[k], k

    def _retime(self, g: int) -> None:
        """New terms for g goals at the current time scale."""
        self._cache.clear()
        self._terms = _Terms(self._tr, g, self._k)


class ViterbiDecoder(_Timed):
    """Online Viterbi in log space with O(1) memory per update.

    δ_1 = Π ⊙ B_1, δ_t(j) = max_k δ_{t-1}(k) T_kj B_t(j). δ is renormalised (max log δ = 0) after every
    update, which leaves the argmax and the ratios δ(i) / Σ δ unchanged. Back-pointers are kept in a ring
    of ``lag`` updates, so :meth:`path` gives the most probable path over the last ``lag`` updates. The
    state is a list of floats: the recursion is sequential, and for the few states of a workcell plain
    floats are several times faster than numpy calls. Ties go to the lower state index, as in a generic
    argmax over T's rows.
    """

    def __init__(self, transition: Transition, g: int, lag: int = 256) -> None:
        if isinstance(lag, bool) or not isinstance(lag, int) or lag < 1:
            raise InvalidInputError(f"lag must be a positive integer, got {lag!r}")
        self._lag = lag
        self._timed(transition, g)
        self.reset()

    @property
    def g(self) -> int:
        return self._terms.g

    def reset(self) -> None:
        """Back to Π (all mass on unknown), with an empty path."""
        g = self._terms.g
        self.log_delta: list[float] = [_NEG_INF] * g + [0.0, _NEG_INF]
        self._started = self._tr.from_start  # Π, and T applied before the first emission if from_start
        self._ring: list[list[int] | None] = [None] * self._lag  # back-pointers per kept update
        self._count = 0
        self._head = 0

    def step(self, log_b: Sequence[float]) -> bool:
        """Fold in one log-emission vector (length g + 2). Returns False, changing nothing, if it gives
        every reachable state probability 0 (the caller's estimate then stands)."""
        return self.steps([log_b])[0]

    def steps(self, rows: Sequence[Sequence[float]], trace: list[list[float]] | None = None) -> list[bool]:
        """:meth:`step` for each row in turn; appends log δ after each row to ``trace`` if given.

        One loop with the terms in locals: the per-update cost of a whole-trace run."""
        tm = self._terms
        g = tm.g
        l_stay, l_u2g, l_g2u, l_u2u = tm.l_stay, tm.l_u2g, tm.l_g2u, tm.l_u2u
        l_x2u, l_u2x, l_x2x = tm.l_x2u, tm.l_u2x, tm.l_x2x
        goal_range = range(g)
        ring, lag = self._ring, self._lag
        ld, started, head, count = self.log_delta, self._started, self._head, self._count
        oks = []
        for log_b in rows:
            if not started:
                new = [a + b for a, b in zip(ld, log_b)]
                bp = [g] * (g + 2)
            else:
                u, x = ld[g], ld[g + 1]
                from_u = u + l_u2g
                new = [0.0] * (g + 2)
                bp = [0] * (g + 2)
                best_k, best = 0, _NEG_INF
                for i in goal_range:
                    d = ld[i]
                    if d > best:
                        best_k, best = i, d
                    stay = d + l_stay
                    if stay >= from_u:
                        new[i], bp[i] = stay + log_b[i], i
                    else:
                        new[i], bp[i] = from_u + log_b[i], g
                # Ties go to the lower index: goals, then unknown, then irrational.
                c_goal, c_u, c_x = best + l_g2u, u + l_u2u, x + l_x2u
                if g and c_goal >= c_u and c_goal >= c_x:
                    new[g], bp[g] = c_goal + log_b[g], best_k
                elif c_u >= c_x:
                    new[g], bp[g] = c_u + log_b[g], g
                else:
                    new[g], bp[g] = c_x + log_b[g], g + 1
                c_u, c_x = u + l_u2x, x + l_x2x
                if c_u >= c_x:
                    new[g + 1], bp[g + 1] = c_u + log_b[g + 1], g
                else:
                    new[g + 1], bp[g + 1] = c_x + log_b[g + 1], g + 1
            top = max(new)
            if top == _NEG_INF:
                oks.append(False)
            else:
                ld = [a - top for a in new]
                started = True
                ring[head] = bp
                head = (head + 1) % lag
                count = min(count + 1, lag)
                oks.append(True)
            if trace is not None:
                trace.append(ld)
        self.log_delta, self._started, self._head, self._count = ld, started, head, count
        return oks

    def probs(self) -> list[float]:
        """δ_t(i) / Σ δ_t, the paper's per-step probabilities (length g + 2)."""
        e = [math.exp(a) for a in self.log_delta]
        total = sum(e)
        return [x / total for x in e]

    def map_state(self) -> int:
        """Index of argmax δ_t (the lowest index on ties)."""
        ld = self.log_delta
        return ld.index(max(ld))

    def path(self) -> list[int]:
        """Most probable state sequence over the last min(updates, lag) updates, oldest first."""
        n = self._count
        out = [0] * n
        state = self.map_state()
        slot = self._head
        for i in range(n - 1, -1, -1):
            slot = (slot - 1) % self._lag
            out[i] = state
            state = self._ring[slot][state]  # type: ignore[index]
        return out

    def resize(self, keep: Sequence[int], added: int) -> None:
        """Follow a change of goals: keep goal states ``keep`` (old indices, in order), then append
        ``added`` new goals with probability 0. Mass that only removed goals held moves to unknown.
        The path history restarts, since old back-pointers index the old states."""
        g_old = self._terms.g
        old, started = self.log_delta, self._started
        self._retime(len(keep) + added)
        self.reset()
        if started:
            ld = [old[k] for k in keep] + [_NEG_INF] * added + [old[g_old], old[g_old + 1]]
            top = max(ld)
            if top == _NEG_INF:
                ld[-2], top = 0.0, 0.0
            self.log_delta = [a - top for a in ld]
            self._started = True


class ForwardFilter(_Timed):
    """Forward filter: the posterior P(state_t | B_1..B_t), normalised every update, O(g) per update."""

    def __init__(self, transition: Transition, g: int) -> None:
        self._timed(transition, g)
        self.reset()

    def reset(self) -> None:
        """Back to Π."""
        g = self._terms.g
        self.belief: list[float] = [0.0] * g + [1.0, 0.0]
        self._started = self._tr.from_start  # Π, and T applied before the first emission if from_start

    def step(self, b: Sequence[float]) -> bool:
        """Fold in one emission vector (linear, length g + 2). Returns False if it zeroes the belief."""
        a = self.belief
        tm = self._terms
        g = tm.g
        if self._started:
            u, x = a[g], a[g + 1]
            from_u = u * tm.u2g
            pred = [ai * tm.stay + from_u for ai in a[:g]]
            pred.append(tm.g2u * sum(a[:g]) + u * tm.u2u + x * tm.x2u)
            pred.append(u * tm.u2x + x * tm.x2x)
        else:
            pred = a
        new = [p * e for p, e in zip(pred, b)]
        total = sum(new)
        if total <= 0.0:
            return False
        self.belief = [p / total for p in new]
        self._started = True
        return True

    def map_state(self) -> int:
        a = self.belief
        return a.index(max(a))

    def resize(self, keep: Sequence[int], added: int) -> None:
        """As :meth:`ViterbiDecoder.resize`, for the belief."""
        g_old = self._terms.g
        old, started = self.belief, self._started
        self._retime(len(keep) + added)
        self.reset()
        if started:
            a = [old[k] for k in keep] + [0.0] * added + [old[g_old], old[g_old + 1]]
            total = sum(a)
            if total <= 0.0:
                a[-2], total = 1.0, 1.0
            self.belief = [p / total for p in a]
            self._started = True
