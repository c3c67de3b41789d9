//! What flies a mission: the hypothesis tree under one of its scorers, or an
//! estimator a user would pick instead.
//!
//! The thesis compares scorers inside one tree. A SLAM engineer compares
//! strategies: keep every gated association and let the scores decide later
//! (the tree), or commit to one association per scan and run one EKF
//! (`naps-baselines`: nearest neighbour, JCBB), or sample robot paths and let
//! particles die (`naps-particle`). [`Estimator`] names each; the mission
//! loop ([`crate::mission::Flight`]) drives all of them through the same
//! simulator, on the same worlds and noise streams, so their outcomes are
//! paired exactly as two scorers' are.
//!
//! | name | estimator | uses negative information |
//! |---|---|---|
//! | `pos` | tree, positive-only score | no |
//! | `naps` | tree, positive and negative score | yes, cumulative |
//! | `ums` | tree, Unseen Match Scale | yes, this step's only |
//! | `nn` | one EKF, greedy nearest neighbour | no |
//! | `jcbb` | one EKF, joint compatibility branch and bound | no |
//! | `pf` | particle filter (`estimator.particles`), per-particle ML association | only "inherently": particles die by their matches |
//! | `pf_naps` | the same, each particle's weight × `Π(1 − v̂·P_f)` | yes, explicit |
//!
//! The names are the CSV's `scorer` column, so the three tree scorers keep
//! their bytes.

use naps_hypotheses::Scorer;
use serde::Serialize;
use std::fmt;
use std::str::FromStr;

/// An estimator that can fly a mission.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Estimator {
    /// The tree, positive-only scoring.
    Pos,
    /// The tree, negative and positive scoring.
    Naps,
    /// The tree, Folkesson's Unseen Match Scale.
    Ums,
    /// One EKF, greedy nearest-neighbour association.
    Nn,
    /// One EKF, joint compatibility branch and bound (Neira & Tardós 2001).
    Jcbb,
    /// A Rao-Blackwellised particle filter (FastSLAM 1.0 against the map).
    Pf,
    /// The same filter with the explicit NI factor `Π(1 − v̂·P_f)` in each
    /// particle's weight.
    PfNaps,
}

impl Estimator {
    /// Every estimator, in a fixed order.
    pub const ALL: [Estimator; 7] = [
        Estimator::Pos,
        Estimator::Naps,
        Estimator::Ums,
        Estimator::Nn,
        Estimator::Jcbb,
        Estimator::Pf,
        Estimator::PfNaps,
    ];

    /// The lower-case name (the CSV's `scorer` column).
    pub fn name(&self) -> &'static str {
        match self {
            Estimator::Pos => "pos",
            Estimator::Naps => "naps",
            Estimator::Ums => "ums",
            Estimator::Nn => "nn",
            Estimator::Jcbb => "jcbb",
            Estimator::Pf => "pf",
            Estimator::PfNaps => "pf_naps",
        }
    }

    /// The tree's scorer, for the three tree estimators.
    #[inline]
    pub fn scorer(&self) -> Option<Scorer> {
        match self {
            Estimator::Pos => Some(Scorer::Pos),
            Estimator::Naps => Some(Scorer::Naps),
            Estimator::Ums => Some(Scorer::Ums),
            Estimator::Nn | Estimator::Jcbb | Estimator::Pf | Estimator::PfNaps => None,
        }
    }

    /// Whether the estimator reads the negative-information settings.
    #[inline]
    pub fn uses_negative_information(&self) -> bool {
        *self == Estimator::PfNaps || self.scorer().is_some_and(|s| s.uses_negative_information())
    }
}

impl From<Scorer> for Estimator {
    fn from(s: Scorer) -> Self {
        match s {
            Scorer::Pos => Estimator::Pos,
            Scorer::Naps => Estimator::Naps,
            Scorer::Ums => Estimator::Ums,
        }
    }
}

impl PartialEq<Scorer> for Estimator {
    fn eq(&self, other: &Scorer) -> bool {
        self.scorer() == Some(*other)
    }
}

impl fmt::Display for Estimator {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Estimator {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let name = s.trim().to_ascii_lowercase();
        Estimator::ALL.into_iter().find(|e| e.name() == name).ok_or_else(|| {
            let names: Vec<&str> = Estimator::ALL.iter().map(Estimator::name).collect();
            format!("unknown estimator '{name}': expected one of {}", names.join(", "))
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_tree_scorers_keep_theirs() {
        for e in Estimator::ALL {
            assert_eq!(e.name().parse::<Estimator>(), Ok(e));
        }
        for s in Scorer::ALL {
            assert_eq!(Estimator::from(s).name(), s.name());
            assert_eq!(Estimator::from(s), s);
            assert_eq!(Estimator::from(s).scorer(), Some(s));
        }
        assert_eq!(" JCBB ".parse::<Estimator>(), Ok(Estimator::Jcbb));
        let err = "pf2".parse::<Estimator>().unwrap_err();
        assert!(err.contains("'pf2'") && err.contains("jcbb"), "{err}");
        assert!(!Estimator::Nn.uses_negative_information() && Estimator::Ums.uses_negative_information());
        assert!(Estimator::PfNaps.uses_negative_information() && !Estimator::Pf.uses_negative_information());
        assert_eq!("pf_naps".parse::<Estimator>(), Ok(Estimator::PfNaps));
    }
}
