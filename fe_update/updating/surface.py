"""Full quadratic response surface with regression statistics (scikit-learn style).

y ≈ b0 + Σ b_i x_i + Σ_{i≤j} b_ij x_i x_j in coded units, fitted by least squares
(PolynomialFeatures(2) + LinearRegression). Statistics follow Montgomery, *Design and Analysis
of Experiments*, ch. 10 (regression), and Myers & Montgomery, *Response Surface Methodology*,
§2.7: R², adjusted R², PRESS = Σ (e_i / (1 − h_ii))² with H = Φ (ΦᵀΦ)⁻¹ Φᵀ, predicted
R² = 1 − PRESS/SST, coefficient standard errors sqrt(σ² diag((ΦᵀΦ)⁻¹)) with σ² = SSE/(n − p)
and two-sided p-values from Student's t with n − p degrees of freedom. A saturated design
(n = p, dof = 0) interpolates: σ², standard errors, p-values, adjusted R² and PRESS are nan.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import stats
from sklearn.linear_model import LinearRegression
from sklearn.preprocessing import PolynomialFeatures


@dataclass(frozen=True)
class SurfaceStats:
    """Summary of one fitted surface (all floats; nan where undefined)."""

    name: str
    n_points: int
    n_terms: int
    dof: int
    r2: float
    adj_r2: float
    pred_r2: float
    press: float
    rmse: float
    sigma: float
    terms: tuple[str, ...]
    coef: tuple[float, ...]
    se: tuple[float, ...]
    p_values: tuple[float, ...]
    note: str


class QuadraticSurface:
    """Quadratic response surface y(x) in coded units x (n_points, n_params).

    Parameters
    ----------
    feature_names : sequence of str, optional
        Names of the parameters (used in term names, e.g. ``"deck.E_Pa^2"``); default x1..xk.
    name : str
        Name of the response (e.g. ``"mode 1 frequency, Hz"``).
    """

    def __init__(self, feature_names=None, name: str = "y"):
        self.feature_names = feature_names
        self.name = name

    def fit(self, X: np.ndarray, y: np.ndarray) -> QuadraticSurface:
        """Fit to coded design X (n_points, n_params) and response y (n_points,)."""
        X = np.atleast_2d(np.asarray(X, float))
        y = np.asarray(y, float).ravel()
        n, k = X.shape
        self.poly_ = PolynomialFeatures(2, include_bias=True).fit(X)
        phi = self.poly_.transform(X)
        p = phi.shape[1]
        self.regression_ = LinearRegression(fit_intercept=False).fit(phi, y)
        self.coef_ = np.asarray(self.regression_.coef_, float)
        generic = [f"x{i + 1}" for i in range(k)]
        self.terms_ = tuple(self.poly_.get_feature_names_out(generic))
        names = list(self.feature_names) if self.feature_names is not None else generic
        self.term_names_ = tuple(self._rename(t, generic, names) for t in self.terms_)
        self._statistics(phi, y, n, p)
        return self

    @staticmethod
    def _rename(term: str, generic: list[str], names: list[str]) -> str:
        if term == "1":
            return "intercept"
        parts = []
        for factor in term.split(" "):
            base, _, power = factor.partition("^")
            label = names[generic.index(base)]
            parts.append(f"{label}^{power}" if power else label)
        return " × ".join(parts)

    def _statistics(self, phi: np.ndarray, y: np.ndarray, n: int, p: int) -> None:
        resid = y - phi @ self.coef_
        sse = float(resid @ resid)
        sst = float(np.sum((y - y.mean()) ** 2))
        dof = n - p
        self.dof_ = dof
        self.residuals_ = resid
        self.r2_ = 1.0 - sse / sst if sst > 0 else np.nan
        self.rmse_ = float(np.sqrt(sse / n))
        gram_inv = np.linalg.pinv(phi.T @ phi)
        self.hat_diag_ = np.einsum("ij,jk,ik->i", phi, gram_inv, phi)
        if dof > 0:
            sigma2 = sse / dof
            self.sigma_ = float(np.sqrt(sigma2))
            self.adj_r2_ = 1.0 - (sse / dof) / (sst / (n - 1)) if sst > 0 else np.nan
            self.se_ = np.sqrt(sigma2 * np.diag(gram_inv))
            with np.errstate(divide="ignore", invalid="ignore"):
                t = self.coef_ / self.se_
            self.p_values_ = np.where(self.se_ > 0, 2.0 * stats.t.sf(np.abs(t), dof), 0.0)
            leverage_one = np.flatnonzero(self.hat_diag_ > 1.0 - 1e-10)
            self.press_ = np.nan if leverage_one.size else \
                float(np.sum((resid / (1.0 - self.hat_diag_)) ** 2))
            self.pred_r2_ = 1.0 - self.press_ / sst if sst > 0 else np.nan
            # e.g. the single centre point of a rotatable CCD: every other point lies on a
            # sphere, so leaving it out makes the quadratic model inestimable
            self.note_ = "" if not leverage_one.size else (
                f"PRESS and predicted R² undefined: design point(s) "
                f"{(leverage_one + 1).tolist()} have leverage 1 (the model cannot be fitted "
                "without them)")
        else:
            self.sigma_ = self.adj_r2_ = self.press_ = self.pred_r2_ = np.nan
            self.se_ = np.full(p, np.nan)
            self.p_values_ = np.full(p, np.nan)
            self.note_ = (f"saturated design ({n} points, {p} terms, 0 residual degrees of "
                          "freedom): standard errors, p-values, adjusted and predicted R² "
                          "are undefined")

    def predict(self, X: np.ndarray) -> np.ndarray:
        """Response at coded points X (n_points, n_params) -> (n_points,)."""
        X = np.atleast_2d(np.asarray(X, float))
        return self.poly_.transform(X) @ self.coef_

    def gradient(self, X: np.ndarray) -> np.ndarray:
        """d y / d x at coded points X (n_points, n_params) -> (n_points, n_params)."""
        X = np.atleast_2d(np.asarray(X, float))
        powers = self.poly_.powers_  # (n_terms, n_params)
        grad = np.zeros_like(X)
        for j in range(X.shape[1]):
            dp = powers.copy()
            factor = dp[:, j].astype(float)
            dp[:, j] = np.maximum(dp[:, j] - 1, 0)
            monomials = np.prod(X[:, None, :] ** dp[None, :, :], axis=2)
            grad[:, j] = monomials @ (self.coef_ * factor)
        return grad

    def stats(self) -> SurfaceStats:
        """The fitted statistics as a frozen record."""
        f = float
        return SurfaceStats(
            name=self.name, n_points=len(self.residuals_), n_terms=len(self.coef_),
            dof=int(self.dof_), r2=f(self.r2_), adj_r2=f(self.adj_r2_),
            pred_r2=f(self.pred_r2_), press=f(self.press_), rmse=f(self.rmse_),
            sigma=f(self.sigma_), terms=self.term_names_,
            coef=tuple(map(f, self.coef_)), se=tuple(map(f, self.se_)),
            p_values=tuple(map(f, self.p_values_)), note=self.note_)


class QuadraticShapeSurface:
    """Full quadratic surfaces of many responses at once, e.g. every ordinate of every paired
    mode shape: Y (n_points, n_out) ≈ Φ(x) B with the same terms as :class:`QuadraticSurface`
    (one least-squares solve for all columns). Predicts (n_batch, *out_shape)."""

    def fit(self, X: np.ndarray, Y: np.ndarray) -> QuadraticShapeSurface:
        """X (n_points, n_params) coded; Y (n_points, *out_shape)."""
        X = np.atleast_2d(np.asarray(X, float))
        Y = np.asarray(Y, float)
        self.out_shape_ = Y.shape[1:]
        self.poly_ = PolynomialFeatures(2, include_bias=True).fit(X)
        phi = self.poly_.transform(X)
        self.coef_, *_ = np.linalg.lstsq(phi, Y.reshape(len(Y), -1), rcond=None)
        resid = Y.reshape(len(Y), -1) - phi @ self.coef_
        self.rmse_ = float(np.sqrt(np.mean(resid**2)))
        return self

    def predict(self, X: np.ndarray) -> np.ndarray:
        X = np.atleast_2d(np.asarray(X, float))
        return (self.poly_.transform(X) @ self.coef_).reshape(len(X), *self.out_shape_)
