//! Held-out metrics: average precision per class over all cells.

/// Average precision of `scores` against 0/1 `labels`: cells sorted by descending
/// score, AP = (1 / N⁺) Σ over positives of the precision at that positive's rank.
/// `None` when there is no positive.
pub fn average_precision(scores: &[f32], labels: &[u8]) -> Option<f64> {
    assert_eq!(scores.len(), labels.len());
    let n_pos = labels.iter().filter(|&&l| l != 0).count();
    if n_pos == 0 {
        return None;
    }
    let mut order: Vec<u32> = (0..scores.len() as u32).collect();
    order.sort_unstable_by(|&a, &b| {
        scores[b as usize]
            .partial_cmp(&scores[a as usize])
            .unwrap_or(std::cmp::Ordering::Equal)
            .then(a.cmp(&b))
    });
    let (mut tp, mut sum) = (0usize, 0f64);
    for (rank, &i) in order.iter().enumerate() {
        if labels[i as usize] != 0 {
            tp += 1;
            sum += tp as f64 / (rank + 1) as f64;
        }
    }
    Some(sum / n_pos as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ap_of_simple_rankings() {
        // Perfect ranking.
        assert_eq!(average_precision(&[0.9, 0.1, 0.8], &[1, 0, 1]), Some(1.0));
        // Positives at ranks 1 and 3: (1/1 + 2/3) / 2.
        let ap = average_precision(&[0.9, 0.8, 0.7], &[1, 0, 1]).unwrap();
        assert!((ap - (1.0 + 2.0 / 3.0) / 2.0).abs() < 1e-12);
        assert_eq!(average_precision(&[0.5, 0.2], &[0, 0]), None);
    }
}
