//! The log-odds fusion into the global belief map, shared with the
//! `commonsense_mapper`: it lives in [`nav_common::belief`] (see there for the
//! update rule and how a prediction's square is resampled onto the global grid).

pub use nav_common::belief::{logit, sigmoid, update, BeliefMap};
