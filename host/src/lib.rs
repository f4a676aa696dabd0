//! navlab host library: the simulator, ground truth, metrics and everything the
//! `navlab` binary glues together.

pub mod imaging;
pub mod scene;
pub mod sim;
pub mod truth;
