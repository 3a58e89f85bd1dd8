//! Is a sampled reference smooth enough to invert? The feedforward
//! differentiates it four times, so a jump or a kink that a path file can hold
//! (a glitch, a dropped sample, a seam between segments) becomes a torque of
//! millions of N m. This finds the samples where the fourth difference of an
//! output stands far above the rest of the path.

use flexdae_model::wrap_angle;
use nalgebra::SVector;

/// A sample whose fourth difference is out of line.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RoughSample {
    /// Index of the sample at the centre of the difference.
    pub index: usize,
    /// Which output.
    pub output: usize,
    /// `|Delta^4 z|` there.
    pub fourth_difference: f64,
    /// What the path typically has (its 95th percentile, or the rounding floor).
    pub typical: f64,
}

/// How many times the typical fourth difference counts as rough.
pub const ROUGHNESS_FACTOR: f64 = 1e3;

/// Largest fourth differences left out of "typical" whatever the length:
/// the five a glitch spreads over, twice.
const IGNORED_LARGEST: usize = 10;

/// Output `output` of every sample; an angle's unwrapped, each sample the
/// short way round from the one before (a roll that passes `+-pi` reads as
/// one smooth turn, not a jump of `2 pi`).
fn series<const M: usize>(z: &[SVector<f64, M>], output: usize, angle: bool) -> Vec<f64> {
    let mut previous = z[0][output];
    z.iter()
        .map(|v| {
            if angle {
                previous += wrap_angle(v[output] - previous);
            } else {
                previous = v[output];
            }
            previous
        })
        .collect()
}

/// The rough samples of `z` (every output, centred fourth differences),
/// worst first; the outputs flagged in `angle_output` are angles.
pub fn rough_samples<const M: usize>(z: &[SVector<f64, M>], angle_output: &[bool; M]) -> Vec<RoughSample> {
    if z.len() < 5 {
        return Vec::new();
    }
    let (mut rough, floor) = (Vec::new(), rounding_floor(z));
    for (output, &angle) in angle_output.iter().enumerate() {
        let (d4, typical) = fourth_differences(z, output, angle, floor);
        for (k, value) in d4.iter().enumerate() {
            if *value > ROUGHNESS_FACTOR * typical {
                rough.push(RoughSample { index: k + 2, output, fourth_difference: *value, typical });
            }
        }
    }
    rough.sort_by(|a, b| (b.fourth_difference / b.typical).total_cmp(&(a.fourth_difference / a.typical)));
    rough
}

/// Of the samples within `reach` of sample `index`, the one whose fourth
/// difference stands out most against its output's typical: what a torque
/// peak there follows. `None` with fewer than five samples.
pub fn roughest_near<const M: usize>(z: &[SVector<f64, M>], angle_output: &[bool; M], index: usize, reach: usize) -> Option<RoughSample> {
    if z.len() < 5 {
        return None;
    }
    let (from, to) = (index.saturating_sub(reach).max(2), (index + reach).min(z.len() - 3));
    let (mut roughest, floor) = (None::<RoughSample>, rounding_floor(z));
    for (output, &angle) in angle_output.iter().enumerate() {
        let (d4, typical) = fourth_differences(z, output, angle, floor);
        for k in from..=to {
            let sample = RoughSample { index: k, output, fourth_difference: d4[k - 2], typical };
            if roughest.is_none_or(|r| sample.fourth_difference / typical > r.fourth_difference / r.typical) {
                roughest = Some(sample);
            }
        }
    }
    roughest
}

/// The reference's own rounding through the stencil 1 -4 6 -4 1.
fn rounding_floor<const M: usize>(z: &[SVector<f64, M>]) -> f64 {
    16.0 * 8.0 * f64::EPSILON * z.iter().fold(1.0_f64, |m, v| m.max(v.amax()))
}

/// The centred fourth differences of output `output` (of samples `2 ..
/// len - 2`, at least five samples) and what the path typically has: their
/// 95th percentile, at least [`IGNORED_LARGEST`] below the top (a short
/// path would otherwise take a glitch's own footprint for typical), or the
/// rounding `floor`.
fn fourth_differences<const M: usize>(z: &[SVector<f64, M>], output: usize, angle: bool, floor: f64) -> (Vec<f64>, f64) {
    let d4: Vec<f64> = series(z, output, angle).windows(5).map(|w| (w[0] - 4.0 * w[1] + 6.0 * w[2] - 4.0 * w[3] + w[4]).abs()).collect();
    let mut sorted = d4.clone();
    sorted.sort_by(f64::total_cmp);
    let skip = (sorted.len() / 20).max(IGNORED_LARGEST);
    let typical = sorted[(sorted.len() - 1).saturating_sub(skip)].max(floor);
    (d4, typical)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::path::CirclePath;
    use crate::profile::SnapProfile;
    use nalgebra::{Vector2, Vector3};

    fn circle(h: f64) -> Vec<Vector2<f64>> {
        let profile = SnapProfile::new(2.0 * std::f64::consts::PI, 20.0, 600.0, 1.0 / 30.0).unwrap();
        let path = CirclePath::through(Vector3::new(2.2, 0.0, 0.3), Vector3::new(-1.0, 0.0, 0.0), Vector3::new(0.0, 0.0, 1.0), 0.025, profile);
        (0..(0.9 / h) as usize)
            .map(|k| {
                let p = path.at(k as f64 * h)[0];
                Vector2::new(p.x, p.z)
            })
            .collect()
    }

    #[test]
    fn the_paper_circle_is_smooth_enough_and_a_glitch_is_not() {
        // the snap jumps of the paper's profile are allowed: its derivatives up to the third are continuous
        let z = circle(0.0005);
        assert!(rough_samples(&z, &[false; 2]).is_empty(), "{:?}", rough_samples(&z, &[false; 2]).first());
        // a 1 mm glitch at one sample, and a 1 um one
        for (size, at) in [(1e-3, 700), (1e-6, 300)] {
            let mut glitched = z.clone();
            glitched[at].x += size;
            let rough = rough_samples(&glitched, &[false; 2]);
            assert!(rough.first().is_some_and(|r| r.index == at && r.output == 0), "{size}: {:?}", rough.first());
        }
    }

    /// The paper's circle (its snap jumps) has no sample that stands out
    /// ten times its typical; a step of 500 m/s^3 in the jerk on it stands
    /// out near the step, not rough enough to refuse.
    #[test]
    fn a_step_in_the_jerk_stands_out_where_it_is() {
        let h = 0.0005;
        let z = circle(h);
        let middle = z.len() / 2;
        let smooth = roughest_near(&z, &[false; 2], middle, z.len()).expect("samples");
        let step = 900;
        let jerked: Vec<Vector2<f64>> =
            z.iter().enumerate().map(|(k, v)| v + Vector2::new(500.0 * (k.saturating_sub(step) as f64 * h).powi(3) / 6.0, 0.0)).collect();
        let near = roughest_near(&jerked, &[false; 2], step + 3, 4).expect("samples");
        println!(
            "paper circle: {:.1} times, jerk step: {:.1} times at sample {}",
            smooth.fourth_difference / smooth.typical,
            near.fourth_difference / near.typical,
            near.index
        );
        assert!(smooth.fourth_difference < 10.0 * smooth.typical);
        assert!(near.fourth_difference > 10.0 * near.typical && near.index.abs_diff(step) <= 2 && near.output == 0);
        assert!(rough_samples(&jerked, &[false; 2]).is_empty());
    }

    #[test]
    fn a_glitch_in_a_short_reference_at_rest_is_rough() {
        let mut z = vec![Vector2::new(2.2, 0.3); 50];
        z[20].x += 1e-3;
        assert!(rough_samples(&z, &[false; 2]).first().is_some_and(|r| r.index == 20), "{:?}", rough_samples(&z, &[false; 2]).first());
    }

    /// A roll turning smoothly through `pi`, written in `[-pi, pi]` as an
    /// orientation output is: one smooth turn, while as a length it jumps;
    /// a glitch on it is still found.
    #[test]
    fn an_angle_through_pi_is_smooth_and_a_glitch_on_it_is_not() {
        use crate::profile::Motion;
        use std::f64::consts::PI;
        let profile = crate::profile::PolynomialStep::new(0.2, 0.5, 6);
        let z: Vec<Vector2<f64>> = (0..1000).map(|k| Vector2::new(2.2, wrap_angle(PI - 0.1 + profile.at(k as f64 * 0.0005)[0]))).collect();
        assert!(z.iter().any(|v| v.y > 3.0) && z.iter().any(|v| v.y < -3.0));
        assert!(rough_samples(&z, &[false, true]).is_empty(), "{:?}", rough_samples(&z, &[false, true]).first());
        assert!(rough_samples(&z, &[false, false]).first().is_some_and(|r| r.output == 1));
        let mut glitched = z.clone();
        glitched[600].y = wrap_angle(glitched[600].y + 1e-3);
        assert!(rough_samples(&glitched, &[false, true]).first().is_some_and(|r| r.index == 600 && r.output == 1));
    }

    #[test]
    fn a_path_at_rest_is_smooth_down_to_rounding() {
        let z = vec![Vector2::new(2.2, 0.3); 100];
        assert!(rough_samples(&z, &[false; 2]).is_empty());
    }
}
