"""Models of ⟨s⟩(R) and the two ways of fitting them; the ranking by AIC.

    power_law    μ = s0 / (R_c − R)^γ              (the paper's critical divergence)
    exponential  μ = s0 e^(R/R_0) = s0 10^(R/R_0_10)  (the paper's R_0 = 0.768 is R_0_10)
    exp_R2       μ = s0 exp(a R²)                   (no critical size; ln⟨s⟩ ∝ R^d in d = 2)
    essential    μ = s0 exp[b / (R_c − R)]          (an essential singularity at R_c)

Fits, both reported:
- `wls`: the paper's, weighted least squares of the per-R means ⟨s⟩ (non-null avalanches) with
  σ = their standard errors; its log-likelihood is that of independent Gaussian means.
- `mle`: maximum likelihood of the avalanches themselves: each non-null size s ≥ 1 at R is
  geometric with mean μ(R; θ), P(s) = p (1 − p)^(s−1), p = 1/μ (the paper's exponential n(s),
  for integers).  Its errors come from the inverse Hessian of −ln L.

AIC = 2k − 2 ln L and BIC = k ln n − 2 ln L of each; `ranking` orders the models by the MLE's AIC
(the one that uses every avalanche), with ΔAIC to the best.  `geometric_gof` tests, per R, the
geometric distribution against the sizes (χ² over bins with ≥ 5 expected); `small_s` counts the
smallest avalanches against it, which is where the paper sees its "weak dip" of n(s).
`paper_shape` is the paper's own power law (R_c = 6.7, γ = 8.16) with only its s0 fitted.

Every fit is a `ModelFit` (its dict in JSON: `compare` gives models[m]["wls"] and ["mle"]);
`curve` is μ(R) of a fit, of its reported parameters or of a θ, which the figures draw.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np
import pandas as pd
from scipy import optimize, special, stats

from postproc.base import paper
from postproc.base.bootstrap import draw, units

MODELS = ("power_law", "exponential", "exp_R2", "essential")
N_PARAMS = {"power_law": 3, "exponential": 2, "exp_R2": 2, "essential": 3}
FORMULAS = {"power_law": "s0/(R_c − R)^γ", "exponential": "s0·10^(R/R_0)", "exp_R2": "s0·e^(aR²)",
            "essential": "s0·e^(b/(R_c − R))"}  # ⟨s⟩ of each model, as the pages write it (R_0 in base 10)
RC_SPAN = 100.0  # R_c is searched in (max R, max R + RC_SPAN)
GAMMA_MAX = 200.0  # and the power law's γ in [0, GAMMA_MAX]; a fit at a bound is flagged (at_bound)


def log_mu(model: str, R, theta) -> np.ndarray:
    """ln μ(R; θ); θ = (ln s0, ...) in the order of `names(model)`."""
    R = np.asarray(R, dtype=float)
    if model == "power_law":
        ln_s0, Rc, gamma = theta
        return ln_s0 - gamma * np.log(np.clip(Rc - R, 1e-300, None))
    if model == "exponential":
        ln_s0, inv_R0 = theta
        return ln_s0 + inv_R0 * R
    if model == "exp_R2":
        ln_s0, a = theta
        return ln_s0 + a * R**2
    if model == "essential":
        ln_s0, b, Rc = theta
        return ln_s0 + b / np.clip(Rc - R, 1e-300, None)
    raise ValueError(f"unknown model {model!r} (have: {', '.join(MODELS)})")


def dlog_mu(model: str, R, theta) -> np.ndarray:
    """∂ ln μ / ∂θ at each R: shape (len(R), len(θ))."""
    R = np.asarray(R, dtype=float)
    one = np.ones_like(R)
    if model == "power_law":
        _, Rc, gamma = theta
        d = np.clip(Rc - R, 1e-300, None)
        return np.c_[one, -gamma / d, -np.log(d)]
    if model == "exponential":
        return np.c_[one, R]
    if model == "exp_R2":
        return np.c_[one, R**2]
    if model == "essential":
        _, b, Rc = theta
        d = np.clip(Rc - R, 1e-300, None)
        return np.c_[one, 1.0 / d, -b / d**2]
    raise ValueError(f"unknown model {model!r} (have: {', '.join(MODELS)})")


def suff_nll(model: str, Rs, n_R, sum_R):
    """−ln L of geometric sizes (s ≥ 1) from their sufficient statistics per R (count n, sum S),
    with its gradient: −ln L = Σ_R [S ln μ − (S − n) ln(μ − 1)].  Returns
    f(θ) -> (value, gradient); a mean of 1 or less is impossible (value 1e300)."""
    Rs, n_R, sum_R = (np.asarray(a, dtype=float) for a in (Rs, n_R, sum_R))

    def f(th):
        lm = log_mu(model, Rs, th)
        with np.errstate(over="ignore"):  # an overflowing trial θ is refused just below
            mu = np.exp(lm)
        if not np.all(np.isfinite(mu)) or np.any(mu <= 1.0 + 1e-12):
            return 1e300, np.zeros(len(th))
        value = float(np.sum(sum_R * lm - (sum_R - n_R) * np.log(mu - 1.0)))
        g = sum_R - (sum_R - n_R) * mu / (mu - 1.0)
        return value, g @ dlog_mu(model, Rs, th)
    return f


def _diag_scale(f, th, lo, hi) -> np.ndarray:
    """1/sqrt of the diagonal of −ln L's Hessian at θ (forward differences of the gradient), 1 where it is
    not positive: the step that changes −ln L by about ½ in each parameter alone."""
    _, g0 = f(th)
    scale = np.ones(len(th))
    for i in range(len(th)):
        h = 1e-6 * max(1.0, abs(th[i]))
        t = th.copy()
        t[i] = th[i] + h if th[i] + h < hi[i] else th[i] - h
        v, g = f(t)
        d = (g[i] - g0[i]) / (t[i] - th[i])
        if v < 1e299 and np.isfinite(d) and d > 0:
            scale[i] = 1.0 / math.sqrt(d)
    return scale


def fit_suff(model: str, Rs, n_R, sum_R, theta0, polish: bool = False, fixed: dict | None = None):
    """The maximum-likelihood θ and −ln L from sufficient statistics: L-BFGS-B with the analytic gradient,
    in parameters scaled by the Hessian's diagonal at the start (unscaled, its first step along exp_R2's
    steep `a` overflows and it stops at the start); then Nelder–Mead within the same bounds, kept if it goes
    lower, when `polish` is asked or when the scaled gradient is not yet small.  `fixed` (index of θ ->
    value) holds those parameters at their values: the profile likelihood."""
    f = suff_nll(model, Rs, n_R, sum_R)
    bounds = _bounds(model, float(np.max(Rs)))
    for i, v in (fixed or {}).items():
        bounds[i] = (v, v)
    lo, hi = (np.array(b, dtype=float) for b in zip(*bounds))
    th0 = np.clip(np.asarray(theta0, dtype=float), np.minimum(lo + 1e-9, hi), np.maximum(hi - 1e-9, lo))
    free = lo < hi
    scale = _diag_scale(f, th0, lo, hi)

    def fu(u):
        v, g = f(th0 + scale * u)
        return v, g * scale
    ubounds = list(zip((lo - th0) / scale, (hi - th0) / scale))
    res = optimize.minimize(fu, np.zeros(len(th0)), jac=True, method="L-BFGS-B", bounds=ubounds,
                            options={"ftol": 1e-15, "gtol": 1e-10, "maxiter": 5000})
    x, fun = th0 + scale * res.x, float(res.fun)
    if polish or not np.all(np.abs(fu(res.x)[1][free]) < 1e-3):
        res2 = optimize.minimize(lambda t: f(t)[0], x, method="Nelder-Mead", bounds=bounds,
                                 options={"xatol": 1e-10, "fatol": 1e-10, "maxiter": 20000})
        if res2.fun <= fun:
            x = res2.x
    return np.asarray(x, dtype=float), float(f(x)[0])


def names(model: str) -> tuple:
    return {"power_law": ("ln_s0", "R_c", "gamma"), "exponential": ("ln_s0", "inv_R_0"),
            "exp_R2": ("ln_s0", "a"), "essential": ("ln_s0", "b", "R_c")}[model]


def theta_of(model: str, fit) -> np.ndarray:
    """θ of a fit, in the order of `names(model)`: from a ModelFit or its dict (its extra["theta"]),
    from a dict of reported parameters alone (s0 or ln_s0, with R_c and gamma, R_0 or R_0_10, a,
    or b and R_c), or θ given as a sequence."""
    if isinstance(fit, ModelFit):
        return np.asarray(fit.extra["theta"], dtype=float)
    if not isinstance(fit, dict):
        return np.asarray(fit, dtype=float)
    if "theta" in fit.get("extra", {}):
        return np.asarray(fit["extra"]["theta"], dtype=float)
    p = fit.get("params", fit)
    ln_s0 = p["ln_s0"] if "ln_s0" in p else math.log(p["s0"])
    if model == "exponential":
        inv_R0 = 1.0 / p["R_0"] if "R_0" in p else math.log(10.0) / p["R_0_10"]
        return np.array([ln_s0, inv_R0])
    return np.array([ln_s0] + [p[k] for k in names(model)[1:]], dtype=float)


def curve(model: str, fit, R) -> np.ndarray:
    """μ(R) = exp(ln μ(R; θ)) of a fit (anything `theta_of` takes), in avalanche sizes [disks];
    R in d_ave.  A power law or essential singularity is meaningful only below its R_c."""
    return np.exp(log_mu(model, R, theta_of(model, fit)))


def _bounds(model: str, R_max: float):
    inf = np.inf
    return {"power_law": [(-inf, inf), (R_max + 1e-6, R_max + RC_SPAN), (0.0, GAMMA_MAX)],
            "exponential": [(-inf, inf), (-inf, inf)],
            "exp_R2": [(-inf, inf), (-inf, inf)],
            "essential": [(-inf, inf), (0.0, inf), (R_max + 1e-6, R_max + RC_SPAN)]}[model]


def _line(x, y, w):
    A = np.vstack([np.ones_like(x), x]).T * np.sqrt(w)[:, None]
    coef, *_ = np.linalg.lstsq(A, y * np.sqrt(w), rcond=None)
    return coef


def start(model: str, R, mean, sem) -> np.ndarray:
    """A starting point from weighted straight lines of ln⟨s⟩ (a scan of R_c where the model has one)."""
    R, mean, sem = map(np.asarray, (R, mean, sem))
    y, w = np.log(mean), (mean / sem) ** 2
    if model == "exponential":
        return _line(R, y, w)
    if model == "exp_R2":
        return _line(R**2, y, w)
    best = None
    for Rc in R.max() + np.geomspace(0.01, RC_SPAN, 300):
        x = np.log(Rc - R) if model == "power_law" else 1.0 / (Rc - R)
        b0, b1 = _line(x, y, w)
        theta = (b0, Rc, -b1) if model == "power_law" else (b0, b1, Rc)
        if (model == "power_law" and not 0 <= theta[2] <= GAMMA_MAX) or (model == "essential" and theta[1] < 0):
            continue  # outside the fit's bounds: clipped there, the start would be far off (overflow)
        c2 = float(np.sum(w * (y - log_mu(model, R, theta)) ** 2))
        if best is None or c2 < best[0]:
            best = (c2, np.array(theta, dtype=float))
    if best is None:
        raise ValueError(f"{model}: no starting point with a positive exponent")
    return best[1]


@dataclass
class ModelFit:
    """One model fitted one way.  params/errors in the models' terms (`_report`); extra["theta"] is
    θ in the order of `names(model)`, and a weighted fit adds extra["covariance"], θ's covariance."""
    model: str
    method: str              # "wls" or "mle"
    params: dict
    errors: dict
    log_likelihood: float
    aic: float
    bic: float
    n: int                   # data points: values of R (wls) or avalanches (mle)
    chi2: float              # of the per-R means against the fitted curve, σ = their standard errors
    dof: int                 # values of R less parameters (the χ²'s degrees of freedom)
    chi2_dof: float          # chi2 / dof (NaN without a degree of freedom)
    at_bound: bool = False
    extra: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        return asdict(self)


def _report(model: str, theta, cov) -> tuple[dict, dict]:
    """Parameters in the models' own terms (s0, R_0 and R_0_10 for the exponential), with errors."""
    err = np.sqrt(np.clip(np.diag(cov), 0, None)) if cov is not None else np.full(len(theta), np.nan)
    p = dict(zip(names(model), map(float, theta)))
    e = dict(zip(names(model), map(float, err)))
    s0 = math.exp(p["ln_s0"]) if p["ln_s0"] < 700 else float("inf")  # a fit run to its bound can push it there
    p["s0"], e["s0"] = s0, s0 * e["ln_s0"]
    if model == "exponential":
        inv = p.pop("inv_R_0")
        einv = e.pop("inv_R_0")
        p["R_0"], e["R_0"] = 1.0 / inv, einv / inv**2
        p["R_0_10"], e["R_0_10"] = p["R_0"] * math.log(10.0), e["R_0"] * math.log(10.0)
    return p, e


def _at_bound(model, theta, R_max) -> bool:
    b = _bounds(model, R_max)
    return any(np.isfinite(hi) and v > hi - 1e-3 * (hi - lo if np.isfinite(lo) else 1) for v, (lo, hi) in zip(theta, b))


def _chi2(model, theta, R, mean, sem) -> tuple[float, int, float]:
    """χ² of the means against μ(R; θ), its degrees of freedom (values of R less parameters) and χ²/dof."""
    dof = len(R) - N_PARAMS[model]
    c2 = float(np.sum(((mean - curve(model, theta, R)) / sem) ** 2))
    return c2, dof, c2 / dof if dof > 0 else float("nan")


def usable(R, mean, sem) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The values of R with a finite positive mean and a finite positive standard error."""
    R, mean, sem = (np.asarray(a, dtype=float) for a in (R, mean, sem))
    ok = np.isfinite(R) & np.isfinite(mean) & np.isfinite(sem) & (sem > 0) & (mean > 0)
    return R[ok], mean[ok], sem[ok]


def fit_wls(model: str, R, mean, sem) -> ModelFit:
    """The paper's fit: least squares of the means ⟨s⟩ [disks] at R [d_ave] with σ = their s.e.
    (`scipy.optimize.curve_fit`, absolute_sigma), over the usable values of R; errors are the
    square roots of the covariance's diagonal, and ln L is that of independent Gaussian means."""
    R, mean, sem = usable(R, mean, sem)
    k = N_PARAMS[model]
    if len(R) < k:
        raise ValueError(f"the {model.replace('_', ' ')} has {k} parameters; {len(R)} usable values of R")
    bounds = _bounds(model, R.max())
    lo, hi = zip(*bounds)
    th0 = np.clip(start(model, R, mean, sem), np.array(lo) + 1e-9, np.array(hi) - 1e-9)
    # ln μ capped at 700 (μ ~ 1e304): a trial θ far out (γ → its bound) must not overflow to inf
    th, cov = optimize.curve_fit(lambda r, *t: np.exp(np.minimum(log_mu(model, r, t), 700.0)), R, mean, p0=th0, sigma=sem,
                                 absolute_sigma=True, bounds=(lo, hi), maxfev=20000)
    c2, dof, c2_dof = _chi2(model, th, R, mean, sem)
    lnL = -0.5 * c2 - float(np.sum(np.log(sem * math.sqrt(2 * math.pi))))
    p, e = _report(model, th, cov)
    return ModelFit(model=model, method="wls", params=p, errors=e, log_likelihood=lnL, aic=2 * k - 2 * lnL,
                    bic=k * math.log(len(R)) - 2 * lnL, n=len(R), chi2=c2, dof=dof, chi2_dof=c2_dof,
                    at_bound=_at_bound(model, th, R.max()), extra={"theta": th.tolist(), "covariance": cov.tolist()})


def geometric_loglik(sizes, mu) -> float:
    """Σ ln P(s) of sizes s ≥ 1, geometric with means mu (μ > 1; a mean of 1 or less is impossible)."""
    s, mu = np.asarray(sizes, dtype=float), np.asarray(mu, dtype=float)
    if np.any(mu <= 1.0):
        return -np.inf
    p = 1.0 / mu
    return float(np.sum(np.log(p) + (s - 1.0) * np.log1p(-p)))


def _hessian(f, x, rel=1e-4):
    x = np.asarray(x, dtype=float)
    h = rel * np.maximum(np.abs(x), 1e-2)
    n = len(x)
    H = np.zeros((n, n))
    for i in range(n):
        for j in range(i, n):
            ei, ej = np.eye(n)[i] * h[i], np.eye(n)[j] * h[j]
            H[i, j] = H[j, i] = (f(x + ei + ej) - f(x + ei - ej) - f(x - ei + ej) + f(x - ei - ej)) / (4 * h[i] * h[j])
    return H


def sufficient(R_each, sizes) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The geometric likelihood's sufficient statistics of non-null sizes: (the R present, the number of
    sizes at each, their sum) [d_ave, -, disks]."""
    R_each, sizes = np.asarray(R_each, dtype=float), np.asarray(sizes, dtype=float)
    Rs = np.unique(R_each)
    return (Rs, np.array([(R_each == r).sum() for r in Rs], dtype=float),
            np.array([sizes[R_each == r].sum() for r in Rs]))


ONE_SIDED_95 = 2.705543  # 2 Δln L of a one-sided 95 % bound on one parameter (χ²₁ at 90 %)


def rc_lower_bound(Rs, n_R, sum_R, theta, level: float = ONE_SIDED_95, polish: bool = True) -> dict:
    """The power law's R_c [d_ave] below which 2 [ln L(best) − ln L(R_c)] exceeds `level` (one-sided 95 %),
    from sufficient statistics, with (ln s0, γ) refitted within their bounds at each R_c (fit_suff with R_c
    fixed), starting from the maximum-likelihood θ: {bound, mle, at_top}.  at_top: the profile does not rise
    that far even just above the largest R, so the data give no bound.  `polish`: each profile fit ends with
    Nelder–Mead (fit_suff), slower and surer; without it, only where the scaled gradient is not yet small."""
    from scipy import optimize

    Rs, n_R, sum_R = (np.asarray(a, dtype=float) for a in (Rs, n_R, sum_R))
    theta = np.asarray(theta, dtype=float)
    best = [fit_suff("power_law", Rs, n_R, sum_R, theta)[1]]

    def rise(Rc: float) -> float:
        th0 = theta.copy()
        th0[1] = Rc
        th0[0] = theta[0] + theta[2] * math.log((Rc - Rs).mean() / (theta[1] - Rs).mean())
        nll = fit_suff("power_law", Rs, n_R, sum_R, th0, polish=polish, fixed={1: Rc})[1]
        best[0] = min(best[0], nll)
        return 2.0 * (nll - best[0]) - level

    lo = float(Rs.max()) + 1e-3
    if rise(lo) <= 0:
        return {"bound": lo, "mle": float(theta[1]), "at_top": True}
    return {"bound": float(optimize.brentq(rise, lo, float(theta[1]), xtol=1e-4)), "mle": float(theta[1]),
            "at_top": False}


def fit_mle(model: str, R_each, sizes, per_R_stats=None, theta0=None, polish: bool = True) -> ModelFit:
    """Maximum likelihood of the non-null sizes (R_each: the R of each), geometric with mean μ(R; θ)."""
    R_each, sizes = np.asarray(R_each, dtype=float), np.asarray(sizes, dtype=float)
    keep = sizes > 0
    R_each, sizes = R_each[keep], sizes[keep]
    Rs = np.unique(R_each)
    k = N_PARAMS[model]
    if len(Rs) < k:
        raise ValueError(f"{model} has {k} parameters; {len(Rs)} values of R")
    mean = np.array([sizes[R_each == r].mean() for r in Rs])
    sem = np.array([max(sizes[R_each == r].std(ddof=1), 1e-9) / math.sqrt((R_each == r).sum()) if (R_each == r).sum() > 1
                    else max(mean[i], 1.0) for i, r in enumerate(Rs)])
    th0 = np.asarray(theta0 if theta0 is not None else start(model, Rs, mean, sem), dtype=float)
    _, n_R, sum_R = sufficient(R_each, sizes)
    f = suff_nll(model, Rs, n_R, sum_R)
    nll = lambda th: f(th)[0]  # noqa: E731  (exactly −ln L: Σ ln[p (1−p)^(s−1)] has no other term)
    th, _ = fit_suff(model, Rs, n_R, sum_R, th0, polish=polish)
    cov = None
    if polish:
        try:
            cov = np.linalg.inv(_hessian(nll, th))
            if np.any(np.diag(cov) < 0):
                cov = None
        except np.linalg.LinAlgError:
            cov = None
    lnL = -nll(th)
    n = int(len(sizes))
    p, e = _report(model, th, cov)
    c2, dof, c2_dof = _chi2(model, th, Rs, mean, sem)
    return ModelFit(model=model, method="mle", params=p, errors=e, log_likelihood=lnL, aic=2 * k - 2 * lnL,
                    bic=k * math.log(n) - 2 * lnL, n=n, chi2=c2, dof=dof, chi2_dof=c2_dof,
                    at_bound=_at_bound(model, th, Rs.max()), extra={"theta": th.tolist()})


def geometric_below(x, mean):
    """P(S < x) of geometric sizes S >= 1 with mean `mean`: 1 - (1 - 1/mean)^(x - 1)."""
    return 1.0 - (1.0 - 1.0 / mean) ** (np.asarray(x) - 1)


def geometric_gof(sizes) -> dict:
    """χ² test of a geometric distribution (mean fitted) against non-null sizes, bins with ≥ 5 expected."""
    s = np.asarray(sizes, dtype=int)
    s = s[s > 0]
    n = len(s)
    if n < 20:
        return {"n": n, "chi2": float("nan"), "dof": 0, "p_value": float("nan")}
    q = np.quantile(s, np.linspace(0, 1, min(12, n // 5) + 1)[1:-1])
    edges = np.unique(np.r_[1, np.ceil(q).astype(int), s.max() + 1])
    expected = n * np.diff(np.r_[geometric_below(edges[:-1], s.mean()), 1.0])
    observed = np.histogram(s, bins=np.r_[edges[:-1], np.inf])[0]
    dof = len(observed) - 2
    if dof < 1:
        return {"n": n, "chi2": float("nan"), "dof": 0, "p_value": float("nan")}
    c2 = float(np.sum((observed - expected) ** 2 / expected))
    return {"n": n, "chi2": c2, "dof": int(dof), "p_value": float(stats.chi2.sf(c2, dof))}


SMALL_S_FRACTION = 0.1   # the small avalanches: s <= this fraction of <s>


def small_s(sizes) -> dict:
    """The non-null avalanches with s <= c = max(1, floor(SMALL_S_FRACTION <s>)) against the geometric law of
    the same mean: observed, expected n q with q = 1 - (1 - 1/<s>)^c, and the variance n q (1 - q) of
    the count under that law (avalanches taken as independent; the mean's own error is left out)."""
    s = np.asarray(sizes, dtype=int)
    s = s[s > 0]
    n = len(s)
    if n == 0:
        return {"n": 0, "cut": 0, "observed": 0, "expected": float("nan"), "variance": float("nan")}
    mean = s.mean()
    cut = max(1, int(math.floor(SMALL_S_FRACTION * mean)))
    q = float(geometric_below(cut + 1, mean)) if mean > 1 else 1.0
    return {"n": n, "cut": cut, "observed": int((s <= cut).sum()), "expected": float(n * q),
            "variance": float(n * q * (1.0 - q))}


def small_s_summary(per_R: dict) -> dict:
    """Observed over expected small avalanches per R and pooled over R, each with its error and its
    distance from the geometric law in σ (the count's binomial s.d. under that law)."""
    def ratio(obs, exp, var):
        sd = math.sqrt(var) if var > 0 else float("nan")
        return {"observed": int(obs), "expected": float(exp), "ratio": obs / exp if exp > 0 else float("nan"),
                "ratio_err": sd / exp if exp > 0 else float("nan"), "sigmas": (obs - exp) / sd if sd > 0 else float("nan")}
    rows = {R: {"cut": e["cut"], **ratio(e["observed"], e["expected"], e["variance"])}
            for R, e in per_R.items() if e["n"]}
    live = [e for e in per_R.values() if e["n"]]
    pooled = ratio(sum(e["observed"] for e in live), sum(e["expected"] for e in live), sum(e["variance"] for e in live))
    return {"fraction": SMALL_S_FRACTION, "per_R": rows, "all": {"n": sum(e["n"] for e in live), **pooled}}


RANK_METHOD = "mle"  # the fit whose AIC ranks the models: the one that uses every avalanche
FIT_ERRORS = (ValueError, RuntimeError, OverflowError)


def fit_both(model: str, nonnull, per_R) -> dict:
    """{"wls": ..., "mle": ...} of one model, each a ModelFit dict or {"error": why}; the maximum
    likelihood starts from the weighted fit's θ when there is one."""
    entry, theta0 = {}, None
    try:
        w = fit_wls(model, per_R["R"], per_R["mean"], per_R["sem"])
        entry["wls"], theta0 = w.to_dict(), w.extra["theta"]
    except FIT_ERRORS as exc:
        entry["wls"] = {"error": str(exc)}
    try:
        entry["mle"] = fit_mle(model, nonnull["R"], nonnull["size"], theta0=theta0).to_dict()
    except FIT_ERRORS as exc:
        entry["mle"] = {"error": str(exc)}
    return entry


def ranking(models: dict) -> list[dict]:
    """The models with a RANK_METHOD fit, best (lowest AIC) first: [{model, aic, delta_aic}]."""
    aic = {m: e[RANK_METHOD]["aic"] for m, e in models.items() if "aic" in e.get(RANK_METHOD, {})}
    ranked = sorted(aic, key=aic.get)
    return [{"model": m, "aic": aic[m], "delta_aic": aic[m] - aic[ranked[0]]} for m in ranked]


def distribution_tests(table) -> tuple[dict, dict]:
    """Per R (keys "3.40", ...): the geometric χ² test of the sizes, and the small-s summary."""
    gof, small = {}, {}
    for R, grp in table.groupby("R"):
        sizes = grp["size"].to_numpy()
        gof[f"{R:.2f}"] = geometric_gof(sizes)
        small[f"{R:.2f}"] = small_s(sizes)
    return gof, small_s_summary(small)


def compare(table, per_R, n_boot: int = 0, n_lr: int = 0) -> dict:
    """Every model by both methods (`models[m]["wls"]`, `models[m]["mle"]`), the ranking by the MLE's
    AIC and the geometric tests per R; with n_boot block-bootstrap intervals of each model's MLE
    parameters (`models[m]["bootstrap_intervals"]`), with n_lr the probability that the best model
    is wrong against each rival (`p_wrong`)."""
    nz = table[table["size"] > 0]
    out = {"models": {m: fit_both(m, nz, per_R) for m in MODELS}}
    out["ranking"] = ranking(out["models"])
    out["geometric_gof"], out["small_s"] = distribution_tests(table)
    mle = {m: e["mle"] for m, e in out["models"].items() if "aic" in e["mle"]}
    if n_boot and mle:
        for m, iv in bootstrap_intervals(table, mle, n_boot).items():
            out["models"][m]["bootstrap_intervals"] = iv
    best = out["ranking"][0]["model"] if out["ranking"] else None
    if n_lr and best in mle:
        out["p_wrong"] = {"best": best, "against": lr_bootstrap(table, mle, best, n_lr)}
    return out


def paper_shape(R, mean, sem) -> dict:
    """The paper's power law with its R_c and γ held and only s0 fitted to our means ⟨s⟩ [disks]
    (weighted least squares, σ = s.e., which is linear in s0): s0 ± s0_err, χ² and χ²/dof (n − 1
    degrees of freedom), and the p-value of that χ².  It asks whether our ⟨s⟩(R) has the paper's
    shape, whatever its scale."""
    R, mean, sem = (np.asarray(v, dtype=float) for v in (R, mean, sem))
    ok = np.isfinite(mean) & np.isfinite(sem) & (sem > 0)
    R, mean, sem = R[ok], mean[ok], sem[ok]
    if len(R) == 0:
        return {"error": "no R with a mean and a standard error"}
    g = paper.power_law_shape(R)
    w = 1.0 / sem**2
    s0 = float(np.sum(w * mean * g) / np.sum(w * g * g))
    chi2 = float(np.sum(w * (mean - s0 * g) ** 2))
    dof = len(R) - 1
    return {"R_c": paper.POWER_LAW["R_c"], "gamma": paper.POWER_LAW["gamma"], "s0": s0,
            "s0_err": float(1.0 / np.sqrt(np.sum(w * g * g))), "chi2": chi2, "dof": dof,
            "chi2_dof": chi2 / dof if dof else float("nan"),
            "p_value": float(stats.chi2.sf(chi2, dof)) if dof else float("nan")}


# ---------------------------------------------------------------- errors that respect the data

BLOCK = 25     # avalanches per block when an R has few runs
MIN_RUNS = 10  # with at least this many runs at an R, whole runs are the bootstrap's units


def block_resample(table, rng, block: int = BLOCK):
    """One block-bootstrap replicate, stratified by R: the runs (seeds) at an R drawn with replacement
    when there are MIN_RUNS or more, else blocks of `block` consecutive avalanches of its runs
    (avalanches of one run are correlated, so single avalanches are never the unit)."""
    parts = []
    for _, grp in table.groupby("R"):
        us = units(grp, None if grp["seed"].nunique() >= MIN_RUNS else block)
        parts += [us[i] for i in draw(rng, len(us))]
    return pd.concat(parts, ignore_index=True)


def bootstrap_intervals(table, fits: dict, n_boot: int = 200, seed: int = 1, level: float = 0.95,
                        block: int = BLOCK) -> dict:
    """Percentile intervals of each model's maximum-likelihood parameters over block-bootstrap
    replicates (runs, or blocks of one run).  fits: model -> its MLE ModelFit dict (the start)."""
    rng = np.random.default_rng(seed)
    draws: dict = {m: [] for m in fits}
    thetas: dict = {m: [] for m in fits}
    for _ in range(n_boot):
        rep = block_resample(table, rng, block)
        nz = rep[rep["size"] > 0]
        for m, f in fits.items():
            try:
                fit = fit_mle(m, nz["R"], nz["size"], theta0=f["extra"]["theta"], polish=False)
            except (ValueError, RuntimeError):
                continue
            draws[m].append(fit.params)
            thetas[m].append(fit.extra["theta"])
    lo, hi = 50 * (1 - level), 50 * (1 + level)
    z = float(stats.norm.ppf(0.5 + level / 2))
    out = {}
    for m, rows in draws.items():
        if len(rows) < 2:
            continue
        est = fits[m]["params"]
        out[m] = {"replicates": len(rows), "level": level, "interval": {}, "percentile": {}, "se": {},
                  "theta_draws": thetas[m]}  # the replicates' θ: bands of the fitted curve
        for k in rows[0]:
            v = np.array([r[k] for r in rows], dtype=float)
            se = float(np.std(v, ddof=1))
            # the normal interval from the bootstrap's standard error: right with few replicates, where
            # the percentiles of a few dozen draws are too narrow; the percentiles are given beside it
            out[m]["se"][k] = se
            out[m]["interval"][k] = [est[k] - z * se, est[k] + z * se]
            out[m]["percentile"][k] = [float(np.percentile(v, lo)), float(np.percentile(v, hi))]
    return out


def simulate(model: str, theta, counts: dict, rng) -> pd.DataFrame:
    """Non-null geometric sizes with mean μ(R; θ), `counts[R]` of them at each R."""
    rows = []
    for R, n in counts.items():
        mu = float(curve(model, theta, [R])[0])
        if not 1.0 < mu < 1e12:
            raise ValueError(f"{model}: mean {mu:g} at R = {R} cannot be simulated")
        rows.append(pd.DataFrame({"R": R, "seed": 1, "index": np.arange(1, n + 1), "size": rng.geometric(1.0 / mu, n)}))
    return pd.concat(rows, ignore_index=True)


def lr_bootstrap(table, fits: dict, best: str, n_sim: int = 100, seed: int = 2) -> dict:
    """For each rival of the best model: the probability that data made by the rival (its MLE fit,
    the same numbers of avalanches per R) favour `best` at least as much as ours do, i.e. that the
    preference is wrong (parametric bootstrap of the log-likelihood ratio)."""
    rng = np.random.default_rng(seed)
    nz = table[table["size"] > 0]
    counts = nz.groupby("R").size().to_dict()
    out = {}
    for rival, f in fits.items():
        if rival == best:
            continue
        observed = fits[best]["log_likelihood"] - f["log_likelihood"]
        hits = done = 0
        for _ in range(n_sim):
            try:
                sim = simulate(rival, f["extra"]["theta"], counts, rng)
                lb = fit_mle(best, sim["R"], sim["size"], theta0=fits[best]["extra"]["theta"], polish=False).log_likelihood
                lr = fit_mle(rival, sim["R"], sim["size"], theta0=f["extra"]["theta"], polish=False).log_likelihood
            except (ValueError, RuntimeError):
                continue
            done += 1
            hits += (lb - lr) >= observed
        out[rival] = {"delta_log_likelihood": observed, "simulations": done,
                      "p_wrong": (hits + 1) / (done + 1) if done else float("nan")}
    return out


def _crossing(a: float, b: float, cov, y_target: float, target_err_ln: float) -> dict:
    """Where ln y = a + b ln x reaches ln y_target: ln x* (`ln_x`, finite however flat the line), x* (inf or 0
    beyond floating point), and the error of ln x* by the delta method over cov of (a, b) and the target's
    own error."""
    if b == 0.0:  # a flat line reaches no other value
        return {"ln_x": math.copysign(math.inf, math.log(y_target) - a), "x": math.inf if math.log(y_target) > a
                else 0.0, "err_ln": math.inf, "slope": 0.0, "slope_err": math.sqrt(cov[1, 1])}
    lxs = (math.log(y_target) - a) / b
    grad = np.array([-1.0 / b, -lxs / b])  # d ln x* / d(a, b)
    var = float(grad @ cov @ grad) + (target_err_ln / b) ** 2
    return {"ln_x": lxs, "x": math.exp(lxs) if lxs < 700.0 else math.inf, "err_ln": math.sqrt(var),
            "slope": float(b), "slope_err": math.sqrt(cov[1, 1])}


def crossing_of_power_law(x, y, err_ln, y_target: float, target_err_ln: float) -> dict:
    """Where y = c x^b, fitted by weighted least squares of ln y on ln x (weights 1/err_ln²), reaches
    y_target: x*, and the error of ln x* by the delta method over the fit's covariance and the target's
    own error.  With two points the line passes through both (no dof); with more, chi2/dof is given and
    a scatter beyond the errors (chi2/dof > 1) scales the covariance by it (Birge)."""
    lx, ly, e = np.log(np.asarray(x, float)), np.log(np.asarray(y, float)), np.asarray(err_ln, float)
    if len(lx) < 2 or np.ptp(lx) == 0:
        raise ValueError("a crossing needs two or more distinct x")
    A = np.c_[np.ones_like(lx), lx] / e[:, None]
    cov = np.linalg.inv(A.T @ A)
    a, b = cov @ A.T @ (ly / e)
    resid = (ly - a - b * lx) / e
    dof = len(lx) - 2
    if dof > 0:
        cov = cov * max(1.0, float(resid @ resid) / dof)
    return dict(_crossing(float(a), float(b), cov, y_target, target_err_ln),
                chi2_dof=float(resid @ resid / dof) if dof > 0 else float("nan"), points=len(lx))



def crossing_of_log_binomial(x, k, n, dispersion, p_target: float, target_err_ln: float,
                             max_iter: int = 100) -> dict:
    """Where a probability p = c x^b reaches p_target, with p fitted to counts k of n (nulls of avalanches) by
    maximum likelihood of the binomial with a log link (ln p linear in ln x), not by least squares of ln(k/n):
    a count of a few, or none, then enters with the weight its p gives it, not the weight its own scatter
    gives.  `dispersion` φ ≥ 1 per point is the variance of its k over the binomial's (clustered nulls: the
    square of the block-bootstrap error over the binomial one); a point enters as k/φ of n/φ (quasi-
    likelihood).  Fisher scoring from the least-squares line; the covariance is the inverse Fisher
    information, scaled by the Pearson χ²/dof where that exceeds 1 (as crossing_of_power_law scales by its
    χ²/dof).  x* and the error of ln x* by the delta method with the target's own error, in the keys of
    crossing_of_power_law."""
    lx = np.log(np.asarray(x, float))
    k, n, phi = (np.asarray(v, float) for v in (k, n, dispersion))
    if len(lx) < 2 or np.ptp(lx) == 0:
        raise ValueError("a crossing needs two or more distinct x")
    if np.any(n <= 0) or np.any(k < 0) or np.any(k > n) or np.any(phi < 1.0) or not 0 < k.sum() < n.sum():
        raise ValueError("a binomial crossing needs 0 <= k <= n, n > 0, dispersion >= 1, and some k > 0 and < n")
    w = 1.0 / phi
    X = np.c_[np.ones_like(lx), lx]
    pooled = np.array([math.log(k.sum() / n.sum()), 0.0])  # one p for all: a start inside p < 1
    pos = k > 0
    theta = (np.linalg.lstsq(X[pos], np.log(k[pos] / n[pos]), rcond=None)[0]
             if pos.sum() >= 2 and np.ptp(lx[pos]) > 0 else pooled)

    def probs(t):
        return np.exp(X @ t)

    def loglik(t):
        # xlogy: a point without nulls whose p underflows to 0 far along the line adds 0 (its limit), not nan
        q = probs(t)
        if np.any(q >= 1.0):
            return -np.inf
        return float(w @ (special.xlogy(k, q) + (n - k) * np.log1p(-q)))

    if not np.isfinite(loglik(theta)):
        theta = pooled

    def information(q):
        return (X * (w * n * q / (1.0 - q))[:, None]).T @ X

    for _ in range(max_iter):
        q = probs(theta)
        score = X.T @ (w * (k - n * q) / (1.0 - q))
        try:
            step = np.linalg.solve(information(q), score)
        except np.linalg.LinAlgError:
            raise ValueError("the binomial crossing's information is singular (the counts separate)") from None
        ll0, t = loglik(theta), 1.0
        while not loglik(theta + t * step) >= ll0 - 1e-12:
            t /= 2.0  # halve the step until the likelihood does not fall (p stays below 1, above 0 where k > 0)
            if t < 1e-8:
                break
        if t < 1e-8:
            if np.max(np.abs(step)) < 1e-6:
                break  # at the optimum to rounding: no step of the likelihood's size is left
            raise ValueError("the binomial crossing's fit found no step up its likelihood")
        theta = theta + t * step
        if np.max(np.abs(t * step)) < 1e-10:
            break
    else:
        raise ValueError("the binomial crossing's fit did not converge (the counts may separate)")
    q = probs(theta)  # the start's likelihood is finite and no step lowers it: p < 1, and p > 0 wherever k > 0
    try:
        cov = np.linalg.inv(information(q))
    except np.linalg.LinAlgError:
        raise ValueError("the binomial crossing's information is singular (the counts separate)") from None
    pearson = float(np.sum(np.where(q > 0.0, w * (k - n * q) ** 2 / (n * np.maximum(q, 1e-300) * (1.0 - q)), 0.0)))
    dof = int(np.sum(q > 0.0)) - 2  # a point whose p underflowed to 0 adds nothing to the fit: not a dof
    if dof > 0:
        cov = cov * max(1.0, pearson / dof)
    return dict(_crossing(float(theta[0]), float(theta[1]), cov, p_target, target_err_ln),
                chi2_dof=pearson / dof if dof > 0 else float("nan"), points=len(lx))


def common_crossing(x, err_ln) -> dict:
    """One factor for several crossings x*_t (crossing_of_power_law: x and the error of its ln): the weighted
    mean of ln x*, its error, and the χ² of the crossings about it with len - 1 dof and its p (do they agree?).
    Where they scatter beyond their errors the mean's error is scaled by sqrt(χ²/dof) (Birge), as
    crossing_of_power_law scales its covariance."""
    lx, e = np.log(np.asarray(x, float)), np.asarray(err_ln, float)
    if len(lx) < 2:
        raise ValueError("a common crossing needs two or more crossings")
    w = 1.0 / e ** 2
    m = float(w @ lx / w.sum())
    chi2, dof = float(w @ (lx - m) ** 2), len(lx) - 1
    err = math.sqrt(1.0 / w.sum()) * math.sqrt(max(1.0, chi2 / dof))
    return {"x": math.exp(m), "err_ln": err, "chi2": chi2, "dof": dof, "p": float(stats.chi2.sf(chi2, dof)),
            "z": (lx - m) / e}
