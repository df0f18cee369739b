//! CMA-ES's coordinates → the network's weights: `w = s ⊙ x`, one scale per weight.
//!
//! Scaling variables is CMA-ES's way of stating prior knowledge about their ranges (an
//! initial covariance `diag(s²)`; Hansen, "The CMA Evolution Strategy: A Tutorial", on
//! encoding variables so that one σ suits all). `s = 1` everywhere is the paper's isotropic
//! start (docs/method.md §6.10: mean 0, σ0 = 0.5). The one scale offered is for the
//! weights from the EMG inputs into the hidden layer: with `iemgmax` on the loudest frame,
//! the features of a contraction and of rest differ by only ~0.3–0.4 of their [-1, 1]
//! range, while a hidden neuron also sums 5 touch inputs of full range (and, in the full
//! wiring, 30 recurrent states), so with equal scales a random network hardly reacts to
//! the EMG. The recipe's p95 calibration (docs/training.md) does the same job without it.
use myogrip_shared::network::Topology;

#[derive(Clone, Debug, PartialEq)]
pub struct Encoding {
    scale: Vec<f64>,
}

impl Encoding {
    /// `emg_scale` on the first `channels` weights of every hidden row (storage order of
    /// `shared::network`: hidden rows `[inputs | previous hidden | bias]`, then the output
    /// rows), 1 elsewhere.
    pub fn new(topology: Topology, channels: u8, emg_scale: f64) -> anyhow::Result<Encoding> {
        if !(emg_scale.is_finite() && emg_scale > 0.0) {
            anyhow::bail!("EMG weight scale {emg_scale}: must be positive and finite");
        }
        let mut scale = vec![1.0; topology.param_count()];
        let row = topology.hidden_row_len();
        for h in 0..usize::from(topology.hidden) {
            for c in 0..usize::from(channels) {
                scale[h * row + c] = emg_scale;
            }
        }
        Ok(Encoding { scale })
    }

    /// The point whose weights are `w` (the inverse of [`Encoding::decode`]).
    pub fn encode(&self, w: &[f64]) -> Vec<f64> {
        w.iter().zip(&self.scale).map(|(w, s)| w / s).collect()
    }

    /// The weights of point `x`.
    pub fn decode(&self, x: &[f64]) -> Vec<f64> {
        x.iter().zip(&self.scale).map(|(x, s)| x * s).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_the_emg_columns_of_the_hidden_rows_are_scaled() {
        let t = Topology::DEFAULT;
        let e = Encoding::new(t, 3, 4.0).unwrap();
        let w = e.decode(&vec![1.0; t.param_count()]);
        let row = t.hidden_row_len();
        assert_eq!(&w[..4], &[4.0, 4.0, 4.0, 1.0]);
        assert_eq!(&w[row..row + 4], &[4.0, 4.0, 4.0, 1.0]);
        let scaled = w.iter().filter(|&&v| v == 4.0).count();
        assert_eq!(scaled, 30 * 3);
        let w = [0.75, -3.0, 2.5, 1.0];
        assert_eq!(e.decode(&e.encode(&w)), w);
        assert!(Encoding::new(t, 3, 0.0).is_err());
        assert_eq!(
            Encoding::new(t, 3, 1.0).unwrap().decode(&[0.5, -2.0]),
            [0.5, -2.0]
        );
    }
}
