//! The measures of a run, listed once. Statistics, the terminal table,
//! `summary.csv` and `summary.md` iterate over [`MEASURES`]; adding a measure
//! means adding a record field, a [`Measure`] variant and its row in the `match`es
//! below — nothing in `stats` or `report` names a measure.

use super::EpisodeRecord;

/// One per-episode measure reported with a bootstrap interval.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Measure {
    /// STOP called within the success distance of a goal instance (0/1).
    Success,
    /// Success weighted by (normalised inverse) path length.
    Spl,
    /// Distance to success at the end, metres.
    Dts,
}

/// Every measure, in report order.
pub const MEASURES: [Measure; 3] = [Measure::Success, Measure::Spl, Measure::Dts];

impl Measure {
    /// Machine name: CSV columns, bootstrap stream keys.
    pub fn key(self) -> &'static str {
        match self {
            Measure::Success => "success",
            Measure::Spl => "spl",
            Measure::Dts => "dts",
        }
    }

    /// Column title in the tables.
    pub fn label(self) -> &'static str {
        match self {
            Measure::Success => "Success",
            Measure::Spl => "SPL",
            Measure::Dts => "DTS",
        }
    }

    /// The episode's value, or `None` when the episode has none to average. Success
    /// and SPL always have one (an errored episode counts with the values it ended
    /// with); DTS only when a goal was reachable from the end pose and the value
    /// is finite — any stand-in would set the mean.
    pub fn value(self, r: &EpisodeRecord) -> Option<f64> {
        match self {
            Measure::Success => Some(if r.success { 1.0 } else { 0.0 }),
            Measure::Spl => Some(r.spl),
            Measure::Dts => r.dts.filter(|d| d.is_finite()),
        }
    }

    /// Whether some episodes may have no value, so that the count behind the mean
    /// is reported beside it (`{key}_n`, `d_{key}_pairs` in the CSV).
    pub fn partial(self) -> bool {
        match self {
            Measure::Success | Measure::Spl => false,
            Measure::Dts => true,
        }
    }

    /// The note printed under the tables, for measures that need one.
    pub fn note(self) -> Option<&'static str> {
        match self {
            Measure::Dts => Some("DTS: mean over the episodes with a finite DTS."),
            Measure::Success | Measure::Spl => None,
        }
    }
}

/// One estimate per measure, indexed in [`MEASURES`] order.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PerMeasure<T>(pub [T; MEASURES.len()]);

impl<T> PerMeasure<T> {
    /// Builds each entry from its measure.
    pub fn from_fn(mut f: impl FnMut(Measure) -> T) -> Self {
        PerMeasure(MEASURES.map(&mut f))
    }

    pub fn get(&self, m: Measure) -> &T {
        &self.0[m as usize]
    }

    /// `(measure, value)` in report order.
    pub fn iter(&self) -> impl Iterator<Item = (Measure, &T)> {
        MEASURES.iter().copied().zip(self.0.iter())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_list_is_in_discriminant_order_so_get_indexes_it() {
        for (i, m) in MEASURES.iter().enumerate() {
            assert_eq!(*m as usize, i, "{m:?}");
        }
        let p = PerMeasure::from_fn(|m| m.key());
        assert_eq!(*p.get(Measure::Dts), "dts");
        let keys: Vec<&str> = p.iter().map(|(_, k)| *k).collect();
        assert_eq!(keys, ["success", "spl", "dts"]);
    }
}
