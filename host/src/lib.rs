//! navlab host library: the simulator, ground truth, metrics and everything the
//! `navlab` binary glues together.

pub mod commands;
pub mod conformance;
pub mod dataset;
pub mod episodes;
pub mod eval;
pub mod imaging;
pub mod plugins;
pub mod prior;
pub mod report;
pub mod runtime;
pub mod scene;
pub mod script;
pub mod sim;
pub mod truth;
pub mod world;
