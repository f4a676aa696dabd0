//! Errors for scene, class-list and affinity files. Every variant names the file and,
//! where there is one, the object id, field, line and column.

use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    #[error("cannot read {path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// A TOML syntax or shape error: toml's own message (what was expected), where it
    /// is, and the text of that line (which shows the field).
    #[error("{path}:{line}:{column}: {message}{}", if source_line.is_empty() { String::new() } else { format!("\n    {line} | {source_line}") })]
    Parse {
        path: PathBuf,
        line: usize,
        column: usize,
        message: String,
        source_line: String,
    },
    #[error("{path}: object `{object}` has unknown class `{class}`; known classes: {known}")]
    UnknownClass {
        path: PathBuf,
        object: String,
        class: String,
        known: String,
    },
    #[error("{path}: {what}")]
    Invalid { path: PathBuf, what: String },
}

impl SceneError {
    /// Turns a toml error into a [`SceneError::Parse`] with 1-based line and column
    /// computed from the error's byte span.
    pub fn from_toml(path: impl Into<PathBuf>, text: &str, err: toml::de::Error) -> Self {
        let (line, column) = match err.span() {
            Some(span) => line_col(text, span.start),
            None => (0, 0),
        };
        let source_line = if line > 0 {
            text.lines()
                .nth(line - 1)
                .unwrap_or("")
                .trim_end()
                .chars()
                .take(160)
                .collect()
        } else {
            String::new()
        };
        SceneError::Parse {
            path: path.into(),
            line,
            column,
            message: err.message().trim_end().to_string(),
            source_line,
        }
    }

    pub fn invalid(path: impl Into<PathBuf>, what: impl Into<String>) -> Self {
        SceneError::Invalid {
            path: path.into(),
            what: what.into(),
        }
    }
}

/// 1-based (line, column) of a byte offset; the column counts characters.
pub fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    let before = &text[..floor_char_boundary(text, offset)];
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, column)
}

fn floor_char_boundary(text: &str, mut i: usize) -> usize {
    while i > 0 && !text.is_char_boundary(i) {
        i -= 1;
    }
    i
}

/// Reads a file to a string, naming it on failure.
pub fn read(path: &std::path::Path) -> Result<String, SceneError> {
    std::fs::read_to_string(path).map_err(|source| SceneError::Io {
        path: path.to_path_buf(),
        source,
    })
}

#[cfg(test)]
mod tests {
    use super::line_col;

    #[test]
    fn line_col_counts_from_one() {
        let t = "a = 1\nbb = x\n";
        assert_eq!(line_col(t, 0), (1, 1));
        assert_eq!(line_col(t, 6), (2, 1));
        assert_eq!(line_col(t, 11), (2, 6));
    }
}
