import math

import numpy as np
import pytest

from hair.bench.reference import reference_model
from hair.errors import InvalidInputError
from hair.estimation.hmm import ForwardFilter, Transition, ViterbiDecoder

PAPER = Transition(0.3, 0.05, 0.05, 0.1)


def test_transition_matrix_rows_hand_computed():
    t = PAPER.matrix(2)
    # states: G1, G2, unknown, irrational
    np.testing.assert_allclose(
        t,
        [
            [0.7, 0.0, 0.3, 0.0],
            [0.0, 0.7, 0.3, 0.0],
            [0.05, 0.05, 0.85, 0.05],
            [0.0, 0.0, 0.1, 0.9],
        ],
    )
    np.testing.assert_allclose(PAPER.matrix(7).sum(axis=1), 1.0)


def test_zero_goals_leave_unknown_and_irrational():
    np.testing.assert_allclose(PAPER.matrix(0), [[0.95, 0.05], [0.1, 0.9]])


def test_non_stochastic_parameters_say_how_many_goals_they_allow():
    assert PAPER.max_goals == 19
    PAPER.matrix(19)
    with pytest.raises(InvalidInputError, match="20 goals.*at most 19 goals"):
        PAPER.matrix(20)


@pytest.mark.parametrize("name", ["alpha", "beta", "gamma", "delta"])
@pytest.mark.parametrize("value", [-0.1, 1.5, float("nan")])
def test_transition_rejects_non_probabilities(name, value):
    params = dict(alpha=0.3, beta=0.05, gamma=0.05, delta=0.1)
    params[name] = value
    with pytest.raises(InvalidInputError, match=name):
        Transition(**params)


@pytest.mark.parametrize("g", [0, 1, 3, 8])
def test_viterbi_path_equals_hmmlearn_decode(g):
    rng = np.random.default_rng(100 + g)
    tr = Transition(0.3, 0.05, 0.05, 0.1)
    for trial in range(5):
        n = 60
        log_b = np.log(rng.dirichlet(np.ones(g + 2), size=n))
        dec = ViterbiDecoder(tr, g, lag=n)
        for row in log_b.tolist():
            assert dec.step(row)
        model = reference_model(np.r_[np.zeros(g), 1.0, 0.0], tr.matrix(g))
        _, expected = model.decode(log_b, algorithm="viterbi")
        assert dec.path() == expected.tolist()


def test_viterbi_first_update_is_prior_times_emission():
    dec = ViterbiDecoder(PAPER, 2)
    b = [0.4, 0.3, 0.2, 0.1]
    dec.step([math.log(x) for x in b])
    # Π puts all mass on unknown, so after one update only unknown is possible.
    assert dec.probs() == pytest.approx([0, 0, 1, 0])
    b2 = [0.5, 0.1, 0.3, 0.1]
    dec.step([math.log(x) for x in b2])
    # δ_2(j) = δ_1(u) T_uj B_2(j)
    raw = np.array([0.05 * 0.5, 0.05 * 0.1, 0.85 * 0.3, 0.05 * 0.1])
    np.testing.assert_allclose(dec.probs(), raw / raw.sum())


def test_viterbi_path_is_bounded_by_lag():
    dec = ViterbiDecoder(PAPER, 3, lag=16)
    rng = np.random.default_rng(3)
    for row in np.log(rng.dirichlet(np.ones(5), size=100)).tolist():
        dec.step(row)
    assert len(dec.path()) == 16


def test_viterbi_skips_an_emission_that_zeroes_every_state():
    dec = ViterbiDecoder(PAPER, 1)
    before = list(dec.log_delta)
    # From Π only unknown is reachable; an emission that is 0 for unknown kills everything.
    assert dec.step([0.0, -math.inf, -math.inf]) is False
    assert dec.log_delta == before


def test_forward_filter_equals_dense_forward(rng):
    g = 4
    tr = Transition(0.2, 0.1, 0.05, 0.2)
    t = tr.matrix(g)
    flt = ForwardFilter(tr, g)
    a = np.r_[np.zeros(g), 1.0, 0.0]
    for k, b in enumerate(rng.dirichlet(np.ones(g + 2), size=40)):
        a = (a if k == 0 else a @ t) * b
        a /= a.sum()
        flt.step(b.tolist())
        np.testing.assert_allclose(flt.belief, a, atol=1e-12)


def test_resize_keeps_mass_and_new_goal_starts_at_zero():
    dec = ViterbiDecoder(PAPER, 2)
    for row in np.log([[0.3, 0.3, 0.3, 0.1]] * 5).tolist():
        dec.step(row)
    before = dec.probs()
    dec.resize([1], 1)  # drop goal 0, add one
    after = dec.probs()
    assert after[1] == 0.0
    assert after[0] / after[2] == pytest.approx(before[1] / before[2])


def test_time_scaled_terms_compose_like_a_continuous_time_chain():
    from hair.estimation.hmm import _Terms

    tr = Transition(0.1, 0.3, 0.05, 0.2, per_goal=True)
    one, two = _Terms(tr, 2), _Terms(tr, 2, 2.0)
    t = tr.matrix(2)
    assert (one.stay, one.g2u, one.u2g, one.u2u, one.u2x, one.x2u) == pytest.approx(
        (t[0, 0], t[0, 2], t[2, 0], t[2, 2], t[2, 3], t[3, 2]))
    # Hand-computed for k = 2: staying probabilities square, unknown's exits keep their proportions.
    assert two.stay == pytest.approx(0.81) and two.x2x == pytest.approx(0.64)
    assert two.u2u == pytest.approx(0.65 ** 2)
    assert two.u2g / two.u2x == pytest.approx(0.15 / 0.05)
    assert 2 * two.u2g + two.u2x + two.u2u == pytest.approx(1.0)
    # Holding probabilities compose over intervals: p(a) p(b) = p(a + b).
    a, b, ab = _Terms(tr, 2, 0.3), _Terms(tr, 2, 1.2), _Terms(tr, 2, 1.5)
    for name in ("stay", "u2u", "x2x"):
        assert getattr(a, name) * getattr(b, name) == pytest.approx(getattr(ab, name))


def test_decoders_follow_the_update_interval():
    rng = np.random.default_rng(4)
    rows = rng.uniform(0.05, 1.0, (30, 5))
    tr = Transition(0.1, 0.3, 0.05, 0.2, per_goal=True)
    plain, timed, doubled = ForwardFilter(tr, 3), ForwardFilter(tr, 3), ForwardFilter(tr, 3)
    for row in rows:
        plain.step(row)
        timed.interval(1.0)
        timed.step(row)
        doubled.interval(2.0)
        doubled.step(row)
    assert timed.belief == plain.belief
    assert not np.allclose(doubled.belief, plain.belief)
