//! From bytes to a [`CageFile`]: the encoding named when it is not UTF-8, RON's errors in the
//! file's terms (the field's place, the nearest known name for a typo), nesting bounded.

use crate::error::CageFileError;
use crate::file::CageFile;

/// Parses a cage file's bytes; `file` names it in errors. The text must be UTF-8 without a
/// byte-order mark: a BOM, UTF-16 and invalid UTF-8 are named as such (RON would report them as
/// a syntax error at the first character).
pub fn parse_bytes(file: &str, bytes: &[u8]) -> Result<CageFile, CageFileError> {
    let encoding = |message: String| CageFileError::Encoding {
        file: file.to_string(),
        message,
    };
    if bytes.starts_with(&[0xef, 0xbb, 0xbf]) {
        return Err(encoding(
            "the file starts with a UTF-8 byte-order mark, which RON does not allow: save it as \
             UTF-8 without BOM"
                .into(),
        ));
    }
    let utf16 = bytes.starts_with(&[0xff, 0xfe]) || bytes.starts_with(&[0xfe, 0xff]);
    // Without a BOM, UTF-16 text of ASCII characters has every other byte zero.
    let zeros = bytes.iter().take(64).filter(|&&b| b == 0).count();
    if utf16 || (bytes.len() >= 4 && zeros * 3 >= bytes.len().min(64)) {
        return Err(encoding(
            "the file is UTF-16, not UTF-8: save it as UTF-8".into(),
        ));
    }
    let text = std::str::from_utf8(bytes).map_err(|e| {
        let at = e.valid_up_to();
        let line = bytes[..at].iter().filter(|&&b| b == b'\n').count() + 1;
        encoding(format!(
            "line {line}: byte {at} is not UTF-8 (the file must be UTF-8 text)"
        ))
    })?;
    parse(file, text)
}

/// Parses a cage file's text; `file` names it in errors. Unknown fields are errors naming the
/// nearest known name: a typo (`cell:` for `cells:`) would otherwise leave a setting at its
/// default without a word.
pub fn parse(file: &str, text: &str) -> Result<CageFile, CageFileError> {
    // `implicit_some` lets a file write `mesh: (...)` rather than `mesh: Some((...))`.
    let options = ron::Options::default()
        .with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME)
        .with_recursion_limit(RECURSION_LIMIT);
    options.from_str(text).map_err(|e| CageFileError::Syntax {
        file: file.to_string(),
        line: e.span.start.line,
        column: e.span.start.col,
        message: syntax_message(&e.code),
    })
}

/// Fields renamed since files were first written, `(old, new)`: the old name is still read.
const RENAMED: &[(&str, &str)] = &[("grid_solver", "harmonic_solver")];

/// Deepest nesting a file may have: a cage file nests four levels; a file nested hundreds deep
/// is not a cage file, and the parser's recursion must stay bounded.
const RECURSION_LIMIT: usize = 32;

/// RON's message, in the file's terms where RON speaks of Rust's: the field's place in the file
/// rather than the type's name, the nearest known name for a typo, no advice about parser options.
fn syntax_message(code: &ron::Error) -> String {
    let place = |outer: &Option<String>| match outer.as_deref() {
        Some("MeshSpec") => " in `mesh`",
        Some("SpriteSpec") => " in `sprite`",
        Some("SolverSpec") => " in `solver`",
        Some("ClipSpec") => " in a clip",
        Some("KeySpec") => " in a clip's key",
        Some("OrderKey") => " in a clip's order key",
        Some("PartSpec") => " in a part",
        _ => "",
    };
    let nearest = |found: &str, known: &[&str]| {
        // Old names still read (serde's aliases) are not offered.
        let known: Vec<&str> = known
            .iter()
            .copied()
            .filter(|k| !RENAMED.iter().any(|(old, _)| old == k))
            .collect();
        let best = known
            .iter()
            .map(|k| (strsim::osa_distance(found, k), *k))
            .min()
            .filter(|(distance, k)| *distance <= k.len().max(found.len()) / 2);
        let list = known
            .iter()
            .map(|k| format!("`{k}`"))
            .collect::<Vec<_>>()
            .join(", ");
        match best {
            Some((_, k)) => format!(", did you mean `{k}`? (known: {list})"),
            None => format!(" (known: {list})"),
        }
    };
    match code {
        ron::Error::NoSuchStructField {
            expected,
            found,
            outer,
        } => format!(
            "unknown field `{found}`{}{}",
            place(outer),
            nearest(found, expected)
        ),
        ron::Error::NoSuchEnumVariant {
            expected, found, ..
        } => format!("unknown value `{found}`{}", nearest(found, expected)),
        ron::Error::MissingStructField { field, outer } => {
            format!("missing field `{field}`{}", place(outer))
        }
        ron::Error::DuplicateStructField { field, outer } => {
            format!("field `{field}` given twice{}", place(outer))
        }
        ron::Error::ExceededRecursionLimit => {
            format!("nested more than {RECURSION_LIMIT} levels deep: not a cage file")
        }
        other => other.to_string(),
    }
}
