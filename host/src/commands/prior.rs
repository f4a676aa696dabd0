//! `navlab prior fit`: the commonsense object-on-receptacle prior of the
//! `commonsense_mapper`, counted over the training houses (see [`crate::prior`]).

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};

use crate::prior::{fit, to_file_text, TEST_REFUSED};
use crate::scene::Split;
use crate::world::SceneLibrary;

#[derive(clap::Args, Debug)]
pub struct FitArgs {
    /// Houses to count: `train` (or `other`); the test houses are never used.
    #[arg(long)]
    pub split: String,
    /// The prior file to write (e.g. scenes/prior.toml).
    #[arg(long)]
    pub out: PathBuf,
}

pub fn fit_command(root: &Path, a: &FitArgs) -> Result<()> {
    let split = match a.split.as_str() {
        "train" => Split::Train,
        "other" => Split::Other,
        "test" => bail!("--split test: {TEST_REFUSED}"),
        s => bail!("--split: unknown split `{s}`; use --split train"),
    };
    let lib = SceneLibrary::open(root)?;
    let prior = fit(&lib, split)?;
    std::fs::write(&a.out, to_file_text(&prior))
        .with_context(|| format!("writing {}", a.out.display()))?;
    println!(
        "prior over {} {} houses ({} goal × receptacle pairs) written to {}",
        prior.houses.len(),
        prior.split,
        prior.pairs.len(),
        a.out.display()
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn split_test_is_refused_before_anything_is_read() {
        let out =
            std::env::temp_dir().join(format!("navlab-prior-cmd-{}.toml", std::process::id()));
        let args = FitArgs {
            split: "test".into(),
            out: out.clone(),
        };
        // Not even a scenes folder is needed to refuse it.
        let e = fit_command(Path::new("/nonexistent"), &args)
            .unwrap_err()
            .to_string();
        assert!(e.contains("--split test"), "{e}");
        assert!(
            e.contains("the test houses are never used for fitting"),
            "{e}"
        );
        assert!(!out.exists());
        let e = fit_command(
            Path::new("/nonexistent"),
            &FitArgs {
                split: "val".into(),
                out,
            },
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("--split") && e.contains("`val`"), "{e}");
    }
}
