//! `naps mrclam run` on the committed MRCLAM excerpt as the CLI tests fly it:
//! robot 2, one draw, 30 s segments every 10 s after a 5 s skip — seconds of
//! work, several segments.

/// The arguments of `naps mrclam run --data DATA` with these settings, then `extra`.
pub fn short_run<'a>(data: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut args = vec![
        "mrclam",
        "run",
        "--data",
        data,
        "--robots",
        "2",
        "--seeds",
        "1",
        "--horizon",
        "30",
        "--segment-every",
        "10",
        "--skip",
        "5",
    ];
    args.extend_from_slice(extra);
    args
}
