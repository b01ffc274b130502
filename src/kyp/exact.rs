//! Exact sums of products of floating-point numbers (error-free transformations).
//!
//! **Statement.** For floats $a, b$ without overflow or underflow, $a + b = s + e$ exactly with
//! $s = \mathrm{fl}(a + b)$ and $e$ from Knuth's TwoSum, and $ab = p + e$ exactly with
//! $p = \mathrm{fl}(ab)$, $e = \mathrm{fma}(a, b, -p)$. Adding floats one at a time into a list
//! of such error terms (Shewchuk's Grow-Expansion, "Adaptive precision floating-point arithmetic
//! and fast robust geometric predicates", 1997) keeps the exact value of the sum as the exact sum
//! of the list. So whether a polynomial expression in the data is exactly zero can be decided.
//!
//! Used to evaluate the KYP matrix exactly for small systems ([`kyp_exact`]: exact zeros stay
//! zero, so boundary cases with exactly representable storages can be proved), and to decide
//! whether $B^\top C^\top S$ is exactly symmetric, which the singular KYP case
//! ($D = 0$, $R = 0$) needs: $M(P) \preceq 0$ forces $PB = \hat S = C^\top S$, hence
//! $B^\top C^\top S = B^\top P B$ symmetric.

use nalgebra::DMatrix;

/// Magnitudes inside which products of three entries neither overflow nor underflow, so the
/// transformations are exact.
const SAFE_MIN: f64 = 1e-90;
const SAFE_MAX: f64 = 1e90;

/// Largest number of accumulated terms per entry before the test is declined (cost guard).
const MAX_TERMS: usize = 100_000;

#[inline(always)]
fn two_sum(a: f64, b: f64) -> (f64, f64) {
    let s = a + b;
    let bb = s - a;
    let e = (a - (s - bb)) + (b - bb);
    (s, e)
}

/// $ab = p + e$ exactly, $e$ by one fused multiply-add (correctly rounded, so the same bits
/// whether the CPU's instruction or the library's software `fma` computes it).
#[inline(always)]
fn two_prod(a: f64, b: f64) -> (f64, f64) {
    let p = a * b;
    (p, a.mul_add(b, -p))
}

/// An exact sum of floats, stored as the floats themselves (zero terms dropped).
#[derive(Debug, Clone, Default)]
struct Expansion(Vec<f64>);

impl Expansion {
    #[inline(always)]
    fn add(&mut self, b: f64) {
        let mut q = b;
        let mut out = Vec::with_capacity(self.0.len() + 1);
        for &e in &self.0 {
            let (s, err) = two_sum(q, e);
            if err != 0.0 {
                out.push(err);
            }
            q = s;
        }
        if q != 0.0 {
            out.push(q);
        }
        self.0 = out;
    }
    #[inline(always)]
    fn add_product(&mut self, a: f64, b: f64) {
        let (p, e) = two_prod(a, b);
        self.add(p);
        self.add(e);
    }
    /// $\text{self} \mathrel{+}= s \cdot x$ for an expansion $x$.
    fn add_scaled(&mut self, x: &Expansion, s: f64) {
        for &t in &x.0 {
            self.add_product(t, s);
        }
    }
    fn is_zero(&self) -> bool {
        self.0.iter().all(|v| *v == 0.0)
    }
    /// The sign of the exact sum: Grow-Expansion keeps the components non-overlapping and in
    /// increasing magnitude (Shewchuk, Theorem 10), so the last non-zero one outweighs the
    /// sum of the others.
    fn sign(&self) -> std::cmp::Ordering {
        let last = self
            .0
            .iter()
            .rev()
            .find(|v| **v != 0.0)
            .copied()
            .unwrap_or(0.0);
        last.partial_cmp(&0.0).unwrap_or(std::cmp::Ordering::Equal)
    }
}

fn safe(m: &DMatrix<f64>) -> bool {
    m.iter()
        .all(|v| *v == 0.0 || (v.abs() >= SAFE_MIN && v.abs() <= SAFE_MAX))
}

/// $W = CB$ exactly for the tests of $B^\top C^\top S = W^\top S$ (`None`: an entry outside the
/// safe range, shapes that do not fit, or a computation too large).
fn cb_for_btcts(b: &DMatrix<f64>, c: &DMatrix<f64>, s: &DMatrix<f64>) -> Option<Vec<Expansion>> {
    let (n, m, p) = (b.nrows(), b.ncols(), c.nrows());
    if !safe(b) || !safe(c) || !safe(s) || s.nrows() != p || s.ncols() != m || c.ncols() != n {
        return None;
    }
    if 4 * n * p > MAX_TERMS {
        return None;
    }
    Some(exact_product(c, b))
}

/// Whether $B^\top C^\top S$ is exactly symmetric for the floats as given (`None`: undecided,
/// because an entry is outside the safe range or the computation would be too large).
pub(crate) fn btcts_is_symmetric(
    b: &DMatrix<f64>,
    c: &DMatrix<f64>,
    s: &DMatrix<f64>,
) -> Option<bool> {
    let (m, p) = (b.ncols(), c.nrows());
    let w = cb_for_btcts(b, c, s)?;
    // X = WᵀS: X_ij = Σ_k W_ki S_kj; test X_ij − X_ji = 0 exactly.
    for i in 0..m {
        for j in i + 1..m {
            let mut diff = Expansion::default();
            for k in 0..p {
                diff.add_scaled(&w[k * m + i], s[(k, j)]);
                diff.add_scaled(&w[k * m + j], -s[(k, i)]);
            }
            if !diff.is_zero() {
                return Some(false);
            }
        }
    }
    Some(true)
}

/// $CB$ exactly, entry $(k, l)$ at index $k m + l$ (the caller checks the safe range).
fn exact_product(c: &DMatrix<f64>, b: &DMatrix<f64>) -> Vec<Expansion> {
    let (n, m, p) = (b.nrows(), b.ncols(), c.nrows());
    let mut w = vec![Expansion::default(); p * m];
    for k in 0..p {
        for l in 0..m {
            let e = &mut w[k * m + l];
            for i in 0..n {
                e.add_product(c[(k, i)], b[(i, l)]);
            }
        }
    }
    w
}

/// For each column $l$ of $CB$, whether it is exactly zero for the floats as given (`None`:
/// undecided, because an entry is outside the safe range, the shapes do not fit, or the
/// computation would be too large).
pub(crate) fn product_zero_columns(c: &DMatrix<f64>, b: &DMatrix<f64>) -> Option<Vec<bool>> {
    let (n, m, p) = (b.nrows(), b.ncols(), c.nrows());
    if !safe(b) || !safe(c) || c.ncols() != n || 2 * n > MAX_TERMS {
        return None;
    }
    let w = exact_product(c, b);
    Some(
        (0..m)
            .map(|l| (0..p).all(|k| w[k * m + l].is_zero()))
            .collect(),
    )
}

/// For each input $l$, the exact sign of $(B^\top C^\top S)_{ll} = (CBe_l)^\top Se_l$ (`None`:
/// undecided, as for [`product_zero_columns`]).
pub(crate) fn btcts_diagonal_signs(
    b: &DMatrix<f64>,
    c: &DMatrix<f64>,
    s: &DMatrix<f64>,
) -> Option<Vec<std::cmp::Ordering>> {
    let (m, p) = (b.ncols(), c.nrows());
    let w = cb_for_btcts(b, c, s)?;
    let signs = (0..m).map(|l| {
        let mut d = Expansion::default();
        for k in 0..p {
            d.add_scaled(&w[k * m + l], s[(k, l)]);
        }
        d.sign()
    });
    Some(signs.collect())
}

/// Whether $C^\top S - PB$ is exactly zero for the floats as given (`None`: undecided).
pub(crate) fn cts_minus_pb_is_zero(
    c: &DMatrix<f64>,
    s: &DMatrix<f64>,
    p: &DMatrix<f64>,
    b: &DMatrix<f64>,
) -> Option<bool> {
    let (n, m, q) = (b.nrows(), b.ncols(), c.nrows());
    if !safe(b) || !safe(c) || !safe(s) || !safe(p) || 2 * (n + q) > MAX_TERMS {
        return None;
    }
    for i in 0..n {
        for j in 0..m {
            let mut e = Expansion::default();
            for k in 0..q {
                e.add_product(c[(k, i)], s[(k, j)]);
            }
            for k in 0..n {
                e.add_product(-p[(i, k)], b[(k, j)]);
            }
            if !e.is_zero() {
                return Some(false);
            }
        }
    }
    Some(true)
}

impl Expansion {
    /// $\text{self} \mathrel{+}= abc$ exactly ($ab = p + e$, then $pc$ and $ec$ split again).
    #[inline(always)]
    fn add_triple(&mut self, a: f64, b: f64, c: f64) {
        let (p, e) = two_prod(a, b);
        self.add_product(p, c);
        self.add_product(e, c);
    }
    /// A float near the exact value, and a bound on the distance to it (recursive summation).
    fn rounded(&self) -> (f64, f64) {
        let k = self.0.len();
        let value: f64 = self.0.iter().sum();
        let mass: f64 = self.0.iter().map(|v| v.abs()).sum();
        let ku = k as f64 * f64::EPSILON / 2.0;
        (
            value,
            mass * ku / (1.0 - ku) * (1.0 + f64::EPSILON) + f64::MIN_POSITIVE,
        )
    }
}

/// A sum of products of floats accumulated term by term: exactly ([`Expansion`]) or with twice
/// the working precision and a rigorous bound ([`Dot2`]).
trait Accumulator: Default {
    fn add(&mut self, b: f64);
    fn add_product(&mut self, a: f64, b: f64);
    fn add_triple(&mut self, a: f64, b: f64, c: f64);
    /// A float near the sum and a bound on the distance to it; `(0, 0)` for an exact zero.
    fn result(&self) -> (f64, f64);
}

impl Accumulator for Expansion {
    #[inline(always)]
    fn add(&mut self, b: f64) {
        Expansion::add(self, b)
    }
    #[inline(always)]
    fn add_product(&mut self, a: f64, b: f64) {
        Expansion::add_product(self, a, b)
    }
    #[inline(always)]
    fn add_triple(&mut self, a: f64, b: f64, c: f64) {
        Expansion::add_triple(self, a, b, c)
    }
    fn result(&self) -> (f64, f64) {
        if self.is_zero() {
            (0.0, 0.0)
        } else {
            self.rounded()
        }
    }
}

/// Ogita, Rump and Oishi's compensated dot product (`Dot2`, "Accurate sum and dot product",
/// SIAM J. Sci. Comput. 26(6), 2005, Algorithm 5.3 and Proposition 5.5): for $K$ products
/// without underflow, $|\mathrm{res} - x^\top y| \le u|x^\top y| + \gamma_K^2|x|^\top|y|$ —
/// the cancellation in $PA + A^\top P$ costs $\gamma_K^2$ instead of $\gamma_K$. $O(1)$ per
/// product and no allocation, so usable at any size (unlike [`Expansion`]).
#[derive(Debug, Clone, Copy, Default)]
struct Dot2 {
    p: f64,
    s: f64,
    abs_sum: f64,
    terms: usize,
}

impl Accumulator for Dot2 {
    #[inline(always)]
    fn add(&mut self, b: f64) {
        self.add_product(b, 1.0);
    }
    #[inline(always)]
    fn add_product(&mut self, a: f64, b: f64) {
        let (h, r) = two_prod(a, b);
        let (p, q) = two_sum(self.p, h);
        self.p = p;
        self.s += q + r;
        self.abs_sum += h.abs();
        self.terms += 1;
    }
    #[inline(always)]
    fn add_triple(&mut self, a: f64, b: f64, c: f64) {
        // ab = p + e exactly; (p + e)c as two exact products.
        let (p, e) = two_prod(a, b);
        self.add_product(p, c);
        self.add_product(e, c);
    }
    fn result(&self) -> (f64, f64) {
        if self.abs_sum == 0.0 {
            // Every product is exactly zero (no underflow in the safe range).
            return (0.0, 0.0);
        }
        let u = f64::EPSILON / 2.0;
        let gamma = |k: f64| k * u / (1.0 - k * u);
        let k = self.terms as f64;
        let res = self.p + self.s;
        // Σ|x_i y_i| ≤ fl(Σ|fl(x_i y_i)|)·(1 + γ_{K+1}) (the products' own rounding included).
        let mass = self.abs_sum * (1.0 + gamma(k + 2.0));
        // |x^T y| ≤ |res| + err, solved for err; the evaluation of the bound itself is covered
        // by the factor 1 + 8u.
        let err = (u * res.abs() + gamma(k).powi(2) * mass) / (1.0 - u);
        (res, err * (1.0 + 8.0 * u) + f64::MIN_POSITIVE)
    }
}

/// Largest state + input dimension for which the KYP matrix is evaluated exactly.
pub(crate) const EXACT_KYP_MAX_DIM: usize = 40;

/// The KYP matrix $M(P)$ evaluated exactly from the floats as given (error-free
/// transformations), returned as the nearest floats and an entrywise bound on the distance to
/// the exact value (0 where the exact entry is a float, e.g. an exact zero). `None` when the
/// data are outside the safe range or too large.
pub(crate) fn kyp_exact(
    sys: &crate::lti::StateSpace,
    supply: &crate::supply::SupplyRate,
    p: &DMatrix<f64>,
) -> Option<(DMatrix<f64>, DMatrix<f64>)> {
    let (n, m, ny) = (sys.n_x(), sys.n_u(), sys.n_y());
    if n + m > EXACT_KYP_MAX_DIM || ny > EXACT_KYP_MAX_DIM || !all_safe(sys, supply, p) {
        return None;
    }
    Some(accumulated::<Expansion>(sys, supply, p))
}

/// The KYP matrix $M(P)$ by compensated dot products ([`Dot2`]), at any size: the nearest
/// floats to the computed values and an entrywise rigorous bound on the distance to the exact
/// $M(P)$ of the floats as given, about $u|M(P)|$ instead of $\gamma_K|P||A|$. `None` when
/// the data are outside the safe range.
pub(crate) fn kyp_compensated(
    sys: &crate::lti::StateSpace,
    supply: &crate::supply::SupplyRate,
    p: &DMatrix<f64>,
) -> Option<(DMatrix<f64>, DMatrix<f64>)> {
    all_safe(sys, supply, p).then(|| accumulated::<Dot2>(sys, supply, p))
}

/// [`kyp_accumulated`], with the CPU's fused multiply-add where it has one: the x86-64
/// baseline has none, and the software `fma` behind `f64::mul_add` makes each exact product
/// a library call (the compensated $M(P)$ at $n = 100$ took 7 ms, most of a certificate's
/// check). Both compute $ab - \mathrm{fl}(ab)$ correctly rounded: the same bits.
fn accumulated<Acc: Accumulator>(
    sys: &crate::lti::StateSpace,
    supply: &crate::supply::SupplyRate,
    p: &DMatrix<f64>,
) -> (DMatrix<f64>, DMatrix<f64>) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("fma") {
        // SAFETY: the CPU has the FMA instructions (checked just above).
        return unsafe { accumulated_fma::<Acc>(sys, supply, p) };
    }
    kyp_accumulated::<Acc>(sys, supply, p)
}

/// [`kyp_accumulated`] compiled with the FMA instructions (inlined, with the products).
///
/// # Safety
///
/// Only on a CPU with FMA.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "fma")]
unsafe fn accumulated_fma<Acc: Accumulator>(
    sys: &crate::lti::StateSpace,
    supply: &crate::supply::SupplyRate,
    p: &DMatrix<f64>,
) -> (DMatrix<f64>, DMatrix<f64>) {
    kyp_accumulated::<Acc>(sys, supply, p)
}

fn all_safe(
    sys: &crate::lti::StateSpace,
    supply: &crate::supply::SupplyRate,
    p: &DMatrix<f64>,
) -> bool {
    let (a, b, c, d) = (sys.a(), sys.b(), sys.c(), sys.d());
    let (q, s, r) = (supply.q(), supply.s(), supply.r());
    [a, b, c, d, q, s, r, p].iter().all(|x| safe(x))
}

/// One entry $(i, j)$, $i \le j$, of $M(P)$ with the accumulator `Acc`: the state block
/// $\sum_k p_{ik}a_{kj} + a_{ki}p_{kj} - \sum_{k,l} c_{ki}q_{kl}c_{lj}$, the coupling block
/// $(PB - \hat S)_{i,j-n}$, or the input block $-\hat R_{i-n,j-n}$.
#[inline(always)]
fn kyp_entry<Acc: Accumulator>(
    sys: &crate::lti::StateSpace,
    supply: &crate::supply::SupplyRate,
    p: &DMatrix<f64>,
    i: usize,
    j: usize,
) -> Acc {
    let (a, b, c, d) = (sys.a(), sys.b(), sys.c(), sys.d());
    let (q, s, r) = (supply.q(), supply.s(), supply.r());
    let (n, ny) = (sys.n_x(), sys.n_y());
    let mut e = Acc::default();
    match (i < n, j < n) {
        (true, true) => {
            for k in 0..n {
                e.add_product(p[(i, k)], a[(k, j)]);
                e.add_product(a[(k, i)], p[(k, j)]);
            }
            for k in 0..ny {
                for l in 0..ny {
                    e.add_triple(-c[(k, i)], q[(k, l)], c[(l, j)]);
                }
            }
        }
        (true, false) => {
            let jj = j - n;
            for k in 0..n {
                e.add_product(p[(i, k)], b[(k, jj)]);
            }
            for k in 0..ny {
                e.add_product(-c[(k, i)], s[(k, jj)]);
                for l in 0..ny {
                    e.add_triple(-c[(k, i)], q[(k, l)], d[(l, jj)]);
                }
            }
        }
        (false, true) => unreachable!("only the upper triangle is evaluated"),
        (false, false) => {
            let (ii, jj) = (i - n, j - n);
            e.add(-r[(ii, jj)]);
            for k in 0..ny {
                e.add_product(-d[(k, ii)], s[(k, jj)]);
                e.add_product(-s[(k, ii)], d[(k, jj)]);
                for l in 0..ny {
                    e.add_triple(-d[(k, ii)], q[(k, l)], d[(l, jj)]);
                }
            }
        }
    }
    e
}

/// The state entries $(i, j), \dots, (i, j + 3)$ of $M(P)$ at once: four independent
/// accumulations in one loop over $k$ (each one the same operations in the same order as
/// [`kyp_entry`], so the same result to the bit), instead of one long dependent chain.
#[inline(always)]
fn kyp_state_lanes<Acc: Accumulator>(
    sys: &crate::lti::StateSpace,
    supply: &crate::supply::SupplyRate,
    p: &DMatrix<f64>,
    i: usize,
    j: usize,
) -> [Acc; LANES] {
    let (a, c, q) = (sys.a(), sys.c(), supply.q());
    let (n, ny) = (sys.n_x(), sys.n_y());
    let mut es: [Acc; LANES] = std::array::from_fn(|_| Acc::default());
    for k in 0..n {
        let (pik, aki) = (p[(i, k)], a[(k, i)]);
        for (t, e) in es.iter_mut().enumerate() {
            e.add_product(pik, a[(k, j + t)]);
            e.add_product(aki, p[(k, j + t)]);
        }
    }
    for (t, e) in es.iter_mut().enumerate() {
        for k in 0..ny {
            for l in 0..ny {
                e.add_triple(-c[(k, i)], q[(k, l)], c[(l, j + t)]);
            }
        }
    }
    es
}

/// $M(P)$ entry by entry with the accumulator `Acc` (upper triangle, mirrored; the state
/// entries of a row four at a time).
#[inline(always)]
fn kyp_accumulated<Acc: Accumulator>(
    sys: &crate::lti::StateSpace,
    supply: &crate::supply::SupplyRate,
    p: &DMatrix<f64>,
) -> (DMatrix<f64>, DMatrix<f64>) {
    let n = sys.n_x();
    let dim = n + sys.n_u();
    let mut value = DMatrix::zeros(dim, dim);
    let mut error = DMatrix::zeros(dim, dim);
    let mut put = |i: usize, j: usize, e: &Acc| {
        let (v, err) = e.result();
        value[(i, j)] = v;
        value[(j, i)] = v;
        error[(i, j)] = err;
        error[(j, i)] = err;
    };
    for i in 0..dim {
        let mut j = i;
        while i < n && j + LANES <= n {
            let es = kyp_state_lanes::<Acc>(sys, supply, p, i, j);
            for (t, e) in es.iter().enumerate() {
                put(i, j + t, e);
            }
            j += LANES;
        }
        for j in j..dim {
            put(i, j, &kyp_entry::<Acc>(sys, supply, p, i, j));
        }
    }
    (value, error)
}

/// State entries of a row accumulated together by [`kyp_accumulated`].
const LANES: usize = 4;

#[cfg(test)]
#[path = "exact_tests.rs"]
mod exact_tests;

#[cfg(test)]
#[path = "exact_compensated_tests.rs"]
mod exact_compensated_tests;
