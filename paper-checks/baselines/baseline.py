#!/usr/bin/env python3
"""Python baseline for qsr-sched's timings (see README.md in this folder).

Reads instances.json / samples.f64 written by `cargo run --release --example bench_baseline --
--export paper-checks/baselines` and times, with medians over repeats (timeit):

(a) the KYP LMI of `qsr-sched verify`, non-singular case (R-hat > 0, no reduction):
    maximise t s.t. P - tI >= 0, M(P) + tI <= 0, t <= cap, with
    M(P) = [[PA + A'P - C'QC, PB - (C'S + C'QD)], [., -(D'QD + D'S + S'D + R)]],
    solved by CVXPY with Clarabel;
(b) the bounds of Theorems 1 and 2 over the same (K, n, n) sample stacks with numpy's batched
    SVD: sigma_bar_y,i, sigma_bar_u,i, nu_bar_u,i, sigma_bar_Psi (SVD of the stacked
    [Phi_y,1 ... Phi_y,N]), the Lemma 3 sums, the pseudo-commutation residuals and their
    tolerances, and the scalar formulas of Theorem 1, Lemma 2 and Lemma 3.

Prints one JSON object. Exits 0 with a message if numpy / cvxpy / clarabel are missing.
"""
import json
import os
import sys
import timeit

try:
    import numpy as np
    import cvxpy as cp
    import clarabel  # noqa: F401  (the solver CVXPY calls)
except ImportError as e:  # pragma: no cover
    print(json.dumps({"skipped": f"missing Python package: {e.name}; pip install cvxpy clarabel numpy"}))
    sys.exit(0)

HERE = os.path.dirname(os.path.abspath(__file__))
REPEATS = int(os.environ.get("BASELINE_REPEATS", "7"))


def load():
    with open(os.path.join(HERE, "instances.json")) as f:
        inst = json.load(f)
    th = inst["theorems"]
    raw = np.fromfile(os.path.join(HERE, th["samples_file"]), dtype="<f8")
    samples = raw.reshape(th["n_sub"], 2, th["k"], th["n"], th["n"])
    return inst, samples


def kyp_problem(k):
    a, b, c, d = (np.array(k[x]) for x in "abcd")
    q, s, r = (np.array(k[x]) for x in "qsr")
    n, nu = b.shape
    qh = c.T @ q @ c
    sh = c.T @ s + c.T @ q @ d
    rh = d.T @ q @ d + d.T @ s + s.T @ d + r
    rh = (rh + rh.T) / 2
    assert np.linalg.eigvalsh(rh).min() > 0, "baseline assumes the non-singular case R-hat > 0"
    cap = max(np.abs(m).max() for m in (a, b, c, d, qh, sh, rh))
    p = cp.Variable((n, n), symmetric=True)
    t = cp.Variable()
    m11 = p @ a + a.T @ p - qh
    m12 = p @ b - sh
    m = cp.bmat([[m11, m12], [m12.T, -rh]])
    ms = (m + m.T) / 2
    cons = [p - t * np.eye(n) >> 0, ms + t * np.eye(n + nu) << 0, t <= cap]
    return cp.Problem(cp.Maximize(t), cons), t


def solve_kyp(k):
    prob, t = kyp_problem(k)  # build + canonicalise + solve, as `verify` builds its problem each call
    prob.solve(solver=cp.CLARABEL)
    return prob.status, float(t.value)


def bounds(inst, samples):
    th = inst["theorems"]
    nsub, n = th["n_sub"], th["n"]
    S = np.array(th["s"])
    Q = [np.array(x) for x in th["q"]]
    R = [np.array(x) for x in th["r"]]
    phi_u, phi_y = samples[:, 0], samples[:, 1]  # (N, K, n, n)
    sv_u = np.linalg.svd(phi_u, compute_uv=False)  # (N, K, n), decreasing
    sv_y = np.linalg.svd(phi_y, compute_uv=False)
    sig_y = sv_y[..., 0].max(axis=1)
    sig_u = sv_u[..., 0].max(axis=1)
    nu_u = sv_u[..., -1].min(axis=1)
    # Pseudo-commutation residuals ||Phi_y' S - S Phi_u||_F and tolerances.
    res = np.linalg.norm(np.swapaxes(phi_y, -1, -2) @ S - S @ phi_u, axis=(-2, -1))
    snorm = np.linalg.svd(S, compute_uv=False)[0]
    tol = 1e-9 * (sv_y[..., 0] + sv_u[..., 0]) * snorm * n
    commute = bool((res <= tol).all())
    # Theorem 1.
    eps = np.array([-np.linalg.eigvalsh(q).max() for q in Q])
    lr = np.array([np.linalg.eigvalsh(r).max() for r in R])
    sy2 = sig_y ** 2
    delta = np.where(lr > 0, lr * sy2 * sig_u ** 2, lr * sy2 * nu_u ** 2)
    sigma_s = snorm
    s_bar = sum(S * (sy2[i] / eps[i]) for i in range(nsub))
    delta_bar = float(np.sum(delta + sy2 ** 2 * sigma_s ** 2 / eps))
    nu_sbar = np.linalg.svd(s_bar, compute_uv=False)[-1]
    eps_min = eps.min()
    delta_hat = nsub * delta_bar - eps_min * nu_sbar ** 2
    # Theorem 2: Lemma 2 (sigma_bar_Psi from the stacked [Phi_y,1 ... Phi_y,N]) and Lemma 3.
    psi = np.concatenate(list(phi_y), axis=-1)  # (K, n, nN)
    sig_psi = np.linalg.svd(psi, compute_uv=False)[:, 0].max()
    eps2 = max(eps_min, 0.0) / sig_psi ** 2
    pos, neg = lr > 0, lr < 0
    sbu = (sv_u[pos, :, 0] ** 2).sum(axis=0).max() if pos.any() else 0.0
    nbu = (sv_u[neg, :, -1] ** 2).sum(axis=0).min() if neg.any() else 0.0
    dmax = lr[pos].max() if pos.any() else 0.0
    dmin = (-lr[neg]).min() if neg.any() else 0.0
    delta2 = dmax * sbu - dmin * nbu
    return {
        "sigma_bar_y": sig_y.tolist(), "sigma_bar_u": sig_u.tolist(), "nu_bar_u": nu_u.tolist(),
        "theorem1_delta_hat": float(delta_hat), "sigma_bar_psi": float(sig_psi),
        "theorem2_epsilon": float(eps2), "theorem2_delta": float(delta2), "pseudo_commute": commute,
    }


def median_ms(f, repeats):
    f()
    times = timeit.repeat(f, number=1, repeat=repeats)
    return 1e3 * sorted(times)[len(times) // 2]


def main():
    inst, samples = load()
    status, t = solve_kyp(inst["kyp"])
    vals = bounds(inst, samples)
    rust = inst["theorems"]["rust"]
    agree = {k: float(np.max(np.abs(np.array(vals[k]) - np.array(rust[k])) / np.maximum(1.0, np.abs(np.array(rust[k])))))
             for k in rust}
    out = {
        "repeats": REPEATS,
        "kyp_cvxpy_clarabel_ms": median_ms(lambda: solve_kyp(inst["kyp"]), REPEATS),
        "kyp_status": status, "kyp_margin_t": t,
        "theorems_1_2_numpy_ms": median_ms(lambda: bounds(inst, samples), REPEATS),
        "max_rel_diff_vs_rust": agree,
        "versions": {"numpy": np.__version__, "cvxpy": cp.__version__},
    }
    print(json.dumps(out))


if __name__ == "__main__":
    main()
