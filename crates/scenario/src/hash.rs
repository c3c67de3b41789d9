//! The 64-bit FNV-1a hash of the fingerprints: one function, depended on by
//! the configuration and by the sweep files and run keys of `naps-sweep`.

/// The 64-bit FNV-1a hash of `bytes`, as 16 lower-case hex digits: the hash
/// of `Config::fingerprint`, and of the sweep files and run keys of
/// `naps-experiment`.
pub fn fnv1a64(bytes: &[u8]) -> String {
    let hash =
        bytes.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &b| (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3));
    format!("{hash:016x}")
}
