//! Putting shards back together into the outputs of one unsharded run.

use super::*;

/// Merges shards of one sweep into the outputs of one unsharded run.
///
/// The shards must carry the same figure, sweep-file hash, `n` and seed;
/// their sweep text must match its hash; each shard's rows must be missions
/// of its share; and together they must hold every mission of every point
/// and series exactly once. Shards may come from different splits (`0/2`
/// with `1/4` and `3/4`) as long as they cover the sweep exactly.
///
/// # Errors
/// [`SweepError::Merge`] naming the shards that disagree, or the duplicate
/// or missing missions; [`SweepError::Records`] for an unreadable CSV.
pub fn merge(shards: &[ShardInput]) -> Result<(Sweep, u64, SweepOutputs), SweepError> {
    let Some(first) = shards.first() else {
        return Err(SweepError::Merge("no shards to merge".to_string()));
    };
    let h0 = &first.header;
    for s in shards {
        let h = &s.header;
        if h.format != SHARD_FORMAT {
            return Err(SweepError::Merge(format!("{}: format '{}', expected '{SHARD_FORMAT}'", s.origin, h.format)));
        }
        let clash = |what: &str, a: &dyn fmt::Display, b: &dyn fmt::Display| {
            SweepError::Merge(format!(
                "{} and {} are not shards of one sweep: {what} {a} and {b}",
                first.origin, s.origin
            ))
        };
        if h.figure != h0.figure {
            return Err(clash("figure", &h0.figure, &h.figure));
        }
        if h.sweep_hash != h0.sweep_hash {
            return Err(clash("sweep-file hash", &h0.sweep_hash, &h.sweep_hash));
        }
        if h.n != h0.n {
            return Err(clash("n", &h0.n, &h.n));
        }
        if h.seed != h0.seed {
            return Err(clash("seed", &h0.seed, &h.seed));
        }
    }
    if fnv1a64(h0.sweep_text.as_bytes()) != h0.sweep_hash {
        return Err(SweepError::Merge(format!(
            "{}: the embedded sweep file does not match its hash {} (edited by hand?)",
            first.origin, h0.sweep_hash
        )));
    }
    let sweep = Sweep::from_toml_str(&h0.sweep_text, &h0.figure, &h0.sweep_file)?;
    let mut rows = Vec::new();
    for s in shards {
        // Messages about the records name the CSV that holds them, beside its header.
        let csv = std::path::Path::new(&s.origin).with_file_name(&s.header.missions_csv).display().to_string();
        let part = parse_missions_csv(&s.missions_csv, &csv)?;
        if part.len() as u64 != s.header.rows {
            return Err(SweepError::Merge(format!(
                "{csv}: {} rows, its header {} says {} (truncated?)",
                part.len(),
                s.origin,
                s.header.rows
            )));
        }
        if let Some(r) = part.iter().find(|r| !s.header.shard.contains(r.record.mission)) {
            return Err(SweepError::Merge(format!(
                "{csv}: mission {} does not belong to shard {}",
                r.record.mission, s.header.shard
            )));
        }
        rows.extend(part);
    }
    let outputs = sweep.outputs(h0.n, rows).map_err(|e| SweepError::Merge(e.to_string()))?;
    Ok((sweep, h0.n, outputs))
}
