//! Script errors name the script, the line and the column.

use std::path::{Path, PathBuf};

use rhai::{EvalAltResult, ParseError, Position};

#[derive(Debug, Clone, thiserror::Error)]
#[error("{}{}: {message}", script.display(), position(*line, *column))]
pub struct ScriptError {
    pub script: PathBuf,
    /// 1-based; 0 when rhai gives no position.
    pub line: usize,
    pub column: usize,
    pub message: String,
}

fn position(line: usize, column: usize) -> String {
    if line == 0 {
        String::new()
    } else {
        format!(":{line}:{column}")
    }
}

impl ScriptError {
    pub fn new(script: &Path, pos: Position, message: impl Into<String>) -> Self {
        ScriptError {
            script: script.to_path_buf(),
            line: pos.line().unwrap_or(0),
            column: pos.position().unwrap_or(0),
            message: message.into(),
        }
    }

    pub fn parse(script: &Path, e: &ParseError) -> Self {
        Self::new(script, e.position(), e.err_type().to_string())
    }

    /// The innermost error of a chain of function calls, where the fault is.
    pub fn eval(script: &Path, e: &EvalAltResult) -> Self {
        let mut inner = e;
        let mut calls = Vec::new();
        // The deepest position rhai knows: some errors (too many operations) carry
        // none themselves, and then the call that led there is the best place.
        let mut pos = e.position();
        while let EvalAltResult::ErrorInFunctionCall(name, _, err, _) = inner {
            calls.push(name.clone());
            inner = err;
            if !inner.position().is_none() {
                pos = inner.position();
            }
        }
        let mut msg = match inner {
            EvalAltResult::ErrorTooManyOperations(_) => {
                "the script ran too many operations (an endless loop?); each call is limited"
                    .to_string()
            }
            EvalAltResult::ErrorStackOverflow(_) => "the script recursed too deeply".to_string(),
            EvalAltResult::ErrorDataTooLarge(what, _) => {
                format!("{what} exceeds the sandbox's size limit")
            }
            other => other.to_string(),
        };
        // rhai appends " (line l, position c)" to some messages; the position is ours.
        if let Some(i) = msg.find(" (line ") {
            msg.truncate(i);
        }
        if !calls.is_empty() {
            msg = format!("{msg} (in {})", calls.join(" ← "));
        }
        Self::new(script, pos, msg)
    }
}
