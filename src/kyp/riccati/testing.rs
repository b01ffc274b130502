//! Wrappers of the Riccati search for the integration tests (`tests/core/kyp_riccati.rs`); not
//! a stable API.

use super::{riccati_storages, RiccatiCandidate, RiccatiSearch};
use crate::kyp::KypError;
use crate::lti::StateSpace;
use crate::supply::SupplyRate;

/// The search of [`RiccatiSearch`]: the candidates at the first tightening and, in the order
/// computed, those of the others (nothing accepted, the frequencies `hints` used as by
/// `RiccatiSearch::rest_until`); `None` when the route does not apply.
#[doc(hidden)]
pub fn riccati_search_hidden(
    sys: &StateSpace,
    supply: &SupplyRate,
    hints: &[f64],
) -> Result<Option<(Vec<RiccatiCandidate>, Vec<RiccatiCandidate>)>, KypError> {
    let Some(search) = RiccatiSearch::start(sys, supply, hints, |_| false)? else {
        return Ok(None);
    };
    let rest = search.rest_until(hints, |_| false)?;
    Ok(Some((search.first().to_vec(), rest)))
}

/// [`riccati_storages`].
#[doc(hidden)]
pub fn riccati_storages_hidden(
    sys: &StateSpace,
    supply: &SupplyRate,
) -> Result<Vec<RiccatiCandidate>, KypError> {
    riccati_storages(sys, supply)
}
