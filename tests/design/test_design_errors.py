"""Every named DesignError: what was expected and what was found."""

import numpy as np
import pytest

from smabundle.design import GeneralizedPlant, dare, dlqr, dlqr_output, h2, h2_norm, kalman
from smabundle.design.riccati import solve_checked
from smabundle.errors import DesignError, SmabundleError


def test_design_error_is_a_smabundle_error():
    assert issubclass(DesignError, SmabundleError) and issubclass(DesignError, ValueError)


def test_shape_mismatch():
    with pytest.raises(DesignError, match=r"B has shape \(3, 1\), expected \(2, \*\)"):
        dlqr(np.eye(2), np.ones((3, 1)), np.eye(2), [[1.0]])
    with pytest.raises(DesignError, match=r"R has shape \(2, 2\), expected \(1, 1\)"):
        dare(np.eye(2), np.ones((2, 1)), np.eye(2), np.eye(2))
    with pytest.raises(DesignError, match=r"A must be square, got shape \(2, 3\)"):
        dlqr(np.ones((2, 3)), np.ones((2, 1)), np.eye(2), [[1.0]])
    with pytest.raises(DesignError, match="must be a 2-D matrix, got an array of shape"):
        dlqr(np.eye(2), np.ones(2), np.eye(2), [[1.0]])
    with pytest.raises(DesignError, match=r"C has shape \(1, 3\), expected \(\*, 2\)"):
        kalman(np.eye(2) * 0.5, np.ones((1, 3)), np.eye(2), [[1.0]])
    with pytest.raises(DesignError, match=r"Dd has shape"):
        dlqr_output([[0.9]], [[1.0]], [[1.0]], np.zeros((2, 1)), [[1.0]], [[1.0]])
    with pytest.raises(DesignError, match=r"D12 has shape \(1, 1\).*expected 2 x 1"):
        GeneralizedPlant(A=[[0.5]], B1=[[1.0]], B2=[[1.0]], C1=[[1.0], [0.0]], C2=[[1.0]], D12=[[1.0]])


def test_not_finite():
    with pytest.raises(DesignError, match="A must be finite"):
        dlqr([[np.nan]], [[1.0]], [[1.0]], [[1.0]])


def test_weights_not_symmetric():
    with pytest.raises(DesignError, match=r"Q must be symmetric, found max \|Q - Q'\| = 1"):
        dlqr(np.eye(2), np.eye(2), [[1.0, 1.0], [0.0, 1.0]], np.eye(2))


def test_weights_not_definite_give_the_smallest_eigenvalue():
    with pytest.raises(DesignError, match="Q must be positive semidefinite, found smallest eigenvalue -2"):
        dlqr(np.eye(2), np.eye(2), np.diag([1.0, -2.0]), np.eye(2))
    with pytest.raises(DesignError, match="R must be positive definite, found smallest eigenvalue 0"):
        dlqr(np.eye(2), np.eye(2), np.eye(2), np.diag([1.0, 0.0]))
    with pytest.raises(DesignError, match=r"\[\[Q, S\], \[S', R\]\] must be positive semidefinite, found smallest eigenvalue -1"):
        dlqr([[1.0]], [[1.0]], [[1.0]], [[1.0]], [[2.0]])
    with pytest.raises(DesignError, match="V must be positive definite, found smallest eigenvalue -0.5"):
        kalman([[0.5]], [[1.0]], [[1.0]], [[-0.5]])
    with pytest.raises(DesignError, match="W must be positive semidefinite, found smallest eigenvalue -3"):
        kalman([[0.5]], [[1.0]], [[-3.0]], [[1.0]])
    P = GeneralizedPlant(A=[[0.5]], B1=[[1.0, 0.0]], B2=[[1.0]], C1=[[1.0]], C2=[[1.0]],
                         D21=[[0.0, 1.0]])
    with pytest.raises(DesignError, match="D12'D12 must be positive definite, found smallest eigenvalue 0"):
        h2(P)


def test_not_stabilizable_names_the_mode():
    A = np.diag([1.5, 0.5])
    B = np.array([[0.0], [1.0]])
    with pytest.raises(DesignError, match=r"\(A, B\) is not stabilizable: the mode lambda = 1.5 \(\|lambda\| = 1.5 >= 1\) is uncontrollable"):
        dlqr(A, B, np.eye(2), [[1.0]])
    # an uncontrollable *stable* mode is fine
    d = dlqr(np.diag([0.5, 1.5]), np.array([[0.0], [1.0]]), np.eye(2), [[1.0]])
    assert np.max(np.abs(d.poles)) < 1


def test_complex_mode_is_named():
    th = 0.3
    R2 = 1.2 * np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
    A = np.block([[R2, np.zeros((2, 1))], [np.zeros((1, 2)), np.array([[0.5]])]])
    B = np.array([[0.0], [0.0], [1.0]])
    with pytest.raises(DesignError, match=r"mode lambda = 1.1464[+-]0.354624j"):
        dlqr(A, B, np.eye(3), [[1.0]])


def test_not_detectable_names_the_mode():
    A = np.diag([0.5, 2.0])
    C = np.array([[1.0, 0.0]])
    with pytest.raises(DesignError, match=r"\(A, C\) is not detectable: the mode lambda = 2 \(\|lambda\| = 2 >= 1\) is unobservable"):
        kalman(A, C, np.eye(2), [[1.0]])
    P = GeneralizedPlant(A=A, B1=np.hstack([np.eye(2), np.zeros((2, 1))]), B2=np.ones((2, 1)),
                         C1=np.vstack([np.eye(2), np.zeros((1, 2))]), C2=C,
                         D12=[[0.0], [0.0], [1.0]], D21=[[0.0, 0.0, 1.0]])
    with pytest.raises(DesignError, match=r"\(A, C2\) is not detectable: the mode lambda = 2"):
        h2(P)


def test_unit_circle_mode_unseen_by_the_weight():
    with pytest.raises(DesignError, match="lambda = 1 on the unit circle is not seen by the weight"):
        dlqr([[1.0]], [[1.0]], [[0.0]], [[1.0]])
    with pytest.raises(DesignError, match="process noise does not excite a unit-circle mode"):
        kalman([[1.0]], [[1.0]], [[0.0]], [[1.0]])


def test_riccati_solution_that_does_not_stabilize():
    # unchecked data (the public functions refuse it earlier): scipy returns X = 0, A - BK = 1
    with pytest.raises(DesignError, match=r"does not stabilize: closed-loop pole 1 has \|lambda\| = 1, expected < 1"):
        solve_checked(np.eye(1), np.eye(1), np.zeros((1, 1)), np.eye(1), np.zeros((1, 1)))


def test_unknown_options():
    with pytest.raises(DesignError, match="form='smoother' must be one of 'filter', 'predictor'"):
        kalman([[0.5]], [[1.0]], [[1.0]], [[1.0]], form="smoother")
    P = GeneralizedPlant(A=[[0.5]], B1=[[1.0, 0.0]], B2=[[1.0]], C1=[[1.0], [0.0]], C2=[[1.0]],
                         D12=[[0.0], [1.0]], D21=[[0.0, 1.0]])
    with pytest.raises(DesignError, match="estimator='delayed' must be one of 'improved', 'current', 'predictor'"):
        h2(P, estimator="delayed")
    with pytest.raises(DesignError, match="plant must be a GeneralizedPlant, got dict"):
        h2({})


def test_h2_norm_of_an_unstable_system():
    with pytest.raises(DesignError, match=r"not stable \(pole 1.1, \|lambda\| = 1.1, expected < 1\), so its H2 norm is infinite"):
        h2_norm([[1.1]], [[1.0]], [[1.0]])
