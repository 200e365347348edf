//! The two optimisation stages of the fit (thesis 4.3.1; choices argued in the parent module's
//! doc): differential evolution in log10 space, then a bounded Levenberg–Marquardt.

use nalgebra::{DMatrix, DVector};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use super::super::{ElementParams, FootAnkleModel, ModelError};
use super::{FitError, FitSettings, LOG_FLOOR, Objective};

/// DE/rand/1/bin in log10 space; returns the best vector and the number of evaluations.
pub(super) fn differential_evolution<F: Fn(&[f64; 16]) -> f64 + Sync>(
    eval: &F,
    s: &FitSettings,
    generation_done: &dyn Fn(usize, usize),
) -> ([f64; 16], usize) {
    let mut rng = ChaCha8Rng::seed_from_u64(s.seed);
    let lo: [f64; 16] = std::array::from_fn(|i| s.lower[i].max(LOG_FLOOR).log10());
    let hi: [f64; 16] = std::array::from_fn(|i| s.upper[i].log10());
    let to_params = |x: &[f64; 16]| -> [f64; 16] { std::array::from_fn(|i| 10f64.powf(x[i])) };
    let mut pop: Vec<[f64; 16]> = (0..s.population)
        .map(|_| std::array::from_fn(|i| lo[i] + (hi[i] - lo[i]) * rng.random::<f64>()))
        .collect();
    let mut cost: Vec<f64> = pop.par_iter().map(|x| eval(&to_params(x))).collect();
    let mut evaluations = pop.len();
    let np = s.population;
    for generation in 0..s.generations {
        // Draw every trial first (sequential RNG), then evaluate in parallel.
        let trials: Vec<[f64; 16]> = (0..np)
            .map(|i| {
                let pick = |rng: &mut ChaCha8Rng, not: &[usize]| loop {
                    let r = rng.random_range(0..np);
                    if !not.contains(&r) {
                        break r;
                    }
                };
                let a = pick(&mut rng, &[i]);
                let b = pick(&mut rng, &[i, a]);
                let c = pick(&mut rng, &[i, a, b]);
                let forced = rng.random_range(0..16);
                std::array::from_fn(|d| {
                    let cross = rng.random::<f64>() < s.crossover || d == forced;
                    if cross {
                        let v = pop[a][d] + s.differential_weight * (pop[b][d] - pop[c][d]);
                        // Reflect into the box, then clamp (a far overshoot).
                        let v = if v < lo[d] {
                            2.0 * lo[d] - v
                        } else if v > hi[d] {
                            2.0 * hi[d] - v
                        } else {
                            v
                        };
                        v.clamp(lo[d], hi[d])
                    } else {
                        pop[i][d]
                    }
                })
            })
            .collect();
        let trial_cost: Vec<f64> = trials.par_iter().map(|x| eval(&to_params(x))).collect();
        evaluations += np;
        for i in 0..np {
            if trial_cost[i] <= cost[i] {
                pop[i] = trials[i];
                cost[i] = trial_cost[i];
            }
        }
        generation_done(generation + 1, s.generations);
    }
    let best = (0..np)
        .min_by(|&a, &b| cost[a].total_cmp(&cost[b]))
        .unwrap_or(0);
    (to_params(&pop[best]), evaluations)
}

/// Levenberg–Marquardt in `z` with `p = p0 (1 + ½ sin z)` (box `[p0/2, 3p0/2]`). Returns the
/// parameters, iterations and evaluations.
pub(super) fn bounded_lm(
    template: &FootAnkleModel,
    objective: &Objective,
    p0: &[f64; 16],
    max_iter: usize,
) -> Result<([f64; 16], usize, usize), FitError> {
    let to_p = |z: &DVector<f64>| -> [f64; 16] {
        std::array::from_fn(|i| p0[i] * (1.0 + 0.5 * z[i].sin()))
    };
    let res = |z: &DVector<f64>| -> Option<DVector<f64>> {
        let m = template
            .with_elements(&ElementParams::from_array(&to_p(z)))
            .ok()?;
        let r = objective.residuals(&m).ok()?;
        r.iter()
            .all(|v| v.is_finite())
            .then(|| DVector::from_vec(r))
    };
    let mut z = DVector::<f64>::zeros(16);
    let mut r = res(&z).ok_or(FitError::Model(ModelError::Singular { freq_hz: f64::NAN }))?;
    let mut evals = 1usize;
    let mut cost = r.norm_squared();
    let mut lambda = 1e-3;
    let mut iters = 0;
    for _ in 0..max_iter {
        iters += 1;
        let h = 1e-7;
        let mut jac = DMatrix::<f64>::zeros(r.len(), 16);
        for j in 0..16 {
            let mut zj = z.clone();
            zj[j] += h;
            evals += 1;
            if let Some(rj) = res(&zj) {
                jac.set_column(j, &((rj - &r) / h));
            }
        }
        let jtj = jac.transpose() * &jac;
        let g = jac.transpose() * &r;
        let mut improved = false;
        while lambda < 1e12 {
            let mut a = jtj.clone();
            for i in 0..16 {
                // Marquardt scaling; the tiny floor keeps columns of zero-valued parameters
                // (p0 = 0, no effect) from making the system singular.
                a[(i, i)] += lambda * jtj[(i, i)].max(1e-12 * jtj.diagonal().max().max(1e-300));
            }
            let Some(delta) = a.lu().solve(&(-&g)) else {
                lambda *= 10.0;
                continue;
            };
            let z_new = &z + &delta;
            evals += 1;
            match res(&z_new) {
                Some(r_new) if r_new.norm_squared() < cost => {
                    let new_cost = r_new.norm_squared();
                    let rel = (cost - new_cost) / cost.max(1e-300);
                    z = z_new;
                    r = r_new;
                    cost = new_cost;
                    lambda = (lambda / 3.0).max(1e-12);
                    improved = rel > 1e-12;
                    break;
                }
                _ => lambda *= 4.0,
            }
        }
        if !improved {
            break;
        }
    }
    Ok((to_p(&z), iters, evals))
}
