//! The keys a configuration may leave out ([`OPTIONAL_KEYS`]): what each means when absent, and
//! the example its commented-out line shows. Split from `config.rs`, which re-exports them; the
//! order of [`OPTIONAL_KEYS`] is the order `Config::keys` writes the present ones in (keys.rs).

/// A key that may be absent (TOML has no null): its table, name, comment,
/// and the example value `to_toml_string` shows in a commented-out line when
/// the key is absent.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct OptionalKey {
    /// The table, e.g. `world`.
    pub table: &'static str,
    /// The key within the table, e.g. `target`.
    pub key: &'static str,
    /// The documentation comment, as for [`crate::ConfigKey::comment`].
    pub comment: &'static str,
    /// The value shown in the commented-out line, e.g. `5`.
    pub example: &'static str,
    /// Whether the key has a default (its `example`), which an absent key
    /// means and `get_path` reports; `false`: absent means unset.
    pub defaulted: bool,
}

impl OptionalKey {
    /// The dotted path `table.key`.
    pub fn path(&self) -> String {
        format!("{}.{}", self.table, self.key)
    }
}

/// The keys that may be absent from a configuration, with what their absence means.
/// The keys with a default (`defaulted`) are written by `Config::keys` only
/// when they differ from it, so that adding one changes no fingerprint.
pub const OPTIONAL_KEYS: [OptionalKey; 7] = [
    OptionalKey {
        table: "world",
        key: "target",
        comment: "index k = i·cols + j (row i, column j) of a fixed target feature, 0 <= k < rows·cols; \
                  absent (the baseline): drawn uniformly per mission [docs/MODEL.md; extension: a fixed target for diagnosis]",
        example: "5",
        defaulted: false,
    },
    OptionalKey {
        table: "estimator",
        key: "new_feature",
        comment: "\"always\" | \"if_incompatible\": the star branch of a measurement adds a feature always, or only where no \
                  feature is individually compatible (otherwise it discards the measurement) [choice] docs/MODEL.md: thesis \
                  §4.1.2 'a new feature in the map'; the base simulator's slam.m adds one only where none is compatible",
        example: "\"always\"",
        defaulted: true,
    },
    OptionalKey {
        table: "estimator",
        key: "particle_proposal",
        comment: "\"motion\" | \"measurement\": pf / pf_naps draw each pose from the motion model (FastSLAM 1.0) or \
                  from it conditioned on the scan's matches (FastSLAM 2.0, Montemerlo et al. IJCAI 2003); absent (the \
                  baseline): the motion model [choice] docs/MODEL.md: the thesis names no filter (§5.2.1)",
        example: "\"measurement\"",
        defaulted: true,
    },
    OptionalKey {
        table: "negative_info",
        key: "factors",
        comment: "\"per_measurement\" | \"per_sweep\": one miss factor ln(1 − v̂·P_f) per unmatched feature over the union \
                  of the k sweeps, or one per sweep (λ stays one per measurement; k = 1: the same) [choice] docs/MODEL.md: \
                  thesis §3.3.1 and Fig. 3-1 'a series of sensor sweeps (one measurement)'; §3.3.3 counts scans",
        example: "\"per_measurement\"",
        defaulted: true,
    },
    OptionalKey {
        table: "negative_info",
        key: "created_features",
        comment: "\"included\" | \"excluded\": features created during the mission contribute miss terms (from the step \
                  after their creation), or never [choice] docs/MODEL.md: thesis §3.1 'predicts to observe a feature'; \
                  Fig. 3-1 counts only a-priori features",
        example: "\"included\"",
        defaulted: true,
    },
    OptionalKey {
        table: "mission",
        key: "greedy_trigger",
        comment: "\"matched\" | \"belief\": greedy_if_see_target seeks once the ML hypothesis matches the target, or once \
                  it holds greedy_belief of the belief after matching an a-priori feature [choice] docs/MODEL.md: thesis \
                  §4.3.3 'if the robot ever thinks it sees the target'; §4.1.1 '90% sure'",
        example: "\"matched\"",
        defaulted: true,
    },
    OptionalKey {
        table: "mission",
        key: "greedy_belief",
        comment: "with greedy_trigger = \"belief\": the ML hypothesis' share of the belief (softmax of the ranking \
                  scores) that starts the seek, in (0, 1] [thesis §4.1.1: '90% sure'; docs/MODEL.md]",
        example: "0.9",
        defaulted: true,
    },
];
