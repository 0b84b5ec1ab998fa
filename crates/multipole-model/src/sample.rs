//! Random samples for sweeps: `sweep x random uniform(lo, hi) points N seed S;`, `normal(mean,
//! sd)`, `lognormal(mu, sigma)` (the mean and standard deviation of `ln x`), and Latin
//! hypercubes (`sample lhs points N seed S { x in [a, b]; ... }`).
//!
//! The numbers are the same for a seed on every machine: the generator is ChaCha20 (its stream
//! is fixed by its specification; `rand_chacha` seeds it from a `u64` by a fixed expansion),
//! one stream per variable of a sample; a uniform number in (0, 1) is the top 53 bits of a
//! `u64` plus half a unit; the normal transform is Box and Muller's, with `libm`'s `log`,
//! `sqrt`, `cos` and `exp` (a port of musl's, the same bits on every platform).

use rand_chacha::ChaCha20Rng;
use rand_chacha::rand_core::{RngCore, SeedableRng};

/// A distribution of a random sweep.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Distribution {
    Uniform { lo: f64, hi: f64 },
    Normal { mean: f64, sd: f64 },
    LogNormal { mu: f64, sigma: f64 },
}

impl Distribution {
    /// The names as written.
    pub const NAMES: [&'static str; 3] = ["uniform", "normal", "lognormal"];

    pub fn new(name: &str, a: f64, b: f64) -> Option<Distribution> {
        Some(match name {
            "uniform" => Distribution::Uniform { lo: a, hi: b },
            "normal" => Distribution::Normal { mean: a, sd: b },
            "lognormal" => Distribution::LogNormal { mu: a, sigma: b },
            _ => return None,
        })
    }
}

/// The generator of variable `stream` of a sample with `seed`.
fn generator(seed: u32, stream: u64) -> ChaCha20Rng {
    let mut rng = ChaCha20Rng::seed_from_u64(u64::from(seed));
    rng.set_stream(stream);
    rng
}

/// A uniform number in (0, 1), never 0 or 1.
fn unit(rng: &mut ChaCha20Rng) -> f64 {
    ((rng.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64
}

/// A standard normal number (Box and Muller; one of each pair is used, so that every draw
/// takes two uniforms).
fn standard_normal(rng: &mut ChaCha20Rng) -> f64 {
    let (u1, u2) = (unit(rng), unit(rng));
    libm::sqrt(-2.0 * libm::log(u1)) * libm::cos(2.0 * std::f64::consts::PI * u2)
}

/// `n` independent draws of `dist` for variable `stream` of a sample with `seed`.
pub fn draws(dist: Distribution, n: usize, seed: u32, stream: u64) -> Vec<f64> {
    let mut rng = generator(seed, stream);
    (0..n)
        .map(|_| match dist {
            Distribution::Uniform { lo, hi } => lo + unit(&mut rng) * (hi - lo),
            Distribution::Normal { mean, sd } => mean + sd * standard_normal(&mut rng),
            Distribution::LogNormal { mu, sigma } => {
                libm::exp(mu + sigma * standard_normal(&mut rng))
            }
        })
        .collect()
}

/// A Latin hypercube of `n` points over the ranges: for each variable, one value in each of
/// the `n` equal strata of its range, the strata in an order of their own (Fisher and Yates),
/// uniform within a stratum.
pub fn latin_hypercube(ranges: &[(f64, f64)], n: usize, seed: u32) -> Vec<Vec<f64>> {
    ranges
        .iter()
        .enumerate()
        .map(|(v, &(lo, hi))| {
            let mut rng = generator(seed, v as u64);
            let mut order: Vec<usize> = (0..n).collect();
            for i in (1..n).rev() {
                let j = (rng.next_u64() % (i as u64 + 1)) as usize;
                order.swap(i, j);
            }
            order
                .iter()
                .map(|&k| lo + (k as f64 + unit(&mut rng)) / n as f64 * (hi - lo))
                .collect()
        })
        .collect()
}

pub use multipole_runtime::summary::quantile;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_same_seed_gives_the_same_sample_and_another_another() {
        let d = Distribution::Normal { mean: 1.0, sd: 0.1 };
        assert_eq!(draws(d, 100, 7, 0), draws(d, 100, 7, 0));
        assert_ne!(draws(d, 100, 7, 0), draws(d, 100, 8, 0));
        assert_ne!(draws(d, 100, 7, 0), draws(d, 100, 7, 1), "streams differ");
    }

    #[test]
    fn samples_have_their_distributions_moments() {
        let n = 20_000;
        let mean_sd = |x: &[f64]| {
            let m = x.iter().sum::<f64>() / x.len() as f64;
            let v = x.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / (x.len() - 1) as f64;
            (m, v.sqrt())
        };
        // Standard errors at n = 20,000: about 0.7 % of the sd for the mean.
        let (m, s) = mean_sd(&draws(Distribution::Normal { mean: 5.0, sd: 2.0 }, n, 1, 0));
        assert!((m - 5.0).abs() < 0.05 && (s - 2.0).abs() < 0.05, "{m} {s}");
        let (m, s) = mean_sd(&draws(Distribution::Uniform { lo: 2.0, hi: 4.0 }, n, 2, 0));
        assert!((m - 3.0).abs() < 0.02, "{m}");
        assert!((s - 2.0 / 12f64.sqrt()).abs() < 0.01, "{s}");
        let logs: Vec<f64> = draws(
            Distribution::LogNormal {
                mu: 1.0,
                sigma: 0.5,
            },
            n,
            3,
            0,
        )
        .iter()
        .map(|x| x.ln())
        .collect();
        let (m, s) = mean_sd(&logs);
        assert!((m - 1.0).abs() < 0.02 && (s - 0.5).abs() < 0.02, "{m} {s}");
    }

    #[test]
    fn a_latin_hypercube_has_one_point_in_every_stratum_of_every_variable() {
        let n = 50;
        let cube = latin_hypercube(&[(0.0, 1.0), (10.0, 20.0)], n, 9);
        for (v, (lo, hi)) in [(0.0, 1.0), (10.0, 20.0)].into_iter().enumerate() {
            let mut strata: Vec<usize> = cube[v]
                .iter()
                .map(|x| ((x - lo) / (hi - lo) * n as f64).floor() as usize)
                .collect();
            strata.sort_unstable();
            assert_eq!(strata, (0..n).collect::<Vec<_>>());
        }
        assert_ne!(
            cube[0],
            cube[1]
                .iter()
                .map(|x| (x - 10.0) / 10.0)
                .collect::<Vec<_>>()
        );
    }

    #[test]
    fn quantiles_interpolate_between_order_statistics() {
        let x = [1.0, 2.0, 3.0, 4.0, 5.0];
        assert_eq!(quantile(&x, 0.5), 3.0);
        assert_eq!(quantile(&x, 0.25), 2.0);
        assert_eq!(quantile(&x, 0.05), 1.2);
        assert_eq!(quantile(&x, 1.0), 5.0);
    }
}
