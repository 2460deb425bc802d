//! What `check` reports about the arm's condition (4) and its certificate: the verdict, the
//! bounds, the SDPs' statuses, the region and, with `--certify-box`, the cover. Built by
//! [`super::arm`] from the computations of [`super::cert`], [`super::region`] and
//! [`super::cover`].

use super::cert::InnerLoopRefusal;
use super::cover::Cover;
use super::lmi::{GainCertificate, SdpStatus};
use super::region;
use crate::scenario::RegionSpec;

/// The three-way verdict on the arm's condition (4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Verdict {
    /// Holds, certified: the upper bound `U < 1` is proved on the region, the region is
    /// proved for the nominal trajectories by the inner loop's bound, and confirmed by
    /// simulation of every trajectory evaluated.
    Certified,
    /// Holds, estimated only: the lower bound `L < 1`, no certificate.
    EstimatedOnly,
    /// Fails: `L ≥ 1` (or an evaluation diverged).
    Fails,
}

/// One SDP behind the arm's certificate.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SdpRun {
    /// Not needed: `Q ≡ 0` (`A′ = 0`) needs no bound (used for `Q` only).
    NotNeeded,
    /// Not run (the inner loop was refused before the LMI).
    NotRun,
    /// Run: Clarabel's status.
    Ran(SdpStatus),
}

impl SdpRun {
    /// The certificate's SDP as it was run, or not.
    pub fn of(c: Option<&GainCertificate>) -> SdpRun {
        c.map_or(SdpRun::NotRun, |c| SdpRun::Ran(c.status))
    }
}

impl std::fmt::Display for SdpRun {
    /// `not needed (Q ≡ 0)`, `not run`, or the status's name.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SdpRun::NotNeeded => f.write_str("not needed (Q ≡ 0)"),
            SdpRun::NotRun => f.write_str("not run"),
            SdpRun::Ran(s) => write!(f, "{s}"),
        }
    }
}

/// Clarabel's part in the arm's certificate ([`ArmCertificate::solver_status`]); written (and
/// shown) as a sentence: `Q: Solved; inner loop: Solved`, or, with a cover,
/// `the cover: 24 SDPs (per cell, Q's bound and the inner loop's storage)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CertificateStatus {
    /// One certificate for the set of true arms: the bound on `Q`'s SDP and the inner loop's.
    Lmi {
        /// The bound on `Q`.
        q: SdpRun,
        /// The true inner loop's storage.
        inner: SdpRun,
    },
    /// The cover's cells, each with its own SDPs: how many were solved in all.
    Cover {
        /// SDPs solved over the cells.
        sdps: usize,
    },
}

impl std::fmt::Display for CertificateStatus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            CertificateStatus::Lmi { q, inner } => write!(f, "Q: {q}; inner loop: {inner}"),
            CertificateStatus::Cover { sdps } => write!(
                f,
                "the cover: {sdps} SDPs (per cell, Q's bound and the inner loop's storage)"
            ),
        }
    }
}

impl serde::Serialize for CertificateStatus {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

/// What `check` reports about the arm's condition (4) and its certificate.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ArmCertificate {
    /// The verdict.
    pub verdict: Verdict,
    /// The inner gains `(Kp′, Kd′, Ki′)` of the factorization analysed.
    pub factorization: [f64; 3],
    /// `A′ = 0`: `Q ≡ 0`, condition (4) is vacuous and the obligation lies wholly in the
    /// inner loop.
    pub q_identically_zero: bool,
    /// Lower bound `L`: the largest of the two searches below.
    pub lower_bound: Option<f64>,
    /// Largest ratio over random signal pairs.
    pub lower_bound_pairs: Option<f64>,
    /// The pair ratio along the top singular direction of `Q`'s finite-difference Jacobian
    /// at `C1(r1)` on a basis of sinusoids.
    pub lower_bound_jacobian: Option<f64>,
    /// Upper bound `U` on the Lipschitz norm of `Q` in `L2[0, T]` (certified).
    pub upper_bound: Option<f64>,
    /// Certified incremental L2 gain of the true inner loop from a torque added to the true
    /// arm's to `θ`, on the region ([`super::cert::inner_loop_descriptor`]): its incremental stability.
    pub inner_gain: Option<f64>,
    /// The scenario's own δ.
    pub delta: [f64; 3],
    /// The declared region.
    pub region: RegionSpec,
    /// The extent of every trajectory evaluated (reference, disturbance, test pairs, every
    /// uncertainty point).
    pub region_seen: region::Envelope,
    /// Whether every trajectory evaluated stayed inside the region.
    pub region_holds: bool,
    /// The region by the bound ([`super::region`]), when the inner loop was certified.
    pub region_proof: Option<region::RegionProof>,
    /// The region confirmed over a sweep of the declared δ box (its physical part).
    pub region_sweep: region::RegionSweep,
    /// Exponential weight `σ` (1/s) and horizon `T` (s): `U = e^{σT} γ_σ`.
    pub sigma: f64,
    /// The horizon `T` (s).
    pub horizon: f64,
    /// Verified LMI margin (relative) of the bound on `Q`, and of the inner loop's.
    pub lmi_margin: Option<f64>,
    /// The inner loop certificate's LMI margin.
    pub inner_lmi_margin: Option<f64>,
    /// Clarabel's status for the bound on `Q` and for the inner loop.
    pub solver_status: CertificateStatus,
    /// Why a certificate was refused before the LMI, if it was.
    pub refusal: Option<InnerLoopRefusal>,
    /// Corners of the uncertainty box left out as non-physical.
    pub excluded_corners: Vec<[f64; 3]>,
    /// The δ of the true arms the LMI was written for (the box's physical corners): the
    /// certificate holds for every true arm in their convex hull.
    pub certified_vertices: Vec<[f64; 3]>,
    /// With `certify_box`: the share of the box's physical part (on a 10³ midpoint grid)
    /// inside that hull.
    pub covered_fraction: Option<f64>,
    /// The points evaluated (the scenario's δ, the corners, random physical points) inside
    /// that hull: the certificate covers them.
    pub covered_points: Vec<[f64; 3]>,
    /// The points evaluated outside the hull: condition (4) estimated there, not certified.
    pub uncertified_points: Vec<[f64; 3]>,
    /// With `certify_box` on a box of three dimensions: the cover of its physical part, cell
    /// by cell ([`super::cover`]); then `certified_vertices` are the certified cells' vertices,
    /// `covered_fraction` their share, and the covered points those in a certified cell.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cover: Option<Cover>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_status_is_written_as_its_sentence() {
        let s = CertificateStatus::Lmi {
            q: SdpRun::Ran(SdpStatus::AlmostSolved),
            inner: SdpRun::Ran(SdpStatus::Solved),
        };
        assert_eq!(
            serde_json::to_value(s).unwrap(),
            "Q: AlmostSolved; inner loop: Solved"
        );
        let s = CertificateStatus::Lmi {
            q: SdpRun::NotNeeded,
            inner: SdpRun::NotRun,
        };
        assert_eq!(s.to_string(), "Q: not needed (Q ≡ 0); inner loop: not run");
        assert_eq!(
            CertificateStatus::Cover { sdps: 24 }.to_string(),
            "the cover: 24 SDPs (per cell, Q's bound and the inner loop's storage)"
        );
    }
}
