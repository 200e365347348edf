//! Tests of `src/sim/plant/channels.rs` (`deltatwin::sim::plant::channels`).

/// The unit tests of `src/sim/plant/channels.rs`, moved here so that the crate's tests are one binary
/// (issue 11); they use its public API.
mod unit {
    use deltatwin::sim::plant::channels::{AccelChannel, ForceChannel};

    use deltatwin::signal::resample::Decimator;

    /// The streamed accelerometer equals the batch computation (second differences of the whole
    /// record, end samples copied, then decimated) bit for bit.
    #[test]
    fn accel_channel_equals_batch_second_difference() {
        let dt = 1.0 / 16384.0;
        let dec = Decimator::new(16).unwrap();
        for n in [1usize, 2, 3, 17, 1000, 4097] {
            let x: Vec<f64> = (0..n)
                .map(|i| (i as f64 * dt * 37.0).sin() * 1e-3 + 1e-9 * (i % 5) as f64)
                .collect();
            let mut a = vec![0.0; n];
            for j in 1..n.saturating_sub(1) {
                a[j] = (x[j + 1] - 2.0 * x[j] + x[j - 1]) / (dt * dt);
            }
            if n >= 3 {
                a[n - 1] = a[n - 2];
            }
            let batch = dec.apply(&a);
            let mut ch = AccelChannel::new(&dec, dt);
            x.iter().for_each(|&v| ch.push(v));
            let streamed = ch.finish().finish();
            assert_eq!(batch.len(), streamed.len(), "n = {n}");
            for (u, v) in batch.iter().zip(&streamed) {
                assert_eq!(u.to_bits(), v.to_bits(), "n = {n}");
            }
        }
    }

    /// A force read after step `k` (1-based) is sample `k − 1`; the last sample copies its
    /// neighbour, so `n` steps give `n + 1` samples as the accelerometers: the streamed channel
    /// equals the batch filter of `[f_1 … f_n, f_n]` bit for bit (0 alone without a step).
    #[test]
    fn force_channel_stamps_a_steps_force_at_its_start() {
        let dec = Decimator::new(16).unwrap();
        for n in [0usize, 1, 2, 17, 1000, 4097] {
            let f: Vec<f64> = (1..=n).map(|k| (k as f64 * 0.01).cos() * 300.0).collect();
            let mut expected = f.clone();
            expected.push(f.last().copied().unwrap_or(0.0));
            let batch = dec.apply(&expected);
            let mut ch = ForceChannel::new(&dec);
            f.iter().for_each(|&v| ch.push_after_step(v));
            let streamed = ch.finish().finish();
            assert_eq!(batch.len(), streamed.len(), "n = {n}");
            for (u, v) in batch.iter().zip(&streamed) {
                assert_eq!(u.to_bits(), v.to_bits(), "n = {n}");
            }
        }
    }
}
