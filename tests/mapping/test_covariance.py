"""Covariance columns, by factorisation and by exact updates, against a dense inverse."""

from __future__ import annotations

import numpy as np

from mapping.covariance import ClosureUpdate, CovarianceColumns, rows_of

rng = np.random.default_rng(7)


def chain_factors(length: int) -> list[tuple[tuple[int, ...], np.ndarray]]:
    """A prior on node 0 and one random well-conditioned factor per consecutive pair."""
    factors = [((0,), np.eye(3) * 10.0)]
    for node in range(1, length):
        factors.append(((node - 1, node), np.hstack([
            -np.eye(3) + 0.2 * rng.standard_normal((3, 3)),
            np.eye(3) * 5.0 + 0.2 * rng.standard_normal((3, 3))])))
    return factors


def dense_covariance(factors, node_count: int) -> np.ndarray:
    information = np.zeros((3 * node_count, 3 * node_count))
    for keys, jacobian in factors:
        rows = np.concatenate([np.arange(3 * k, 3 * k + 3) for k in keys])
        information[np.ix_(rows, rows)] += jacobian.T @ jacobian
    return np.linalg.inv(information)


def assert_columns_are(columns: CovarianceColumns, covariance: np.ndarray,
                       nodes: tuple[int, ...]) -> None:
    for node in nodes:
        np.testing.assert_allclose(columns.column(node), covariance[:, rows_of(node)],
                                   rtol=1e-9, atol=1e-13)


def test_factorised_columns_are_the_inverse_information() -> None:
    factors = chain_factors(12) + [((2, 9), rng.standard_normal((3, 6)))]
    columns = CovarianceColumns.factorised(factors, 12)
    assert_columns_are(columns, dense_covariance(factors, 12), (0, 5, 11))


def test_a_new_node_extends_the_columns_exactly() -> None:
    factors = chain_factors(10)
    columns = CovarianceColumns.factorised(factors, 10)
    on_x, on_y = -np.eye(3) + 0.1 * rng.standard_normal((3, 3)), 4.0 * np.eye(3)
    on_y_inverse = np.linalg.inv(on_y)
    extended = columns.after_new_node(9, 10, -on_y_inverse @ on_x,
                                      on_y_inverse @ on_y_inverse.T)
    expected = dense_covariance(factors + [((9, 10), np.hstack([on_x, on_y]))], 11)
    assert_columns_are(extended, expected, (10, 3, 9))


def test_a_closure_updates_columns_marginals_and_solution_exactly() -> None:
    factors = chain_factors(15)
    columns = CovarianceColumns.factorised(factors, 15)
    before = dense_covariance(factors, 15)
    delta = rng.standard_normal((15, 3)) * 0.1
    jacobian, rhs = rng.standard_normal((3, 6)) * 3.0, rng.standard_normal(3)
    closure = ClosureUpdate(columns, 2, 13, jacobian, rhs, np.r_[delta[2], delta[13]])
    after = dense_covariance(factors + [((2, 13), jacobian)], 15)
    marginals = np.array([before[rows_of(k), rows_of(k)] for k in range(15)])
    expected = np.array([after[rows_of(k), rows_of(k)] for k in range(15)])
    assert np.max(np.abs(marginals - expected)) > 1e-3  # the closure really mattered
    np.testing.assert_allclose(closure.marginals(marginals), expected, rtol=1e-9, atol=1e-13)
    np.testing.assert_allclose(closure.marginal(6, marginals[6]), expected[6], rtol=1e-9,
                               atol=1e-13)
    assert_columns_are(closure.columns, after, (7, 13))
    # the solution: the minimiser of the old quadratic plus |H δ_ab - r|², in closed form
    information = np.linalg.inv(before)
    gradient = information @ delta.ravel()
    rows = np.r_[rows_of(2), rows_of(13)]
    gradient[rows] += jacobian.T @ rhs
    solution = (after @ gradient).reshape(15, 3)
    np.testing.assert_allclose(closure.delta(delta), solution, rtol=1e-8, atol=1e-12)
    np.testing.assert_allclose(closure.node_delta(4, delta[4]), solution[4], rtol=1e-8,
                               atol=1e-12)


def test_columns_through_a_long_chain_of_nodes_and_closures_are_exact() -> None:
    """Columns walked through many links (new nodes, closures on old and new nodes),
    asked at several links and in any order, against the dense inverse of each state."""
    factors = chain_factors(6)
    columns = CovarianceColumns.factorised(factors, 6)
    states = [(columns, list(factors), 6)]
    for step in range(30):
        columns, factors, count = states[-1]
        if step % 3 == 2:  # a closure between an old node and the newest
            old = int(rng.integers(0, count - 2))
            jacobian = rng.standard_normal((3, 6)) * 2.0
            closure = ClosureUpdate(columns, old, count - 1, jacobian, np.zeros(3),
                                    np.zeros(6))
            states.append((closure.columns, [*factors, ((old, count - 1), jacobian)], count))
        else:
            on_x = -np.eye(3) + 0.1 * rng.standard_normal((3, 3))
            on_y = 4.0 * np.eye(3) + 0.1 * rng.standard_normal((3, 3))
            on_y_inverse = np.linalg.inv(on_y)
            extended = columns.after_new_node(count - 1, count, -on_y_inverse @ on_x,
                                              on_y_inverse @ on_y_inverse.T)
            states.append((extended, [*factors, ((count - 1, count), np.hstack([on_x, on_y]))],
                           count + 1))
        if step % 7 == 0:  # a column cached midway, which later walks start from
            states[-1][0].column(int(rng.integers(0, states[-1][2])))
    for columns, factors, count in states[::5] + [states[-1]]:
        expected = dense_covariance(factors, count)
        assert_columns_are(columns, expected, (0, count // 2, count - 1, count - 2))
