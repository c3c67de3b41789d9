//! The replay page: `replay.html` with `replay.css`, `replay.js` and the
//! data put in its three slots. Nothing is fetched when it opens.

use super::ReplayData;

/// The page's skeleton, with the slots `@TITLE@`, `/*@CSS@*/`, `@DATA@`, `/*@JS@*/`.
pub const TEMPLATE: &str = include_str!("replay.html");
/// The page's style.
pub const CSS: &str = include_str!("replay.css");
/// The page's script: drawing, the slider, the self-test (`#selftest`).
pub const SCRIPT: &str = include_str!("replay.js");

/// The slots of [`TEMPLATE`], in the order they appear.
pub const SLOTS: [&str; 4] = ["@TITLE@", "/*@CSS@*/", "@DATA@", "/*@JS@*/"];

/// JSON made safe inside a `<script>` element: `<`, `>` and `&` (which JSON
/// allows only inside strings) as `\u003c`, `\u003e`, `\u0026`, and the line
/// separators U+2028/U+2029 escaped too. `JSON.parse` reads back the same
/// value; no `</script>` or `<!--` can appear.
pub fn escape_json_for_script(json: &str) -> String {
    let mut out = String::with_capacity(json.len() + json.len() / 64);
    for c in json.chars() {
        match c {
            '<' => out.push_str("\\u003c"),
            '>' => out.push_str("\\u003e"),
            '&' => out.push_str("\\u0026"),
            '\u{2028}' => out.push_str("\\u2028"),
            '\u{2029}' => out.push_str("\\u2029"),
            c => out.push(c),
        }
    }
    out
}

/// The title made safe as HTML text.
fn escape_html(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '&' => out.push_str("&amp;"),
            '"' => out.push_str("&quot;"),
            c => out.push(c),
        }
    }
    out
}

/// The self-contained page of `data`: the template with the escaped title,
/// the style, the escaped data and the script in their slots (each slot
/// filled once, in one pass, so text in one part can never land in another's
/// slot).
///
/// # Errors
/// A serialisation failure of the data (not expected).
pub fn html(data: &ReplayData) -> Result<String, serde_json::Error> {
    let json = escape_json_for_script(&data.to_json()?);
    let title = escape_html(&data.title);
    let fills = [title.as_str(), CSS, json.as_str(), SCRIPT];
    let mut out = String::with_capacity(TEMPLATE.len() + CSS.len() + SCRIPT.len() + json.len());
    let mut rest = TEMPLATE;
    for (slot, fill) in SLOTS.iter().zip(fills) {
        match rest.find(slot) {
            Some(at) => {
                out.push_str(&rest[..at]);
                out.push_str(fill);
                rest = &rest[at + slot.len()..];
            }
            // The template is compiled in and tested to hold every slot.
            None => continue,
        }
    }
    out.push_str(rest);
    Ok(out)
}
