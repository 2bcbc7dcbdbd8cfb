//! Names from a file, as messages show them: a name is the file's text, so it may hold anything
//! (an escape sequence that would reach a terminal, ten thousand characters); a message shows it
//! escaped and shortened, so a hostile name cannot garble or flood a log.

/// Most characters of a name a message shows.
pub const SHOWN_NAME_CHARS: usize = 40;

/// `name` in backticks as a message shows it: control and other unprintable characters escaped
/// (`\u{1b}`), and a name longer than [`SHOWN_NAME_CHARS`] cut there, with its full length said.
///
/// ```
/// use harmonic_cage_rig::quoted;
/// assert_eq!(quoted("hand_r"), "`hand_r`");
/// assert_eq!(quoted("a\u{1b}[2Jb"), "`a\\u{1b}[2Jb`");
/// assert!(quoted(&"x".repeat(10_000)).ends_with("... (10000 bytes)"));
/// ```
pub fn quoted(name: &str) -> String {
    let mut shown = String::new();
    for (count, c) in name.chars().enumerate() {
        if count == SHOWN_NAME_CHARS {
            return format!("`{shown}`... ({} bytes)", name.len());
        }
        if c == '`' {
            shown.push_str("\\`");
        } else if c.is_control() {
            shown.extend(c.escape_default());
        } else {
            shown.push(c);
        }
    }
    format!("`{shown}`")
}

/// `name` as one file name or asset label: letters, digits, `_` and `-` kept, every other byte
/// written `%XX`, so distinct names stay distinct and none holds a separator (`/`, `#`, `.`).
///
/// ```
/// use harmonic_cage_rig::escaped;
/// assert_eq!(escaped("arm_front"), "arm_front");
/// assert_eq!(escaped("a/b.c"), "a%2Fb%2Ec");
/// ```
pub fn escaped(name: &str) -> String {
    let mut out = String::with_capacity(name.len());
    for b in name.bytes() {
        if b.is_ascii_alphanumeric() || b == b'_' || b == b'-' {
            out.push(b as char);
        } else {
            out.push_str(&format!("%{b:02X}"));
        }
    }
    out
}
