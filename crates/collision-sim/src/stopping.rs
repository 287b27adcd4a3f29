//! The stopping rule: a small state machine fed one [`Sample`] every `check_every_tc` t_c.
//! Windows are in units of t_c, so the rule does not change when the time step does.
//! The criterion is documented in `docs/collisions.md`.
//!
//! * **Separated**: the pebbles have touched, and now there is no cross contact and they recede
//!   (the distance between their centroids grows) in every sample for `separation_window_tc`.
//! * **Settled**: there are cross contacts, the relative centre-of-mass speed stays below
//!   `settle_v_rel_frac * v0`, and the contact set is unchanged (or, when `contact_change_tol > 0`,
//!   the cross-contact count is unchanged and the total contact count moves by at most
//!   `contact_change_tol`) in every sample for `settle_window_tc`.
//! * **Step cap**: `max_steps` steps were taken.

use serde::{Deserialize, Serialize};

/// Parameters of the stopping rule.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StopRule {
    /// Time between two samples, in t_c (the connection time series has this resolution).
    pub check_every_tc: f64,
    /// How long the settled condition must hold, in t_c.
    pub settle_window_tc: f64,
    /// Relative centre-of-mass speed limit for "settled", as a fraction of v0.
    pub settle_v_rel_frac: f64,
    /// 0: the contact set must be identical across the window; n > 0: the cross-contact count must
    /// be unchanged and the total contact count may drift by at most n (a loosened rule).
    pub contact_change_tol: usize,
    /// How long the separated condition must hold, in t_c.
    pub separation_window_tc: f64,
    /// Hard step cap.
    pub max_steps: u64,
}

impl Default for StopRule {
    fn default() -> Self {
        Self {
            check_every_tc: 2.5,
            settle_window_tc: 250.0,
            settle_v_rel_frac: 0.05,
            contact_change_tol: 0,
            separation_window_tc: 100.0,
            max_steps: 2_000_000,
        }
    }
}

impl StopRule {
    /// A loosened rule for the speed-for-accuracy trade: windows divided by `factor`, the
    /// velocity limit multiplied by it, and a contact-count tolerance instead of set identity.
    pub fn loosened(&self, factor: f64) -> Self {
        let div = |w: f64| (w / factor).max(self.check_every_tc);
        Self {
            settle_window_tc: div(self.settle_window_tc),
            separation_window_tc: div(self.separation_window_tc),
            settle_v_rel_frac: self.settle_v_rel_frac * factor,
            contact_change_tol: self.contact_change_tol.max(2),
            ..self.clone()
        }
    }
}

/// What the run looks like at one check.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Sample {
    /// Steps taken so far.
    pub step: u64,
    /// Rate of change of the distance between the two pebble centroids (cm/s; > 0 receding).
    pub v_sep_cm_s: f64,
    /// Magnitude of the relative centre-of-mass velocity (cm/s).
    pub v_rel_cm_s: f64,
    /// Contacts with one monomer in each pebble.
    pub n_cross: usize,
    /// All contacts (monomer-monomer connections).
    pub n_contacts: usize,
    /// Order-independent hash of the contact set.
    pub contact_set_hash: u64,
}

/// Why a run stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StopReason {
    /// No cross contacts and receding for the separation window.
    Separated,
    /// Stuck, slow and with a constant contact set for the settle window.
    Settled,
    /// The hard step cap.
    StepCap,
}

/// The stopping-rule state machine (serialisable: a checkpoint holds it).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Stopper {
    rule: StopRule,
    v0_cm_s: f64,
    check_every_steps: u64,
    settle_window_steps: u64,
    separation_window_steps: u64,
    touched: bool,
    separated_since: Option<u64>,
    settled: Option<SettleRef>,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
struct SettleRef {
    since: u64,
    n_cross: usize,
    n_contacts: usize,
    hash: u64,
}

impl Stopper {
    /// A fresh machine for a collision at relative speed `v0_cm_s` with time step
    /// `dt_over_tc` t_c.
    pub fn new(rule: StopRule, v0_cm_s: f64, dt_over_tc: f64) -> Self {
        let steps = |t_tc: f64| ((t_tc / dt_over_tc).round() as u64).max(1);
        Self {
            check_every_steps: steps(rule.check_every_tc),
            settle_window_steps: steps(rule.settle_window_tc),
            separation_window_steps: steps(rule.separation_window_tc),
            rule,
            v0_cm_s,
            touched: false,
            separated_since: None,
            settled: None,
        }
    }

    /// The rule this machine applies.
    pub fn rule(&self) -> &StopRule {
        &self.rule
    }

    /// Steps between two samples.
    pub fn check_every_steps(&self) -> u64 {
        self.check_every_steps
    }

    /// Whether the pebbles have touched yet.
    pub fn touched(&self) -> bool {
        self.touched
    }

    /// Feeds one sample; `Some(reason)` means stop now.
    pub fn observe(&mut self, s: &Sample) -> Option<StopReason> {
        if s.n_cross > 0 {
            self.touched = true;
        }
        // Separated: after first touch, no cross contact and receding.
        if self.touched && s.n_cross == 0 && s.v_sep_cm_s > 0.0 {
            let since = *self.separated_since.get_or_insert(s.step);
            if s.step - since >= self.separation_window_steps {
                return Some(StopReason::Separated);
            }
        } else {
            self.separated_since = None;
        }
        // Settled: stuck, slow, contact set constant.
        let slow = s.n_cross > 0 && s.v_rel_cm_s < self.rule.settle_v_rel_frac * self.v0_cm_s;
        if slow {
            let same = self.settled.is_some_and(|r| {
                if self.rule.contact_change_tol == 0 {
                    r.hash == s.contact_set_hash && r.n_contacts == s.n_contacts
                } else {
                    r.n_cross == s.n_cross
                        && r.n_contacts.abs_diff(s.n_contacts) <= self.rule.contact_change_tol
                }
            });
            if !same {
                self.settled = Some(SettleRef {
                    since: s.step,
                    n_cross: s.n_cross,
                    n_contacts: s.n_contacts,
                    hash: s.contact_set_hash,
                });
            }
            let since = self.settled.map_or(s.step, |r| r.since);
            if s.step - since >= self.settle_window_steps {
                return Some(StopReason::Settled);
            }
        } else {
            self.settled = None;
        }
        (s.step >= self.rule.max_steps).then_some(StopReason::StepCap)
    }
}

/// Order-independent hash of a contact set: the wrapping sum of a mixed hash of each pair.
pub fn contact_set_hash(pairs: &[(u32, u32)]) -> u64 {
    pairs
        .iter()
        .map(|&(i, j)| {
            let (a, b) = if i < j { (i, j) } else { (j, i) };
            splitmix64(((a as u64) << 32) | b as u64)
        })
        .fold(0u64, u64::wrapping_add)
}

fn splitmix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rule() -> StopRule {
        StopRule {
            check_every_tc: 10.0,
            settle_window_tc: 100.0,
            settle_v_rel_frac: 0.1,
            contact_change_tol: 0,
            separation_window_tc: 50.0,
            max_steps: 10_000,
        }
    }

    fn sample(step: u64, vx: f64, n_cross: usize, n_contacts: usize, hash: u64) -> Sample {
        Sample {
            step,
            v_sep_cm_s: vx,
            v_rel_cm_s: vx.abs(),
            n_cross,
            n_contacts,
            contact_set_hash: hash,
        }
    }

    #[test]
    fn approach_never_counts_as_separated() {
        let mut s = Stopper::new(rule(), 100.0, 1.0);
        // Receding with no contacts before any touch (cannot happen physically, but is not a stop).
        for k in 0..100 {
            assert_eq!(s.observe(&sample(k * 10, 5.0, 0, 10, 1)), None);
        }
    }

    #[test]
    fn bounce_stops_after_the_separation_window() {
        let mut s = Stopper::new(rule(), 100.0, 1.0);
        assert_eq!(s.observe(&sample(0, -100.0, 0, 10, 1)), None);
        assert_eq!(s.observe(&sample(10, -10.0, 3, 13, 2)), None);
        let mut stop = None;
        for k in 2..20 {
            stop = s.observe(&sample(k * 10, 30.0, 0, 10, 1));
            if stop.is_some() {
                assert_eq!(k * 10, 20 + 50);
                break;
            }
        }
        assert_eq!(stop, Some(StopReason::Separated));
    }

    #[test]
    fn settle_needs_a_constant_contact_set() {
        let mut s = Stopper::new(rule(), 100.0, 1.0);
        assert_eq!(s.observe(&sample(0, -100.0, 0, 10, 1)), None);
        // Slow but the set keeps changing: no stop.
        for k in 1..30 {
            assert_eq!(s.observe(&sample(k * 10, 1.0, 4, 14, k)), None);
        }
        // Constant set from step 300: stops at 400.
        let mut at = None;
        for k in 30..60 {
            if s.observe(&sample(k * 10, -1.0, 4, 14, 999)).is_some() {
                at = Some(k * 10);
                break;
            }
        }
        assert_eq!(at, Some(400));
        // A fast excursion resets the window.
        let mut s = Stopper::new(rule(), 100.0, 1.0);
        for k in 0..8 {
            assert_eq!(s.observe(&sample(k * 10, 1.0, 4, 14, 7)), None);
        }
        assert_eq!(s.observe(&sample(80, 50.0, 4, 14, 7)), None);
        assert_eq!(s.observe(&sample(90, 1.0, 4, 14, 7)), None);
        assert_eq!(s.observe(&sample(180, 1.0, 4, 14, 7)), None);
        assert_eq!(
            s.observe(&sample(190, 1.0, 4, 14, 7)),
            Some(StopReason::Settled)
        );
    }

    #[test]
    fn loosened_rule_tolerates_contact_drift_and_cap_applies() {
        let r = StopRule {
            max_steps: 200,
            ..rule()
        }
        .loosened(2.0);
        assert_eq!(r.settle_window_tc, 50.0);
        let mut s = Stopper::new(r, 100.0, 1.0);
        assert_eq!(s.observe(&sample(0, 1.0, 4, 14, 1)), None);
        assert_eq!(s.observe(&sample(30, 1.0, 4, 16, 2)), None);
        assert_eq!(
            s.observe(&sample(50, 1.0, 4, 12, 3)),
            Some(StopReason::Settled)
        );
        let mut s = Stopper::new(
            StopRule {
                max_steps: 200,
                ..rule()
            },
            100.0,
            1.0,
        );
        assert_eq!(
            s.observe(&sample(200, -100.0, 0, 1, 1)),
            Some(StopReason::StepCap)
        );
    }

    #[test]
    fn hash_is_order_independent() {
        let a = [(1, 2), (3, 4), (0, 9)];
        let b = [(9, 0), (1, 2), (4, 3)];
        assert_eq!(contact_set_hash(&a), contact_set_hash(&b));
        assert_ne!(contact_set_hash(&a), contact_set_hash(&a[..2]));
    }
}
