//! Script errors name the script, the line and the column.

use std::path::{Path, PathBuf};

use rhai::{EvalAltResult, ParseError, ParseErrorType, Position};

use super::sandbox::Limits;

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

    /// An error at a line and column found by other means than rhai's positions.
    pub fn at(script: &Path, (line, column): (usize, usize), message: impl Into<String>) -> Self {
        ScriptError {
            script: script.to_path_buf(),
            line,
            column,
            message: message.into(),
        }
    }

    /// A syntax error rhai gives no position for (a string left open runs to the end
    /// of the input) is placed at the end of `text`, where the parser stopped.
    pub fn or_at_end(mut self, text: &str, syntax: bool) -> Self {
        if self.line == 0 && syntax {
            let last = text.lines().last().unwrap_or("");
            self.line = text.lines().count().max(1);
            self.column = last.chars().count() + 1;
            self.message.push_str(" (at the end of the script)");
        }
        self
    }

    pub fn parse(script: &Path, e: &ParseError, limits: &Limits) -> Self {
        Self::new(script, e.position(), parse_message(e.err_type(), limits))
    }

    /// The innermost error of a chain of function calls, where the fault is, with
    /// the sandbox limit it hit named. `last` is the last position the engine
    /// evaluated ([`sandbox::tracked`](super::sandbox::tracked)): rhai moves a limit
    /// error to the outermost call, which for a call from Rust has no position, so
    /// for those `last` is where the script was. `functions` are the script's
    /// function definitions ([`function_spans`]), to name the function it was in.
    pub fn eval(
        script: &Path,
        e: &EvalAltResult,
        last: Position,
        limits: &Limits,
        functions: &[FnSpan],
    ) -> Self {
        let mut inner = e;
        let mut calls = Vec::new();
        // The deepest position rhai knows: some errors (a size limit hit inside a
        // native function) carry none themselves, and then the call that led there
        // is the best place.
        let mut pos = e.position();
        while let EvalAltResult::ErrorInFunctionCall(name, _, err, _) = inner {
            calls.push(name.clone());
            inner = err;
            if !inner.position().is_none() {
                pos = inner.position();
            }
        }
        if (inner.is_system_exception() && !matches!(inner, EvalAltResult::ErrorParsing(..)))
            || pos.is_none()
        {
            if !last.is_none() {
                pos = last;
            }
            if calls.is_empty() {
                // The functions the position is in, innermost first.
                let at = (pos.line().unwrap_or(0), pos.position().unwrap_or(0));
                let mut within: Vec<&FnSpan> = functions
                    .iter()
                    .filter(|f| f.start <= at && at <= f.end)
                    .collect();
                within.sort_by_key(|f| std::cmp::Reverse(f.start));
                calls = within.iter().map(|f| f.name.clone()).collect();
            }
        }
        let mut msg = match inner {
            EvalAltResult::ErrorTooManyOperations(_) => format!(
                "the script ran too many operations (an endless loop?): each call is limited to {} operations",
                limits.max_operations
            ),
            EvalAltResult::ErrorStackOverflow(_) => format!(
                "the script recursed too deeply: calls may nest at most {} levels (the sandbox's call depth limit)",
                limits.max_call_levels
            ),
            EvalAltResult::ErrorDataTooLarge(what, _) => data_too_large(what, limits),
            // `Engine::eval` compiles too, and reports syntax errors this way.
            EvalAltResult::ErrorParsing(ParseErrorType::ExprTooDeep, _) => {
                parse_message(&ParseErrorType::ExprTooDeep, limits)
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

fn parse_message(e: &ParseErrorType, limits: &Limits) -> String {
    match e {
        ParseErrorType::ExprTooDeep => format!(
            "expressions nest deeper than the sandbox's expression depth limit ({} levels)",
            limits.max_expr_depth
        ),
        other => other.to_string(),
    }
}

/// Which size limit an `ErrorDataTooLarge` is about, by rhai's wording of it
/// ("Length of string", "Size of array/BLOB", "Size of object map").
fn data_too_large(what: &str, limits: &Limits) -> String {
    let w = what.to_ascii_lowercase();
    if w.contains("array") || w.contains("blob") {
        format!(
            "an array grew past the sandbox's array size limit ({} elements, nested arrays included)",
            limits.max_array_size
        )
    } else if w.contains("map") {
        format!(
            "a map grew past the sandbox's map size limit ({} entries, nested maps included)",
            limits.max_map_size
        )
    } else if w.contains("string") {
        format!(
            "a string grew past the sandbox's string size limit ({} bytes)",
            limits.max_string_size
        )
    } else {
        format!("{what} exceeds a size limit of the sandbox")
    }
}

/// A function definition of a script: from `fn` to its closing brace, as (line,
/// column), 1-based as rhai counts.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FnSpan {
    pub name: String,
    pub start: (usize, usize),
    pub end: (usize, usize),
}

/// The function definitions of a script. rhai's public AST keeps no positions of
/// them, and an error found after a call (a wrong return type) is best placed at
/// the function's definition, and one whose call chain rhai drops (a limit hit)
/// is named by the function its position is in. Comments and string literals are
/// skipped, so a `fn` or a brace in them counts for nothing.
pub fn function_spans(text: &str) -> Vec<FnSpan> {
    let chars: Vec<char> = text.chars().collect();
    let mut out: Vec<FnSpan> = Vec::new();
    // Definitions whose body is open: (index in `out`, brace depth at `fn`).
    let mut open: Vec<(usize, usize)> = Vec::new();
    let mut depth = 0usize;
    let (mut i, mut line, mut col) = (0usize, 1usize, 1usize);
    // Advances over one character, keeping line and column.
    let step = |i: &mut usize, line: &mut usize, col: &mut usize| {
        if chars[*i] == '\n' {
            *line += 1;
            *col = 1;
        } else {
            *col += 1;
        }
        *i += 1;
    };
    let is_ident = |c: char| c.is_alphanumeric() || c == '_';
    while i < chars.len() {
        let c = chars[i];
        let next = chars.get(i + 1).copied();
        if c == '/' && next == Some('/') {
            while i < chars.len() && chars[i] != '\n' {
                step(&mut i, &mut line, &mut col);
            }
        } else if c == '/' && next == Some('*') {
            // Block comments nest in rhai.
            let mut nest = 0usize;
            while i < chars.len() {
                if chars[i] == '/' && chars.get(i + 1) == Some(&'*') {
                    nest += 1;
                    step(&mut i, &mut line, &mut col);
                } else if chars[i] == '*' && chars.get(i + 1) == Some(&'/') {
                    nest -= 1;
                    step(&mut i, &mut line, &mut col);
                    if nest == 0 {
                        step(&mut i, &mut line, &mut col);
                        break;
                    }
                }
                step(&mut i, &mut line, &mut col);
            }
        } else if c == '"' || c == '`' || c == '\'' {
            step(&mut i, &mut line, &mut col);
            while i < chars.len() && chars[i] != c {
                if chars[i] == '\\' && i + 1 < chars.len() {
                    step(&mut i, &mut line, &mut col);
                }
                step(&mut i, &mut line, &mut col);
            }
            if i < chars.len() {
                step(&mut i, &mut line, &mut col);
            }
        } else if c == '{' {
            depth += 1;
            step(&mut i, &mut line, &mut col);
        } else if c == '}' {
            depth = depth.saturating_sub(1);
            if let Some(&(k, d)) = open.last() {
                if d == depth {
                    out[k].end = (line, col);
                    open.pop();
                }
            }
            step(&mut i, &mut line, &mut col);
        } else if is_ident(c) {
            let (start, at) = (i, (line, col));
            while i < chars.len() && is_ident(chars[i]) {
                step(&mut i, &mut line, &mut col);
            }
            if chars[start..i] != ['f', 'n'] {
                continue;
            }
            let mut j = i;
            while j < chars.len() && chars[j].is_whitespace() {
                j += 1;
            }
            let name_start = j;
            while j < chars.len() && is_ident(chars[j]) {
                j += 1;
            }
            let name: String = chars[name_start..j].iter().collect();
            while j < chars.len() && chars[j].is_whitespace() {
                j += 1;
            }
            if !name.is_empty() && chars.get(j) == Some(&'(') {
                open.push((out.len(), depth));
                // Until its closing brace is seen, a body runs to the end.
                out.push(FnSpan {
                    name,
                    start: at,
                    end: (usize::MAX, usize::MAX),
                });
            }
        } else {
            step(&mut i, &mut line, &mut col);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn function_spans_skip_comments_and_strings() {
        let src = "// fn nope(x)\n/* fn no(x) /* fn nested() */ */ let s = \"fn str() {\";\n  fn decide(state) {\n  if true { 1 }\n}\nprivate fn helper (a) { `fn t() }` }\nlet x = 1;";
        let span = |name: &str, start, end| FnSpan {
            name: name.into(),
            start,
            end,
        };
        assert_eq!(
            function_spans(src),
            vec![
                span("decide", (3, 3), (5, 1)),
                span("helper", (6, 9), (6, 36))
            ]
        );
    }
}
