//! What the conformance check is asked to do and what it found.

use std::fmt;
use std::path::PathBuf;

use navlab_plugin_api::Role;

/// Default number of steps of the check's episode.
pub const DEFAULT_CHECK_STEPS: u32 = 30;

/// How `check` runs.
#[derive(Debug, Clone)]
pub struct CheckOptions {
    /// A house file; default: the two-room fixture built into the binary.
    pub scene: Option<PathBuf>,
    pub steps: u32,
    pub seed: u64,
}

impl Default for CheckOptions {
    fn default() -> Self {
        CheckOptions {
            scene: None,
            steps: DEFAULT_CHECK_STEPS,
            seed: 1,
        }
    }
}

/// When a check failed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stage {
    /// Building the component from default parameters.
    New,
    Reset,
    Step(u32),
}

impl fmt::Display for Stage {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Stage::New => write!(f, "new (default parameters)"),
            Stage::Reset => write!(f, "reset"),
            Stage::Step(s) => write!(f, "step {s}"),
        }
    }
}

/// The first failure of a component: when, and everything wrong at that point.
#[derive(Debug, Clone, PartialEq)]
pub struct CheckFailure {
    pub stage: Stage,
    pub problems: Vec<String>,
}

/// One component's outcome.
#[derive(Debug, Clone, PartialEq)]
pub struct ComponentReport {
    pub name: String,
    pub role: Role,
    /// Steps completed without a problem.
    pub steps_run: u32,
    pub failure: Option<CheckFailure>,
    /// Remarks that are not failures (a planner that stopped early, a policy that
    /// never proposed anything).
    pub notes: Vec<String>,
}

impl ComponentReport {
    pub fn passed(&self) -> bool {
        self.failure.is_none()
    }
}

/// What `check` found.
#[derive(Debug, Clone)]
pub struct CheckReport {
    pub path: PathBuf,
    /// The manifest's name, version and description.
    pub library: String,
    pub version: String,
    pub description: String,
    pub scene: PathBuf,
    pub steps: u32,
    /// Problems with the library as a whole (no components, duplicate names).
    pub library_problems: Vec<String>,
    pub components: Vec<ComponentReport>,
}

impl CheckReport {
    pub fn passed(&self) -> bool {
        self.library_problems.is_empty() && self.components.iter().all(|c| c.passed())
    }

    pub fn component(&self, name: &str) -> Option<&ComponentReport> {
        self.components.iter().find(|c| c.name == name)
    }

    pub fn failed(&self) -> impl Iterator<Item = &ComponentReport> {
        self.components.iter().filter(|c| !c.passed())
    }
}

impl fmt::Display for CheckReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "{}", self.path.display())?;
        writeln!(
            f,
            "  library {} {}: {}",
            self.library, self.version, self.description
        )?;
        writeln!(
            f,
            "  episode: up to {} steps in {}",
            self.steps,
            self.scene.display()
        )?;
        for p in &self.library_problems {
            writeln!(f, "  FAIL  library: {p}")?;
        }
        let w = self
            .components
            .iter()
            .map(|c| c.name.chars().count())
            .max()
            .unwrap_or(0);
        for c in &self.components {
            let head = format!(
                "  {}  {:<11} {:<w$}",
                if c.passed() { "PASS" } else { "FAIL" },
                c.role.name(),
                c.name
            );
            // Further lines start under the first line's message.
            let indent = " ".repeat(head.chars().count() + 2);
            match &c.failure {
                None => writeln!(f, "{head}  {} steps", c.steps_run)?,
                Some(fail) => {
                    let mut problems = fail.problems.iter();
                    let first = problems.next().map(String::as_str).unwrap_or("failed");
                    writeln!(f, "{head}  at {}: {first}", fail.stage)?;
                    for p in problems {
                        writeln!(f, "{indent}also: {p}")?;
                    }
                }
            }
            for n in &c.notes {
                writeln!(f, "{indent}note: {n}")?;
            }
        }
        let failed = self.failed().count();
        if self.passed() {
            writeln!(f, "PASS: all {} components conform", self.components.len())
        } else if failed > 0 {
            writeln!(
                f,
                "FAIL: {failed} of {} components failed",
                self.components.len()
            )
        } else {
            writeln!(f, "FAIL: the library itself has problems")
        }
    }
}
