//! The `navlab` binary: argument parsing and dispatch only. Every command's work is
//! in the library (`navlab::commands`).

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use navlab::commands;

#[derive(Parser)]
#[command(name = "navlab", version, about = "Object-goal navigation workbench")]
struct Cli {
    /// The scenes folder (class list, affinity table, detector rates, houses).
    /// Default: $NAVLAB_SCENES, else ./scenes, else the workspace's scenes/.
    #[arg(long, global = true)]
    scenes: Option<PathBuf>,
    /// An extra folder to load plugin libraries from, searched before
    /// NAVLAB_PLUGIN_PATH and the binary's folder (repeatable).
    #[arg(long = "plugin-dir", value_name = "DIR", global = true)]
    plugin_dirs: Vec<PathBuf>,
    /// A folder of goal-policy scripts, searched first for a baseline's
    /// `goal_policy` name, before $NAVLAB_SCRIPTS_PATH, the experiment's own
    /// goal_policies/ and the shipped ones (repeatable).
    #[arg(long = "scripts", value_name = "DIR", global = true)]
    script_dirs: Vec<PathBuf>,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Houses: list, draw, generate.
    Scenes {
        #[command(subcommand)]
        command: ScenesCommand,
    },
    /// Episode sets: generate, summarise.
    Episodes {
        #[command(subcommand)]
        command: EpisodesCommand,
    },
    /// Render the sensors at one pose: rgb.png, depth.png (16-bit mm),
    /// instances.png (16-bit ids), detections.png.
    Render(commands::render::RenderArgs),
    /// Training samples for the contextual mapper (train houses only).
    Dataset(commands::dataset::DatasetArgs),
    /// The commonsense object-on-receptacle prior of the commonsense_mapper.
    Prior {
        #[command(subcommand)]
        command: PriorCommand,
    },
    /// Run every baseline of an experiment on the same episodes and compare them.
    Run(commands::run::RunArgs),
    /// Join the shard folders of one run (`run --shard I/N`) into what a single
    /// run writes; refuses shards of different runs, duplicates and gaps.
    Merge(commands::merge::MergeArgs),
    /// DIR/report.html: one self-contained page (tables, charts, episode
    /// pictures) for the output folder of `navlab run` or `navlab merge`.
    Report(commands::report::ReportArgs),
    /// Slurm job arrays: write (and submit) one shard per array task plus a merge
    /// job, or say how far the shards of such a run got.
    Slurm(commands::slurm::SlurmArgs),
    /// The goal policies a `goal_policy` name can refer to, in search order, with
    /// the first line of each script.
    Policies {
        /// Also search the goal_policies/ folder of this experiment.
        #[arg(long)]
        experiment: Option<PathBuf>,
    },
    /// Start a plugin crate (mapper, exploration, planner) or a goal-policy script
    /// that builds and passes its tests as written.
    New(commands::new::NewArgs),
    /// Run one episode of one baseline and draw its maps and trajectory.
    Episode(commands::episode::EpisodeArgs),
    /// Plugin components: list what loads (and what does not, and why), or check
    /// a plugin library against the interface's contracts.
    Plugins {
        #[command(subcommand)]
        command: Option<PluginsCommand>,
    },
}

#[derive(Subcommand)]
enum PluginsCommand {
    /// One component's role, library and parameters (type, default, doc).
    Show {
        /// The component's name (`semantic_mapper`, `frontier`, …).
        name: String,
    },
    /// Conformance check of one library: builds each component with default
    /// parameters and runs it through a short episode; exits non-zero on failure.
    Check {
        /// The plugin library file (lib<name>.so).
        path: PathBuf,
        /// House file to run in. Default: the workspace's two-room fixture, else the
        /// first house of the scenes folder.
        #[arg(long)]
        scene: Option<PathBuf>,
        #[arg(long, default_value_t = navlab::conformance::DEFAULT_CHECK_STEPS)]
        steps: u32,
    },
}

#[derive(Subcommand)]
enum PriorCommand {
    /// Count, over the houses of a split (never test), how often each receptacle
    /// class holds each small goal class, and write the prior file.
    Fit(commands::prior::FitArgs),
}

#[derive(Subcommand)]
enum ScenesCommand {
    /// Name, split, rooms, objects by group and free area of every house.
    List {
        /// A Markdown table with rooms by type and objects by class instead.
        #[arg(long)]
        markdown: bool,
    },
    /// A top-down picture of a house with a legend.
    Show {
        name: String,
        #[arg(long)]
        out: PathBuf,
        /// Pixels per metre.
        #[arg(long, default_value_t = 40.0)]
        scale: f64,
    },
    /// Generate validated houses from a seed.
    Generate(commands::scenes::GenerateArgs),
}

#[derive(Subcommand)]
enum EpisodesCommand {
    /// Draw an episode set over the houses of a split.
    Generate(commands::episodes::GenerateArgs),
    /// Episodes per house and goal group of a set.
    Show { set: String },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = (|| -> anyhow::Result<()> {
        // Only the commands that need houses look for the scenes folder.
        let root = || commands::scenes_root(cli.scenes.as_deref());
        match cli.command {
            Command::Scenes { command } => match command {
                ScenesCommand::List { markdown } => commands::scenes::list(&root()?, markdown),
                ScenesCommand::Show { name, out, scale } => {
                    commands::scenes::show(&root()?, &name, &out, scale)
                }
                ScenesCommand::Generate(args) => commands::scenes::generate(&root()?, &args),
            },
            Command::Episodes { command } => match command {
                EpisodesCommand::Generate(args) => commands::episodes::generate(&root()?, &args),
                EpisodesCommand::Show { set } => commands::episodes::show(&root()?, &set),
            },
            Command::Render(args) => commands::render::render(&root()?, &args),
            Command::Plugins { command } => match command {
                None => commands::plugins::list(&cli.plugin_dirs),
                Some(PluginsCommand::Show { name }) => {
                    commands::plugins::show(&cli.plugin_dirs, &name)
                }
                Some(PluginsCommand::Check { path, scene, steps }) => {
                    let opts = navlab::conformance::CheckOptions {
                        scene,
                        steps,
                        ..Default::default()
                    };
                    commands::plugins::check_command(&root()?, &path, &opts)
                }
            },
            Command::Prior { command } => match command {
                PriorCommand::Fit(args) => commands::prior::fit_command(&root()?, &args),
            },
            Command::Dataset(args) => commands::dataset::dataset(&root()?, &args),
            Command::Run(args) => {
                commands::run::run(&root()?, &args, &cli.plugin_dirs, &cli.script_dirs)
            }
            Command::Policies { experiment } => {
                commands::policies::list(experiment.as_deref(), &cli.script_dirs)
            }
            Command::Merge(args) => commands::merge::merge(&args),
            Command::New(args) => commands::new::new(&args),
            Command::Report(args) => commands::report::report(
                &args,
                cli.scenes.as_deref(),
                &cli.plugin_dirs,
                &cli.script_dirs,
            ),
            Command::Slurm(args) => {
                commands::slurm::slurm(&root, &args, &cli.plugin_dirs, &cli.script_dirs)
            }
            Command::Episode(args) => {
                commands::episode::episode(&root()?, &args, &cli.plugin_dirs, &cli.script_dirs)
            }
        }
    })();
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            // A run that wrote its results but had errored episodes is told apart
            // from one that could not run.
            if e.is::<commands::run::ErroredEpisodes>() {
                ExitCode::from(commands::run::ErroredEpisodes::EXIT_CODE)
            } else {
                ExitCode::FAILURE
            }
        }
    }
}
