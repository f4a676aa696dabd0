//! The map the check gives exploration policies and planners.

use navlab_plugin_api::abi_stable::std_types::RSlice;
use navlab_plugin_api::MapView;

/// The map given to exploration policies and planners: `side × side` cells of 5 cm
/// centred on the episode start; explored and free within 2.5 m of the start,
/// unexplored beyond (so that there are frontiers), and a wall 1 m behind the start.
/// Built by [`synthetic_map`]; [`synthetic_view`] borrows it as a `MapView`.
pub struct SyntheticMap {
    pub side: u32,
    pub channels: u32,
    pub resolution: f32,
    pub obstacle: Vec<f32>,
    pub explored: Vec<f32>,
    pub semantic: Vec<f32>,
    /// The written window (`MapView::bounds`): every explored or obstacle cell.
    pub bounds: [u32; 4],
}

pub fn synthetic_map(channels: u32) -> SyntheticMap {
    let side = 160u32;
    let res = 0.05f32;
    let n = (side * side) as usize;
    let mut obstacle = vec![0.0; n];
    let mut explored = vec![0.0; n];
    let half = side as f32 * res / 2.0;
    let mut bounds = [side, side, 0, 0];
    for j in 0..side {
        for i in 0..side {
            let x = -half + (i as f32 + 0.5) * res;
            let y = -half + (j as f32 + 0.5) * res;
            let k = (j * side + i) as usize;
            if x * x + y * y <= 2.5 * 2.5 {
                explored[k] = 1.0;
            }
            if (-1.1..-1.0).contains(&x) && y.abs() <= 1.5 {
                obstacle[k] = 1.0;
            }
            if explored[k] > 0.0 || obstacle[k] > 0.0 {
                bounds = [
                    bounds[0].min(i),
                    bounds[1].min(j),
                    bounds[2].max(i + 1),
                    bounds[3].max(j + 1),
                ];
            }
        }
    }
    SyntheticMap {
        side,
        channels,
        resolution: res,
        obstacle,
        explored,
        semantic: vec![0.0; n * channels as usize],
        bounds,
    }
}

pub fn synthetic_view(m: &SyntheticMap) -> MapView<'_> {
    let half = m.side as f32 * m.resolution / 2.0;
    MapView {
        width: m.side,
        height: m.side,
        channels: m.channels,
        resolution: m.resolution,
        origin: [-half, -half],
        obstacle: RSlice::from_slice(&m.obstacle),
        explored: RSlice::from_slice(&m.explored),
        semantic: RSlice::from_slice(&m.semantic),
        bounds: m.bounds,
    }
}
