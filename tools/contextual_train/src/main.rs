use clap::Parser;

fn main() -> anyhow::Result<()> {
    let args = contextual_train::run::Args::parse();
    contextual_train::run::run(&args)
}
