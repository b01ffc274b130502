//! Documented resource limits of the command line (README, "Limits and exit codes").
//!
//! Inputs beyond a limit are refused up front with exit status 2 and a message naming the
//! field (or the file) and the limit, rather than overflowing, exhausting memory or running for
//! longer than anyone would wait.

/// Largest input file accepted, in bytes (64 MiB).
pub const MAX_INPUT_BYTES: u64 = 64 * 1024 * 1024;

/// Largest magnitude of a matrix entry or a scalar (`center`): products and squares of such
/// numbers over the dimensions below stay far from the overflow threshold `1.8e308`.
pub const MAX_ENTRY: f64 = 1e100;

/// Largest magnitude of a time instant (`times`, `breaks`): powers of $t - t_k$ up to the
/// largest polynomial degree and exponentials $e^{A h}$ stay finite.
pub const MAX_TIME: f64 = 1e6;

/// Largest state dimension $n_x$. The KYP decisions are $O(n^3)$ (Riccati storages, the exact
/// frequency search); the SDP fallbacks run only up to [`crate::kyp::KypSettings::sdp_max_states`]
/// (40) states. `verify` at $n = 200$ on the lightly damped benchmark system: 220 ms (criterion
/// median, `cargo bench --bench kyp_scale -- 'verify growth'`, README *KYP at scale*).
pub const MAX_STATES: usize = 200;

/// Largest number of inputs or outputs of a system or supply.
pub const MAX_IO: usize = 48;

/// Largest number of subsystems of a scheduled design.
pub const MAX_SUBSYSTEMS: usize = 64;

/// Largest number of intervals $K$ of a schedule (`times` or `breaks`).
pub const MAX_INTERVALS: usize = 200_000;

/// Largest number of intervals for `certify --check` (the exact checker's work grows like
/// $K^3$: about 1.5 s at $K = 200$ for three 6-state subsystems).
pub const MAX_CHECK_INTERVALS: usize = 400;

/// Largest work estimate $\sum_{k \le K}(n_x + k\,n_u)^3$ of `certify --check` (one symmetric
/// eigen-decomposition of $J_k$ per interval): $10^{10}$ is about 10–15 s on the shared 2-core
/// machine (K = 400 with two 1-state subsystems: $6.4\cdot10^9$, 8 s).
pub const MAX_CHECK_WORK: f64 = 1e10;

/// Largest number of coefficients (degree + 1) of one polynomial piece.
pub const MAX_POLY_COEFFS: usize = 16;

/// Largest `--cases` of `paper-checks`.
pub const MAX_PAPER_CASES: usize = 10_000;

/// Largest `--cases` of `campaign` (the README's 10 000 cases take about 90 s on two cores).
pub const MAX_CAMPAIGN_CASES: usize = crate::campaign::MAX_CASES;
