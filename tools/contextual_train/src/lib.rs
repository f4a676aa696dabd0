//! Training pipeline of the contextual probabilistic mapper ("Small Object
//! Navigation with Context Information"): samples from `navlab::dataset`, a candle
//! network ([`model`]), the size-normalised BCE ([`loss`]), priority-sampled
//! training rounds ([`train`]), ONNX export ([`export`]), the model card ([`card`])
//! and the loss curve ([`plot`]). The binary `contextual-train` runs it all
//! ([`run`]).

pub mod adam;
pub mod cache;
pub mod card;
pub mod conv;
pub mod data;
pub mod export;
pub mod loss;
pub mod metrics;
pub mod model;
pub mod plot;
pub mod prior_eval;
pub mod run;
pub mod train;
