//! The judge of association histories: whether an estimator's history of
//! what each detection was associated with is the truth's (exactly, or
//! consistently). One judge for every estimator — the tree's hypotheses, a
//! single filter's history and each particle's (`particles.rs`).

use naps_hypotheses::{Association, FeatureOrigin, Hypothesis};

/// How strictly an association history is judged against the truth.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Judgement {
    /// Every detection of true feature k matched to a-priori feature k, every
    /// clutter detection a new feature: the one true history.
    Exact,
    /// No detection matched to a feature it did not come from: new features
    /// are allowed anywhere (a gate may reject a true pairing), and a match
    /// to a created feature is right when that feature was created from a
    /// detection of the same source.
    Consistent,
}

/// The true sources of every detection, `(step, sources)` for the steps with
/// detections, in step order.
pub(super) type Truth = [(u32, Vec<Option<usize>>)];

/// Judges an association history — `history` newest step first, `origin` the
/// origin of a feature index — against the truth.
pub(super) fn judge<'h>(
    mut history: impl Iterator<Item = (u32, &'h [Association])>,
    origin: impl Fn(usize) -> Option<FeatureOrigin>,
    truth: &Truth,
    how: Judgement,
) -> bool {
    let source_of = |step: u32, j: usize| -> Option<Option<usize>> {
        let i = truth.binary_search_by_key(&step, |(s, _)| *s).ok()?;
        truth[i].1.get(j).copied()
    };
    for (step, sources) in truth.iter().rev() {
        let Some((rec_step, associations)) = history.next() else { return false };
        if rec_step != *step || associations.len() != sources.len() {
            return false;
        }
        for (a, s) in associations.iter().zip(sources) {
            let ok = match (a, how) {
                (Association::New(_) | Association::Clutter, Judgement::Consistent) => true,
                (Association::New(_) | Association::Clutter, Judgement::Exact) => s.is_none(),
                (Association::Matched(f), _) => match origin(*f) {
                    Some(FeatureOrigin::Prior(k)) => *s == Some(k),
                    Some(FeatureOrigin::Created { step, measurement }) => {
                        how == Judgement::Consistent && source_of(step, measurement) == Some(*s)
                    }
                    None => false,
                },
            };
            if !ok {
                return false;
            }
        }
    }
    history.next().is_none()
}

/// Judges a tree hypothesis' history.
pub(super) fn judge_hypothesis(h: &Hypothesis, truth: &Truth, how: Judgement) -> bool {
    let history = h.history().map(|r| (r.step, &*r.associations));
    judge(history, |f| h.features().get(f).map(|i| i.origin), truth, how)
}
