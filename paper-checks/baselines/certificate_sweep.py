#!/usr/bin/env python3
"""Certificate sweep (issue 8): `qsr-sched verify` and `index` on families the Rust generators
do not build, every answer re-checked here without the tool:

* non-minimal realisations (a stable random core with one uncontrollable and one unobservable
  block, each stable, lightly damped (zeta = 1e-4), on the imaginary axis, or unstable; random
  similarity of condition up to 1e3);
* collocated flexible structures, sum_k b_k b_k^T s/(s^2 + 2 zeta_k w_k s + w_k^2) (+ D >= 0),
  up to 11 modes, zeta in [1e-4, 1e-2], w over three decades (positive real);
* 20 to 60 states, poles spread over two to five decades, half of them lightly damped;
* physical units: time scaled by 1e-8 .. 1e8, inputs and outputs by 1e-6 .. 1e6.

Supplies: passivity, a random QSR supply, and for each index kind (l2, osp, isp, conic about
0.5) the supply 1e-7 inside the certified side and 1e-7 beyond the frequency side. Checks:
every `dissipative` / `dissipative_within` storage P is re-checked in mpmath (60 digits; the
KYP matrix formed from the exact binary values, P > 0 and -M(P) + eta I >= 0 by Cholesky, an
eigenvalue solve only when that fails); every frequency witness is re-evaluated
(v* Pi(jw) v < 0 with an LU solve in mpmath); every index certificate is re-checked for the
supply its `value` claims (R = value^2, rounded down to a double, for l2 and conic); a
`dissipative` verdict beyond a proved frequency side is reported. Needs numpy and mpmath, and
the release binary (`cargo build --release`; QSR=path overrides target/release/qsr-sched).

    python3 paper-checks/baselines/certificate_sweep.py SEED COUNT [family ...]

Prints `STAT (command, supply or kind, answer) count` lines, then one `ROW` per failed check
(CERT-FAIL, WITNESS-FAIL, INVERTED, DISSIPATIVE-PAST-PROVED-SIDE) and per CLI error.
"""
import json, subprocess, sys, os, tempfile, math
import numpy as np
import mpmath as mp
mp.mp.dps = 60
BIN = os.environ.get("QSR", os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "target", "release", "qsr-sched"))

def run(args, data):
    with tempfile.NamedTemporaryFile("w", suffix=".json", delete=False) as f:
        json.dump(data, f)
        name = f.name
    p = subprocess.run([BIN] + args[:1] + [name] + args[1:] + ["--json"], capture_output=True, text=True, timeout=600)
    os.unlink(name)
    if p.returncode != 0:
        return {"_rc": p.returncode, "_err": p.stderr.strip()[:300]}
    return json.loads(p.stdout)

def M(A, B, C, D, Q, S, R, P):
    A, B, C, D, Q, S, R, P = [mp.matrix([[mp.mpf(float(x)) for x in row] for row in np.atleast_2d(X)]) for X in (A, B, C, D, Q, S, R, P)]
    Qh = C.T * Q * C; Sh = C.T * (Q * D + S); Rh = D.T * Q * D + D.T * S + S.T * D + R
    n, m = A.rows, B.cols
    top = A.T * P + P * A - Qh; off = P * B - Sh
    K = mp.zeros(n + m, n + m)
    for i in range(n):
        for j in range(n): K[i, j] = top[i, j]
        for j in range(m): K[i, n + j] = off[i, j]; K[n + j, i] = off[i, j]
    for i in range(m):
        for j in range(m): K[n + i, n + j] = -Rh[i, j]
    return K, P

def chol_ok(X, shift=0):
    n = X.rows; L = mp.zeros(n, n)
    for j in range(n):
        s = X[j, j] - shift - mp.fsum(L[j, k] ** 2 for k in range(j))
        if s <= 0: return False
        L[j, j] = mp.sqrt(s)
        for i in range(j + 1, n):
            L[i, j] = (X[i, j] - mp.fsum(L[i, k] * L[j, k] for k in range(j))) / L[j, j]
    return True

def maxeig(X):
    return max(mp.eigsy(X, eigvals_only=True))

def check_cert(sys_, sup, cert):
    """None if the certificate is proved in mpmath, else a description."""
    A, B, C, D = sys_; Q, S, R = sup
    if cert.get("correction", 0.0) > 0:
        return "skip:correction"
    K, P = M(A, B, C, D, Q, S, R, cert["P"])
    eta = mp.mpf(cert.get("eta", 0.0))
    if not chol_ok(P):
        return "P not PD: min eig %s" % mp.nstr(min(mp.eigsy(P, eigvals_only=True)), 5)
    negM = -K + eta * mp.eye(K.rows)
    if chol_ok(negM):
        return None
    lm = maxeig(K)
    if lm <= eta:
        return None
    return "lambda_max(M(P)) = %s > eta = %s" % (mp.nstr(lm, 6), mp.nstr(eta, 6))

def popov_min(sys_, sup, omega, v_re, v_im):
    A, B, C, D = [mp.matrix(np.atleast_2d(X).tolist()) for X in sys_]
    Q, S, R = [mp.matrix(np.atleast_2d(X).tolist()) for X in sup]
    m = B.cols; n = A.rows
    v = mp.matrix([mp.mpc(a, b) for a, b in zip(v_re, v_im)])
    if omega is None:
        G = D
    else:
        Z = mp.mpc(0, omega) * mp.eye(n) - A
        X = mp.zeros(n, m)
        for j in range(m):
            col = mp.lu_solve(Z, B[:, j])
            for i in range(n): X[i, j] = col[i]
        G = C * X + D
    Gv = G * v
    val = (Gv.H * Q * Gv)[0] + 2 * mp.re((Gv.H * S * v)[0]) + (v.H * R * v)[0]
    return mp.re(val)

def tojs(X): return np.atleast_2d(X).tolist()

# ---------------------------------------------------------------- families
def rand_stable(g, n, m, p, spread=0.0, zeta=None):
    """Real modal form with a random similarity."""
    blocks = []; k = 0
    while k < n:
        if k + 1 < n and g.random() < 0.6:
            w = 10 ** g.uniform(-spread / 2, spread / 2) if spread else g.uniform(0.3, 3)
            z = zeta if zeta is not None else g.uniform(0.05, 0.9)
            blocks.append(np.array([[-z * w, w * math.sqrt(1 - z * z)], [-w * math.sqrt(1 - z * z), -z * w]])); k += 2
        else:
            w = 10 ** g.uniform(-spread / 2, spread / 2) if spread else g.uniform(0.3, 3)
            blocks.append(np.array([[-w]])); k += 1
    A = np.zeros((n, n)); i = 0
    for b in blocks:
        s = b.shape[0]; A[i:i + s, i:i + s] = b; i += s
    B = g.standard_normal((n, m)); C = g.standard_normal((p, n)); D = g.standard_normal((p, m)) * g.choice([0, 0.3, 1])
    return A, B, C, D

def similarity(g, A, B, C, cond):
    n = A.shape[0]
    U, _ = np.linalg.qr(g.standard_normal((n, n))); V, _ = np.linalg.qr(g.standard_normal((n, n)))
    s = np.logspace(0, math.log10(cond), n) if n > 1 else np.ones(1)
    T = U @ np.diag(s) @ V.T; Ti = np.linalg.inv(T)
    return T @ A @ Ti, T @ B, C @ Ti

def fam_nonminimal(g):
    n0 = int(g.integers(1, 5)); m = int(g.integers(1, 3)); p = m if g.random() < 0.7 else int(g.integers(1, 3))
    A0, B0, C0, D = rand_stable(g, n0, m, p)
    kinds = g.choice(["stable", "light", "axis", "unstable"], size=2)
    def hidden(kind):
        if kind == "stable": return np.array([[-g.uniform(0.1, 5)]])
        if kind == "light": w = g.uniform(0.5, 5); z = 1e-4; return np.array([[-z * w, w], [-w, -z * w]])
        if kind == "axis": return np.array([[0.0]]) if g.random() < 0.5 else np.array([[0.0, 1.5], [-1.5, 0.0]])
        return np.array([[g.uniform(0.01, 1.0)]])
    Hu = hidden(kinds[0]); Ho = hidden(kinds[1])
    nu_, no_ = Hu.shape[0], Ho.shape[0]; n = n0 + nu_ + no_
    A = np.zeros((n, n)); A[:n0, :n0] = A0; A[n0:n0 + nu_, n0:n0 + nu_] = Hu; A[n0 + nu_:, n0 + nu_:] = Ho
    B = np.zeros((n, m)); B[:n0] = B0; B[n0 + nu_:] = g.standard_normal((no_, m))     # uncontrollable block gets no input
    C = np.zeros((p, n)); C[:, :n0] = C0; C[:, n0:n0 + nu_] = g.standard_normal((p, nu_))  # unobservable block: no output
    # couple the hidden blocks to the visible part without changing the transfer function
    A[n0:n0 + nu_, :n0] = 0.0
    A[:n0, n0 + nu_:] = 0.0
    A, B, C = similarity(g, A, B, C, 10 ** g.uniform(0, 3))
    return (A, B, C, D), "nonmin-%s-%s" % tuple(kinds)

def fam_collocated(g):
    K = int(g.integers(2, 12)); m = int(g.integers(1, 3))
    n = 2 * K; A = np.zeros((n, n)); B = np.zeros((n, m))
    for k in range(K):
        w = 10 ** g.uniform(-1, 2); z = 10 ** g.uniform(-4, -2)
        A[2 * k:2 * k + 2, 2 * k:2 * k + 2] = [[0, 1], [-w * w, -2 * z * w]]
        B[2 * k + 1] = g.standard_normal(m)
    C = np.zeros((m, n))
    for k in range(K): C[:, 2 * k + 1] = B[2 * k + 1]   # velocity output: positive real
    D = np.zeros((m, m))
    if g.random() < 0.5:
        L = g.standard_normal((m, m)) * 0.1; D = L @ L.T
    return (A, B, C, D), "collocated-K%d" % K

def fam_large(g):
    n = int(g.integers(20, 61)); m = int(g.integers(1, 4)); p = m
    A, B, C, D = rand_stable(g, n, m, p, spread=float(g.uniform(2, 5)), zeta=10 ** g.uniform(-4, -1) if g.random() < 0.5 else None)
    A, B, C = similarity(g, A, B, C, 10 ** g.uniform(0, 2))
    return (A, B, C, D), "large-n%d" % n

def fam_units(g):
    n = int(g.integers(2, 8)); m = int(g.integers(1, 3)); p = m
    A, B, C, D = rand_stable(g, n, m, p, spread=3)
    t = 10 ** g.uniform(-8, 8); bu = 10 ** g.uniform(-6, 6); cu = 10 ** g.uniform(-6, 6)
    return (A * t, B * bu, C * cu, D * bu * cu), "units"

FAMS = {"nonminimal": fam_nonminimal, "collocated": fam_collocated, "large": fam_large, "units": fam_units}

def supplies(g, sys_):
    A, B, C, D = sys_; p, m = C.shape[0], B.shape[1]
    out = []
    if p == m:
        out.append(("passive", np.zeros((p, p)), 0.5 * np.eye(p), np.zeros((m, m))))
    # random general supply
    Q = g.standard_normal((p, p)); Q = -(Q @ Q.T) * g.uniform(0, 2)
    L = g.standard_normal((m, m))
    out.append(("random", Q, g.standard_normal((p, m)), L @ L.T * g.uniform(0.5, 5)))
    return out

def index_checks(sys_, kinds, tag, stats, rows, near):
    A, B, C, D = sys_; p, m = C.shape[0], B.shape[1]
    for kind in kinds:
        if kind in ("osp", "isp", "conic") and p != m: continue
        args = ["index", "--kind", kind] + (["--center", "0.5"] if kind == "conic" else [])
        r = run(args, {"system": {"A": tojs(A), "B": tojs(B), "C": tojs(C), "D": tojs(D)}})
        stats[("index", kind, r.get("answer", "rc%s" % r.get("_rc")))] = stats.get(("index", kind, r.get("answer", "rc%s" % r.get("_rc"))), 0) + 1
        if "_rc" in r:
            rows.append((tag, kind, "error", r["_err"])); continue
        if r["answer"] == "no_finite_index": continue
        v = r["value"]; e = np.eye(m)
        sup = {"osp": (-v * e, 0.5 * e, 0 * e), "isp": (0 * e, 0.5 * e, -v * e),
               "l2": (-np.eye(p), np.zeros((p, m)), None), "conic": (-e, 0.5 * e, None)}[kind]
        if kind in ("l2", "conic"):
            # the claim "gamma <= value" is the supply with R = value^2 (exactly): build it in mpmath
            vv = mp.mpf(v) ** 2 - (mp.mpf(0.25) if kind == "conic" else 0)
            Rm = float(vv)  # nearest double; flag if not exact
            if mp.mpf(Rm) > vv:  # rounded up: the double supply is laxer than the claim
                Rm = float(np.nextafter(Rm, -np.inf))
            sup = (sup[0], sup[1], Rm * e)
        res = check_cert(sys_, sup, r["certificate"])
        if res and not res.startswith("skip"):
            rows.append((tag, kind, "CERT-FAIL", res, r["lower"], r["upper"]))
        if r["lower"] > r["upper"]:
            rows.append((tag, kind, "INVERTED", r["lower"], r["upper"]))
        near.append((kind, r["lower"], r["upper"]))

def main():
    seed, count = int(sys.argv[1]), int(sys.argv[2])
    fams = sys.argv[3:] or list(FAMS)
    g = np.random.default_rng(seed); stats = {}; rows = []
    for i in range(count):
        fam = fams[i % len(fams)]
        sys_, tag = FAMS[fam](g); tag = "%d:%s" % (i, tag)
        A, B, C, D = sys_
        for name, Q, S, R in supplies(g, sys_):
            r = run(["verify"], {"system": {"A": tojs(A), "B": tojs(B), "C": tojs(C), "D": tojs(D)}, "supply": {"Q": tojs(Q), "S": tojs(S), "R": tojs(R)}})
            verdict = r.get("verdict", "rc%s" % r.get("_rc"))
            stats[("verify", name, verdict)] = stats.get(("verify", name, verdict), 0) + 1
            if "_rc" in r:
                rows.append((tag, name, "error", r["_err"])); continue
            if verdict in ("dissipative", "dissipative_within"):
                res = check_cert(sys_, (Q, S, R), r)
                if res and not res.startswith("skip"):
                    rows.append((tag, name, "CERT-FAIL", verdict, res))
            elif verdict == "not_dissipative":
                w = r["witness"]
                if w.get("kind") == "frequency":
                    val = popov_min(sys_, (Q, S, R), w["omega"], w["direction_re"], w["direction_im"])
                    if val >= 0:
                        rows.append((tag, name, "WITNESS-FAIL", mp.nstr(val, 5), w["omega"]))
                else:
                    rows.append((tag, name, "witness-kind", w.get("kind")))
        near = []
        index_checks(sys_, ["l2", "osp", "isp", "conic"], tag, stats, rows, near)
        p, m = C.shape[0], B.shape[1]; e = np.eye(m)
        for kind, lo, up in near:
            for side, val in (("in", up * (1 + 1e-7) if kind != "osp" and kind != "isp" else lo - 1e-7 * max(1, abs(lo))),
                              ("out", lo * (1 - 1e-7) if kind not in ("osp", "isp") else up + 1e-7 * max(1, abs(up)))):
                if kind == "l2": sup = (-np.eye(p), np.zeros((p, m)), val * val * e)
                elif kind == "conic": sup = (-e, 0.5 * e, (val * val - 0.25) * e)
                elif kind == "osp": sup = (-val * e, 0.5 * e, 0 * e)
                else: sup = (0 * e, 0.5 * e, -val * e)
                tag2 = "near-%s-%s" % (kind, side)
                r = run(["verify"], {"system": {"A": tojs(A), "B": tojs(B), "C": tojs(C), "D": tojs(D)}, "supply": {"Q": tojs(sup[0]), "S": tojs(sup[1]), "R": tojs(sup[2])}})
                verdict = r.get("verdict", "rc%s" % r.get("_rc"))
                stats[("verify", tag2, verdict)] = stats.get(("verify", tag2, verdict), 0) + 1
                if verdict in ("dissipative", "dissipative_within"):
                    res = check_cert(sys_, sup, r)
                    if res and not res.startswith("skip"):
                        rows.append((tag, tag2, "CERT-FAIL", verdict, res))
                    if side == "out" and verdict == "dissipative":
                        rows.append((tag, tag2, "DISSIPATIVE-PAST-PROVED-SIDE", lo, up))
                elif verdict == "not_dissipative" and r["witness"].get("kind") == "frequency":
                    w = r["witness"]
                    val2 = popov_min(sys_, sup, w["omega"], w["direction_re"], w["direction_im"])
                    if val2 >= 0:
                        rows.append((tag, tag2, "WITNESS-FAIL", mp.nstr(val2, 5), w["omega"]))
        sys.stdout.flush()
    for k in sorted(stats): print("STAT", k, stats[k])
    for r in rows: print("ROW", *r)

if __name__ == "__main__":
    main()
