//! Command lines as the documentation shows them: found in Markdown (fenced
//! shell blocks, inline code spans in prose and table cells) and in help
//! texts, split the way a shell would split them, and classified by program.
//!
//! Shared by `crates/cli/tests/it/doc_commands.rs` (which parses every `naps …`
//! line with the binary's real clap `Command` and runs the cheap ones) and by
//! xtask's own test (which parses every `cargo xtask …` line with xtask's
//! parsers); xtask includes this file with `#[path]`, so it depends on the
//! standard library only.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

/// The program a documented command line runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Program {
    /// `naps …`, `target/release/naps …`, `cargo run -p naps-cli -- …`.
    Naps,
    /// `cargo xtask …`.
    Xtask,
    /// Any other `cargo …` (build, install, run, bench, test).
    Cargo,
}

/// One command line of the documentation.
#[derive(Debug, Clone)]
pub struct DocCommand {
    /// Where it is written: `README.md:43`, `naps ni --help`.
    pub origin: String,
    /// What it runs.
    pub program: Program,
    /// The arguments after the program (`naps`, `cargo xtask` or `cargo`).
    pub args: Vec<String>,
    /// The file of a `> FILE` redirection of standard output.
    pub stdout_to: Option<String>,
    /// A synopsis (`naps run [--missions N]`): one expansion of its
    /// `[optional]` parts and `a|b` alternatives, still with placeholders.
    pub synopsis: bool,
    /// The command as written.
    pub text: String,
}

impl DocCommand {
    /// The command as a program would be given it: `naps run -n 5`.
    pub fn display(&self) -> String {
        let program = match self.program {
            Program::Naps => "naps",
            Program::Xtask => "cargo xtask",
            Program::Cargo => "cargo",
        };
        std::iter::once(program.to_string()).chain(self.args.iter().cloned()).collect::<Vec<_>>().join(" ")
    }
}

/// README.md and every docs/*.md, sorted.
pub fn doc_files(root: &Path) -> Vec<PathBuf> {
    let mut files = vec![root.join("README.md")];
    if let Ok(entries) = std::fs::read_dir(root.join("docs")) {
        let mut docs: Vec<PathBuf> = entries
            .filter_map(Result::ok)
            .map(|e| e.path())
            .filter(|p| p.extension().is_some_and(|e| e == "md"))
            .collect();
        docs.sort();
        files.extend(docs);
    }
    files
}

/// Every command of a Markdown text: the lines of fenced shell blocks
/// (```sh, ```bash, ```console or unlabelled; ```text and other languages are
/// output or data) and every inline code span, in prose or table cells.
pub fn markdown_commands(name: &str, text: &str) -> Vec<DocCommand> {
    let mut out = Vec::new();
    let mut fence: Option<(String, bool)> = None; // (marker, is shell)
    let mut prose = String::new();
    let mut prose_lines: Vec<(usize, usize)> = Vec::new(); // (offset in prose, line number)
    let mut pending = String::new();
    let mut pending_line = 0;
    for (k, line) in text.lines().enumerate() {
        let number = k + 1;
        let trimmed = line.trim_start();
        if let Some((marker, shell)) = &fence {
            if trimmed.starts_with(marker.as_str()) {
                fence = None;
                continue;
            }
            if !*shell {
                continue;
            }
            let body = trimmed.strip_prefix("$ ").unwrap_or(trimmed);
            if pending.is_empty() {
                pending_line = number;
            }
            if let Some(head) = body.strip_suffix('\\') {
                pending.push_str(head);
                pending.push(' ');
                continue;
            }
            pending.push_str(body);
            out.extend(shell_commands(&format!("{name}:{pending_line}"), &pending, true));
            pending.clear();
            continue;
        }
        if trimmed.starts_with("```") || trimmed.starts_with("~~~") {
            let marker: String = trimmed.chars().take_while(|c| *c == '`' || *c == '~').collect();
            let info = trimmed[marker.len()..].trim().to_ascii_lowercase();
            let shell = matches!(info.as_str(), "" | "sh" | "bash" | "console" | "shell");
            fence = Some((marker, shell));
            out.extend(inline_commands(name, &prose, &prose_lines));
            prose.clear();
            prose_lines.clear();
            continue;
        }
        prose_lines.push((prose.len(), number));
        prose.push_str(line);
        prose.push('\n');
    }
    out.extend(inline_commands(name, &prose, &prose_lines));
    out
}

/// Every command of a help text: each line that starts with `naps ` or
/// `cargo ` (examples, with `# comments`; usage lines), and every inline code span.
pub fn help_commands(name: &str, text: &str) -> Vec<DocCommand> {
    let mut out = Vec::new();
    for line in text.lines() {
        let t = line.trim_start();
        // `cargo xtask bench — missions per second …` is a title, not a command.
        if (t.starts_with("naps ") || t.starts_with("cargo ")) && !t.contains(" — ") {
            out.extend(shell_commands(name, t, true));
        }
    }
    let starts: Vec<(usize, usize)> =
        std::iter::once(0).chain(text.match_indices('\n').map(|(i, _)| i + 1)).zip(1..).collect();
    out.extend(inline_commands(name, text, &starts).into_iter().map(|mut c| {
        c.origin = name.to_string();
        c
    }));
    out
}

/// The inline code spans of `text` (runs of N backticks closed by N
/// backticks, not across a blank line), each scanned for commands.
fn inline_commands(name: &str, text: &str, line_starts: &[(usize, usize)]) -> Vec<DocCommand> {
    let bytes = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] != b'`' {
            i += 1;
            continue;
        }
        let run = bytes[i..].iter().take_while(|&&b| b == b'`').count();
        let start = i + run;
        let mut j = start;
        let mut end = None;
        while j < bytes.len() {
            if bytes[j] == b'`' {
                let r = bytes[j..].iter().take_while(|&&b| b == b'`').count();
                if r == run {
                    end = Some(j);
                    break;
                }
                j += r;
                continue;
            }
            if bytes[j..].starts_with(b"\n\n") {
                break;
            }
            j += 1;
        }
        let Some(end) = end else {
            i = start;
            continue;
        };
        let at = line_starts.partition_point(|&(s, _)| s <= i);
        let line = at.checked_sub(1).map_or(0, |k| line_starts[k].1);
        let span = text[start..end].replace('\n', " ").replace("\\|", "|");
        out.extend(shell_commands(&format!("{name}:{line}"), span.trim(), false));
        i = end + run;
    }
    out
}

/// Splits one shell line into words, honouring quotes; operators
/// (`;`, `|`, `&&`, `||`, `>`, `2>`, `<`, `(`, `)`, `{`, `}`) are words of their own.
fn shell_words(line: &str, pipes: bool) -> Vec<(String, bool)> {
    let mut words = Vec::new(); // (word, is operator)
    let mut cur = String::new();
    let mut quoted = false;
    let mut chars = line.chars().peekable();
    let flush = |cur: &mut String, quoted: &mut bool, words: &mut Vec<(String, bool)>| {
        if !cur.is_empty() || *quoted {
            words.push((std::mem::take(cur), false));
        }
        *quoted = false;
    };
    while let Some(c) = chars.next() {
        match c {
            '\'' | '"' => {
                quoted = true;
                for d in chars.by_ref() {
                    if d == c {
                        break;
                    }
                    cur.push(d);
                }
            }
            ' ' | '\t' => flush(&mut cur, &mut quoted, &mut words),
            '#' if cur.is_empty() && !quoted => break,
            // `<command>`: a placeholder, not a redirection.
            '<' if cur.is_empty() && chars.peek().is_some_and(char::is_ascii_alphabetic) => {
                cur.push(c);
                while let Some(d) = chars.next_if(|d| *d != ' ') {
                    cur.push(d);
                }
            }
            ';' | '(' | ')' | '{' | '}' | '<' => {
                flush(&mut cur, &mut quoted, &mut words);
                words.push((c.to_string(), true));
            }
            '|' | '&' if pipes => {
                flush(&mut cur, &mut quoted, &mut words);
                if chars.peek() == Some(&c) {
                    chars.next();
                }
                words.push((c.to_string(), true));
            }
            '>' => {
                let fd = if cur == "2" || cur == "1" { std::mem::take(&mut cur) } else { String::new() };
                flush(&mut cur, &mut quoted, &mut words);
                if chars.peek() == Some(&'>') {
                    chars.next();
                }
                if chars.peek() == Some(&'&') {
                    chars.next();
                    let target: String = std::iter::from_fn(|| chars.next_if(char::is_ascii_digit)).collect();
                    words.push((format!("{fd}>&{target}"), true));
                } else {
                    words.push((format!("{fd}>"), true));
                }
            }
            _ => cur.push(c),
        }
    }
    flush(&mut cur, &mut quoted, &mut words);
    words
}

/// Whether `word` is the `naps` program: `naps`, `./target/release/naps`
/// (not the directory `crates/naps`).
fn is_naps(word: &str) -> bool {
    word == "naps" || word.ends_with("release/naps") || word.ends_with("debug/naps") || word.ends_with("bin/naps")
}

/// The commands of one shell line or code span. `block`: a line of a shell
/// block (every segment is a command) rather than a span in prose.
fn shell_commands(origin: &str, line: &str, block: bool) -> Vec<DocCommand> {
    // A synopsis (`naps run [--missions N] [--ni a|b]`): `|` separates
    // alternatives, not commands.
    let synopsis = line.contains('[');
    let words = shell_words(line, !synopsis);
    let mut out = Vec::new();
    for segment in words.split(|(w, op)| *op && matches!(w.as_str(), ";" | "|" | "&" | "(" | ")" | "{" | "}")) {
        let mut args: Vec<String> = Vec::new();
        let mut stdout_to = None;
        let mut it = segment.iter();
        while let Some((w, op)) = it.next() {
            if *op {
                let target = it.next().map(|(t, _)| t.clone());
                if w == ">" || w == "1>" {
                    stdout_to = target;
                }
                continue;
            }
            args.push(w.clone());
        }
        if let Some(c) = classify(origin, line, args, stdout_to) {
            out.extend(expand(c, synopsis));
        }
        if !block {
            break; // a span in prose names one command: its first segment
        }
    }
    out
}

/// Which program a word list runs, and its arguments.
fn classify(origin: &str, text: &str, words: Vec<String>, stdout_to: Option<String>) -> Option<DocCommand> {
    let mut rest: &[String] = &words;
    while rest.first().is_some_and(|w| w.contains('=') && !w.starts_with('-')) {
        rest = &rest[1..]; // VAR=value
    }
    let first = rest.first()?;
    let (program, args) = if is_naps(first) {
        (Program::Naps, rest[1..].to_vec())
    } else if matches!(first.as_str(), "perf" | "valgrind" | "time" | "nice" | "env") {
        let at = rest.iter().position(|w| is_naps(w))?;
        (Program::Naps, rest[at + 1..].to_vec())
    } else if first == "cargo" {
        let cargo = &rest[1..];
        if cargo.first().is_some_and(|w| w == "xtask") {
            (Program::Xtask, cargo[1..].to_vec())
        } else if cargo.first().is_some_and(|w| w == "run") && cargo.iter().any(|w| w == "naps-cli") {
            let at = cargo.iter().position(|w| w == "--");
            (Program::Naps, at.map(|a| cargo[a + 1..].to_vec()).unwrap_or_default())
        } else {
            (Program::Cargo, cargo.to_vec())
        }
    } else {
        return None;
    };
    // The program's bare name (`naps`, `cargo run -p naps-cli -- …`) is a mention, not a command.
    if program != Program::Cargo && args.iter().all(|a| a == "…") {
        return None;
    }
    Some(DocCommand { origin: origin.to_string(), program, args, stdout_to, synopsis: false, text: text.to_string() })
}

/// A synopsis' expansions: without any `[optional]` part, and with all of
/// them, once per alternative of each `a|b|c` word; a plain command as is.
fn expand(c: DocCommand, synopsis: bool) -> Vec<DocCommand> {
    if !synopsis {
        return vec![c];
    }
    let joined = c.args.join(" ");
    let mut minimal = String::new();
    let mut depth = 0usize;
    for ch in joined.chars() {
        match ch {
            '[' => depth += 1,
            ']' => depth = depth.saturating_sub(1),
            _ if depth == 0 => minimal.push(ch),
            _ => {}
        }
    }
    let full: Vec<String> = joined.replace(['[', ']'], " ").split_whitespace().map(str::to_string).collect();
    let mut variants: Vec<Vec<String>> = vec![minimal.split_whitespace().map(str::to_string).collect()];
    let first_choice = |words: &[String]| -> Vec<String> {
        words.iter().map(|w| w.split('|').next().unwrap_or(w).to_string()).collect()
    };
    variants.push(first_choice(&full));
    for (k, w) in full.iter().enumerate() {
        for alt in w.split('|').skip(1) {
            let mut v = first_choice(&full);
            v[k] = alt.to_string();
            variants.push(v);
        }
    }
    variants.dedup();
    variants.into_iter().map(|args| DocCommand { args, synopsis: true, ..c.clone() }).collect()
}
