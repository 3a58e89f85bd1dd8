//! The preview's look-ahead: the arm linearised along the reference it has
//! been given, and the unstable coordinates' relation swept back from the
//! newest sample to the next one.
//!
//! At reference sample `j` the arm at rest with its tool at `Z_j` has
//! positions `q*_j`; their BDF differences are the rest path's speeds `v*_j`
//! and accelerations `a*_j`, and `q^_j` are the positions with the tool at
//! `Z_j` and the elastic rows balanced under that motion (the arm deflected
//! by the path's inertia, not vibrating). About them the elastic rows are
//! `E (M a_j + D v_j + K (q_j - q^_j)) + m_j = 0` with the tool held, `q_j -
//! q^_j = T_j eta_j` (`T_j` a basis of the null space of `dGamma/dq_a`),
//! `m_j = -E (M a*_j + D v*_j)`. Solved for `q_j`: `q_j = q^_j - G_j (sum_{i>=1}
//! E B_i (q_{j-i} - q^_j) + m_j)` with `G_j = T_j (E B_0 T_j)^-1` (independent
//! of the basis) and `B_i` the BDF's weights on `M`, `D` and `K` (as in
//! [`crate::boundary`]). Linearised about the rest positions instead, the
//! preview missed the offline torque by 1.4 % of its swing on spatial3r's
//! 20 mm move (error growing as the move squared); about `q^`, by 0.07 %.
//!
//! The bounded solution keeps the internal dynamics' unstable part from
//! growing: a relation `sum_{i<2k} U_i q_{j-i} = c` on the last `2k` samples.
//! Beyond the newest sample the reference is held, and the arm comes to rest
//! at `q*` there: the relation is pinned with the start's unstable rows and
//! the value they take at that rest. Carried back one sample at a time by
//! substituting each sample's model, errors in the pin shrink by the unstable
//! roots' growth per sample, so after the preview's `P` samples the relation
//! at the next sample is that of the path ahead. Every sample's own
//! linearisation enters, so the relation changes from sample to sample as
//! smoothly as the path does (the start's linearisation alone lets the
//! unstable part grow where the arm's configuration has moved far from it:
//! four of five non-minimum-phase industrial6 circles failed so).

use flexdae_model::{Model, State, Trig};
use flexdae_solver::RowRoles;
use flexdae_solver::linalg::Lu;
use nalgebra::{SMatrix, SVector};

/// The arm's linear model at one reference sample, about its balanced
/// positions there.
#[derive(Debug, Clone, Copy)]
pub(crate) struct RestModel<const N: usize> {
    /// Where the model is linearised, less the preview's origin: the arm
    /// deflected by the rest path's inertia ([`balanced_positions`]).
    pub rest: SVector<f64, N>,
    /// The rest positions less the origin (the rest path).
    pub still: SVector<f64, N>,
    /// `G^T`, `G = T (E B_0 T)^-1` (`N x f`, the rows of `G^T` past `f`
    /// zero): how an elastic residual moves the arm with the tool held.
    pub gain_t: SMatrix<f64, N, N>,
    /// The elastic rows of `M_a` and `D` there as columns, `(E M_a)^T` and
    /// `(E D)^T` (the columns past `f` zero), for the sweep.
    elastic_mass: SMatrix<f64, N, N>,
    elastic_damping: SMatrix<f64, N, N>,
    /// `f`, the elastic rows.
    free: usize,
    /// `[E B_0; dGamma/dq_a]`, the elastic rows of the iteration matrix and
    /// the output's slopes: near the step's Newton matrix when the sample
    /// is solved.
    pub bordered: SMatrix<f64, N, N>,
    /// What the relation's value gains through `Y = U_0 G` when the sample is
    /// substituted (the first `f` entries): `E (beta_0 / h^2 M + alpha_0 / h
    /// D) rest`, the linearisation point's share of the elastic rows, plus
    /// the elastic rows at the rest path's own motion (its BDF speed `v*` and
    /// acceleration `a*`) less `M a* + D v*`, the model's constant part.
    forcing: SVector<f64, N>,
}

/// Newton iterations of the balanced solves at a new reference sample,
/// started at the last one's (one sample along the path: two to four).
pub(crate) const REST_ITERATIONS: usize = 20;

/// The arm positions with the tool at `z` and the elastic rows balanced at
/// the given speeds and accelerations, `motion` (zero: at rest; the rest
/// path's own: deflected as the path's inertia loads it, without vibrating),
/// from `guess` (motors at `q_m`, which those rows do not read), and the
/// factored matrix it ended with. A simplified Newton from a `kept` matrix
/// (the last sample's, one sample along the path), renewed where it
/// contracts slowly. `None` if Newton fails.
pub(crate) fn balanced_positions<R: Model<N, M>, const N: usize, const M: usize>(
    robot: &R,
    roles: &RowRoles<N, M>,
    (guess, kept): (&SVector<f64, N>, Option<&Lu<N>>),
    q_m: &SVector<f64, M>,
    z: &SVector<f64, M>,
    motion: (&SVector<f64, N>, &SVector<f64, N>),
) -> Option<(SVector<f64, N>, Lu<N>)> {
    let mut q = *guess;
    let mut previous = f64::INFINITY;
    let mut lu = kept.copied();
    for _ in 0..REST_ITERATIONS {
        let x = State { q_a: q, q_m: *q_m, v_a: *motion.0, v_m: SVector::zeros() };
        let trig = Trig::of(&q);
        let (factored, (r, output_error)) = match lu {
            Some(factored) => (factored, robot.newton_residual(&x, motion.1, z, &trig)),
            None => {
                let system = robot.newton_system(&x, motion.1, 0.0, 0.0, z, &trig);
                (Lu::new(elastic_and_output_rows(roles, &system.newton_matrix, &system.dz_dq_a))?, (system.r, system.output_error))
            }
        };
        let output_error = roles.wrapped(output_error);
        let residual = SVector::<f64, N>::from_fn(|i, _| if i < N - M { r[roles.elastic()[i]] } else { output_error[i - (N - M)] });
        let step = factored.solve(&residual);
        if !step.iter().all(|v| v.is_finite()) {
            return None;
        }
        q -= step;
        // at the rounding floor, or no longer shrinking where the floor is near
        let (size, scale) = (step.amax(), q.amax().max(1.0));
        if size <= 4.0 * f64::EPSILON * scale || (size >= 0.5 * previous && size <= 1e-14 * scale) {
            return Some((q, factored));
        }
        // a kept matrix that contracts slowly is renewed, but not for the
        // last digits, whose steps shrink as the rounding has them (renewed
        // there on some 30 of 3936 steps of the demo circle, each taking
        // about twice the median step's time)
        let slow = size >= 0.1 * previous && size > 1e-12 * scale;
        lu = (!slow || previous.is_infinite()).then_some(factored);
        previous = size;
    }
    None
}

/// The elastic rows of `matrix` (rows of the arm's DOFs), then the output's
/// slopes `dz_dq_a`: the balanced solves' matrix, and the preview step's
/// before its coupling.
pub(crate) fn elastic_and_output_rows<const N: usize, const M: usize>(
    roles: &RowRoles<N, M>,
    matrix: &SMatrix<f64, N, N>,
    dz_dq_a: &SMatrix<f64, M, N>,
) -> SMatrix<f64, N, N> {
    let mut rows = SMatrix::<f64, N, N>::zeros();
    for (e, &k) in roles.elastic().iter().enumerate() {
        rows.set_row(e, &matrix.row(k));
    }
    rows.rows_mut(N - M, M).copy_from(dz_dq_a);
    rows
}

impl<const N: usize> RestModel<N> {
    /// The model at the positions `q` (absolute; less `origin`, and `still`
    /// its rest positions less the origin) moving at the rest path's `motion`
    /// (speed, acceleration), for the BDF's leading weights `alpha_0` and
    /// `beta_0` at sample time `h`; with it the factored matrix of the
    /// balanced solves there ([`balanced_positions`]). Its slopes are the
    /// exact ones, the motion's terms in: without them (the iteration
    /// matrix's, and the damping at rest) the closed-loop path error on two
    /// industrial6 circles was 0.0115 and 0.00066 mm, with them 3.7e-5 and
    /// 2.8e-6 mm.
    pub fn at<R: Model<N, M>, const M: usize>(
        robot: &R,
        roles: &RowRoles<N, M>,
        q: &SVector<f64, N>,
        (origin, still): (&SVector<f64, N>, &SVector<f64, N>),
        motion: (&SVector<f64, N>, &SVector<f64, N>),
        (h, alpha_0, beta_0): (f64, f64, f64),
    ) -> Option<(Self, Lu<N>)> {
        let free = N - M;
        let x = State { q_a: *q, q_m: SVector::zeros(), v_a: *motion.0, v_m: SVector::zeros() };
        let slopes = robot.elastic_slopes(&x, motion.1);
        let dz_dq_a = robot.output_jacobian(q);
        let (c_a, c_v) = (beta_0 / (h * h), alpha_0 / h);
        let rest = q - origin;
        // [E B_0; dGamma/dq_a]: its inverse's first f columns are G (the
        // columns that E B_0 takes to the unit vectors with the tool held);
        // [E K; dGamma/dq_a] for the balanced solves
        let mut bordered = SMatrix::<f64, N, N>::zeros();
        let mut balance = SMatrix::<f64, N, N>::zeros();
        let (mut elastic_mass, mut elastic_damping) = (SMatrix::<f64, N, N>::zeros(), SMatrix::<f64, N, N>::zeros());
        let mut forcing = SVector::<f64, N>::zeros();
        for (e, &k) in roles.elastic().iter().enumerate() {
            let (mass, damping, stiffness) = (slopes.mass.row(k), slopes.damping.row(k), slopes.stiffness.row(k));
            bordered.set_row(e, &(mass * c_a + damping * c_v + stiffness));
            balance.set_row(e, &stiffness);
            elastic_mass.set_column(e, &mass.transpose());
            elastic_damping.set_column(e, &damping.transpose());
            // the elastic row at the motion, less its terms in the motion's speed and acceleration
            let moving = slopes.r[k] - mass.dot(&motion.1.transpose()) - damping.dot(&motion.0.transpose());
            forcing[e] = (mass * c_a + damping * c_v).dot(&rest.transpose()) + moving;
        }
        bordered.rows_mut(free, M).copy_from(&dz_dq_a);
        balance.rows_mut(free, M).copy_from(&dz_dq_a);
        let factored = Lu::new(bordered)?;
        let mut gain_t = SMatrix::<f64, N, N>::zeros();
        for e in 0..free {
            let unit = SVector::<f64, N>::from_fn(|r, _| if r == e { 1.0 } else { 0.0 });
            gain_t.set_row(e, &factored.solve(&unit).transpose());
        }
        let model = Self { rest, still: *still, gain_t, elastic_mass, elastic_damping, free, bordered, forcing };
        let finite = model.gain_t.iter().chain(model.forcing.iter()).all(|v| v.is_finite());
        finite.then_some((model, Lu::new(balance)?))
    }
}

/// `count` orthonormal vectors of the first `dim` coordinates orthogonal to
/// the `vectors` (zero past `dim`), as the first `count` columns: the unit
/// vectors that keep most of their length, made orthogonal in turn. `None`
/// if the `vectors` span fewer than `dim - count` directions.
pub(crate) fn orthogonal_complement<const N: usize>(vectors: &[SVector<f64, N>], dim: usize, count: usize) -> Option<SMatrix<f64, N, N>> {
    let mut spanned = [SVector::<f64, N>::zeros(); N];
    let mut found = 0;
    let take = |v: SVector<f64, N>, spanned: &mut [SVector<f64, N>; N], found: &mut usize| {
        let mut v = v;
        for _ in 0..2 {
            for s in spanned[..*found].iter() {
                v -= s * s.dot(&v);
            }
        }
        let norm = v.norm();
        if norm > 1e-8 {
            spanned[*found] = v / norm;
            *found += 1;
        }
    };
    for v in vectors {
        let scale = v.norm();
        if scale > 0.0 {
            take(v / scale, &mut spanned, &mut found);
        }
    }
    let given = found;
    if given + count != dim {
        return None;
    }
    let mut remaining: [f64; N] = std::array::from_fn(|k| if k < dim { 1.0 - spanned[..given].iter().map(|s| s[k] * s[k]).sum::<f64>() } else { -1.0 });
    let mut complement = SMatrix::<f64, N, N>::zeros();
    for c in 0..count {
        let k = (0..dim).max_by(|&a, &b| remaining[a].total_cmp(&remaining[b]))?;
        remaining[k] = -1.0;
        let before = found;
        take(SVector::from_fn(|r, _| if r == k { 1.0 } else { 0.0 }), &mut spanned, &mut found);
        if found == before {
            return None;
        }
        let added = spanned[found - 1];
        complement.set_column(c, &added);
        // what the unit vectors keep beside the span so far
        for (j, left) in remaining.iter_mut().enumerate().take(dim) {
            if *left >= 0.0 {
                *left -= added[j] * added[j];
            }
        }
    }
    Some(complement)
}

/// The preview's look-ahead: the models of reference samples `n + 1 .. n +
/// P` (a ring, one slot spare for the newest), and the relation of the
/// unstable coordinates at the next sample, swept back over them each step.
#[derive(Debug, Clone)]
pub(crate) struct Lookahead<const N: usize> {
    unstable: usize,
    depth: usize,
    /// `alpha / h` and `beta / h^2`.
    rates: (Vec<f64>, Vec<f64>),
    models: Vec<RestModel<N>>,
    head: usize,
    /// The pin: the rows of the start's recurrence on the positions,
    /// `(r * depth + i) * N + c` row `r`'s weight on coordinate `c` of the
    /// sample `i` before.
    pin: Vec<f64>,
    /// The relation of the step (at the next sample after
    /// [`Lookahead::relation`]), as `pin`, and its value.
    work: Vec<f64>,
    value: [f64; N],
}

impl<const N: usize> Lookahead<N> {
    /// The look-ahead of `preview` samples at rest in `start` (every sample
    /// its model), pinned with the start's unstable rows `pin` (`n_u` rows on
    /// `depth` samples, as its internal coordinates read the positions).
    /// Rows carried along from step to step under the newest model did no
    /// better: within 0.1 N m on two industrial6 circles, and 13.4 against
    /// 6.8 N m off the offline torque on spatial3r's 20 mm move with 20 ms of
    /// preview.
    pub fn new(start: RestModel<N>, pin: &[f64], (unstable, depth): (usize, usize), preview: usize, rates: (Vec<f64>, Vec<f64>)) -> Self {
        let mut lookahead = Self { unstable, depth, rates, models: vec![start; preview + 1], head: 0, pin: pin.to_vec(), work: pin.to_vec(), value: [0.0; N] };
        normalise(&mut lookahead.pin, &mut lookahead.value, unstable);
        lookahead
    }

    /// The model of sample `n + 1 + k` (`k < P`).
    pub fn model(&self, k: usize) -> &RestModel<N> {
        &self.models[(self.head + k) % self.models.len()]
    }

    /// The BDF's `alpha / h` and `beta / h^2`.
    pub fn rates(&self) -> (&[f64], &[f64]) {
        (&self.rates.0, &self.rates.1)
    }

    /// Samples the relation reads.
    pub fn depth(&self) -> usize {
        self.depth
    }

    /// Row `r`'s weights on the sample `i` before the next one, of the
    /// relation there ([`Lookahead::relation`]).
    pub fn block(&self, r: usize, i: usize) -> &[f64] {
        let at = (r * self.depth + i) * N;
        &self.work[at..at + N]
    }

    /// The relation's value at the next sample.
    pub fn value(&self) -> &[f64] {
        &self.value[..self.unstable]
    }

    /// The relation at the next sample `n + 1` for the `newest` model (sample
    /// `n + 1 + P`, kept only by [`Lookahead::commit`]): pinned there with
    /// the arm at rest, carried back through every model after the next
    /// sample's.
    pub fn relation(&mut self, newest: &RestModel<N>) {
        let (preview, n_u) = (self.models.len() - 1, self.unstable);
        let rates = (&self.rates.0[..], &self.rates.1[..]);
        // beyond the newest sample the reference is held: the arm comes to rest there
        self.work.copy_from_slice(&self.pin);
        for r in 0..n_u {
            self.value[r] = (0..self.depth).map(|i| dot(self.block(r, i), newest.still.as_slice())).sum();
        }
        for k in (1..=preview).rev() {
            let model = if k == preview { newest } else { &self.models[(self.head + k) % self.models.len()] };
            let drive = substitute(&mut self.work, (n_u, self.depth), model, rates);
            for r in 0..n_u {
                self.value[r] += drive[r];
            }
            // kept from aligning each substitution, made unit once: for two
            // rows four passes over them instead of six
            orthogonalise::<N>(&mut self.work, &mut self.value, n_u);
        }
        normalise(&mut self.work, &mut self.value, n_u);
    }

    /// Keep the newest model (into the spare slot) and move on by one sample.
    pub fn commit(&mut self, newest: RestModel<N>) {
        let slots = self.models.len();
        self.models[(self.head + slots - 1) % slots] = newest;
        self.head = (self.head + 1) % slots;
    }
}

/// Replace the newest sample `j` of the relation `rows` (`(n_u, depth)`) by
/// its `model`: the rows on samples `j - 1 .. j - depth`, and what the value
/// gains, `-U_0 rest + Y forcing` with `Y = U_0 G`. `rates`: the
/// BDF's `alpha / h` and `beta / h^2`.
fn substitute<const N: usize>(rows: &mut [f64], (unstable, depth): (usize, usize), model: &RestModel<N>, (alpha, beta): (&[f64], &[f64])) -> SVector<f64, N> {
    let mut drive = SVector::<f64, N>::zeros();
    for r in 0..unstable {
        let row = &mut rows[r * depth * N..(r + 1) * depth * N];
        // Y = U_0 G, then Y E M and Y E D
        let current = SVector::<f64, N>::from_column_slice(&row[..N]);
        let y = model.gain_t * current;
        let (mut y_mass, mut y_damping) = (SVector::<f64, N>::zeros(), SVector::<f64, N>::zeros());
        for e in 0..model.free {
            y_mass.axpy(y[e], &model.elastic_mass.column(e), 1.0);
            y_damping.axpy(y[e], &model.elastic_damping.column(e), 1.0);
        }
        drive[r] = y.dot(&model.forcing) - current.dot(&model.rest);
        row.copy_within(N.., 0);
        row[(depth - 1) * N..].iter_mut().for_each(|v| *v = 0.0);
        for (i, block) in row.chunks_exact_mut(N).enumerate() {
            let (wa, wv) = (beta[i + 1], alpha.get(i + 1).copied().unwrap_or(0.0));
            for (c, v) in block.iter_mut().enumerate() {
                *v -= wa * y_mass[c] + wv * y_damping[c];
            }
        }
    }
    drive
}

/// Rows orthogonal to the rows before them (Gram-Schmidt without the unit
/// lengths, `unstable` of them), the values along; a row whose length leaves
/// `1e-100 .. 1e100` made unit (each on its own: over a long look-ahead
/// the rows of fast and slow roots grow apart by hundreds of decades).
fn orthogonalise<const N: usize>(rows: &mut [f64], value: &mut [f64], unstable: usize) {
    let width = rows.len() / unstable.max(1);
    let mut lengths = [0.0; N];
    for r in 0..unstable {
        let (before, after) = rows.split_at_mut(r * width);
        let current = &mut after[..width];
        for s in 0..r {
            let earlier = &before[s * width..(s + 1) * width];
            let d = dot(earlier, current) / lengths[s];
            current.iter_mut().zip(earlier).for_each(|(v, w)| *v -= d * w);
            value[r] -= d * value[s];
        }
        lengths[r] = dot(current, current);
        if !(1e-200..=1e200).contains(&lengths[r]) {
            let scale = 1.0 / lengths[r].sqrt();
            current.iter_mut().for_each(|v| *v *= scale);
            value[r] *= scale;
            lengths[r] = dot(current, current);
        }
    }
}

/// Orthonormal rows (Gram-Schmidt, `unstable` of them), the values along.
fn normalise(rows: &mut [f64], value: &mut [f64], unstable: usize) {
    let width = rows.len() / unstable.max(1);
    for r in 0..unstable {
        for s in 0..r {
            let (before, after) = rows.split_at_mut(r * width);
            let (earlier, current) = (&before[s * width..(s + 1) * width], &mut after[..width]);
            let d = dot(earlier, current);
            current.iter_mut().zip(earlier).for_each(|(v, w)| *v -= d * w);
            value[r] -= d * value[s];
        }
        let row = &mut rows[r * width..(r + 1) * width];
        let scale = 1.0 / dot(row, row).sqrt();
        row.iter_mut().for_each(|v| *v *= scale);
        value[r] *= scale;
    }
}

/// `a . b`, in four running sums (which the compiler keeps in vector lanes).
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let mut sums = [0.0; 4];
    let (a4, b4) = (a.chunks_exact(4), b.chunks_exact(4));
    let tail: f64 = a4.remainder().iter().zip(b4.remainder()).map(|(x, y)| x * y).sum();
    for (x, y) in a4.zip(b4) {
        for l in 0..4 {
            sums[l] += x[l] * y[l];
        }
    }
    sums.iter().sum::<f64>() + tail
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_complement_is_orthonormal_and_orthogonal_to_the_vectors() {
        let v: [SVector<f64, 5>; 2] = [SVector::from_fn(|i, _| (i as f64 * 0.7).sin() + 0.3), SVector::from_fn(|i, _| (i as f64 * 1.3).cos())];
        let t = orthogonal_complement(&v, 5, 3).expect("rank two");
        for c in 0..3 {
            for s in &v {
                assert!(t.column(c).dot(s).abs() < 1e-14);
            }
            for d in 0..3 {
                let expected = if c == d { 1.0 } else { 0.0 };
                assert!((t.column(c).dot(&t.column(d)) - expected).abs() < 1e-14);
            }
        }
        // within the first three coordinates, orthogonal to one vector there
        let w = [SVector::<f64, 5>::new(1.0, 2.0, 0.5, 0.0, 0.0)];
        let k = orthogonal_complement(&w, 3, 2).expect("rank one");
        assert!(k.column(0).dot(&w[0]).abs() < 1e-14 && k.column(1).dot(&w[0]).abs() < 1e-14);
        assert!(k.rows(3, 2).amax() == 0.0 && k.columns(2, 3).amax() == 0.0);
        // dependent vectors do not span enough
        assert!(orthogonal_complement(&[v[0], v[0] * 2.0], 5, 3).is_none());
    }

    /// Rows that grow apart by thousands of decades over a sweep stay
    /// representable: each is rescaled on its own (with one scale for all,
    /// the slower row fell below the smallest double and came out NaN).
    #[test]
    fn rows_growing_apart_keep_their_directions() {
        let width = 6;
        let mut rows: Vec<f64> = (0..2 * width).map(|i| ((i * 7 + 3) % 11) as f64 - 5.0).collect();
        let mut value = [1.0, -2.0];
        for _ in 0..1000 {
            rows[..width].iter_mut().for_each(|v| *v *= 1e3);
            rows[width..].iter_mut().for_each(|v| *v *= 1e-3);
            value[0] *= 1e3;
            value[1] *= 1e-3;
            orthogonalise::<4>(&mut rows, &mut value, 2);
        }
        normalise(&mut rows, &mut value, 2);
        let (first, second) = rows.split_at(width);
        assert!(rows.iter().chain(&value).all(|v| v.is_finite()), "{rows:?} {value:?}");
        assert!((dot(first, first) - 1.0).abs() < 1e-14 && (dot(second, second) - 1.0).abs() < 1e-14);
        assert!(dot(first, second).abs() < 1e-14);
    }

    /// The unit vectors' remaining lengths must follow every vector taken:
    /// here, with them left as they were before any was taken, the third
    /// pick lies in the span already taken and no complement is found.
    #[test]
    fn the_remaining_lengths_follow_the_vectors_taken() {
        let v = [SVector::<f64, 5>::new(0.0, 1.1, -0.3, 0.4, -1.3), SVector::<f64, 5>::new(0.6, 0.0, -0.5, 0.6, 0.0)];
        let t = orthogonal_complement(&v, 5, 3).expect("two independent vectors");
        for c in 0..3 {
            assert!(v.iter().all(|s| t.column(c).dot(s).abs() < 1e-14));
            assert!((0..3).all(|d| (t.column(c).dot(&t.column(d)) - if c == d { 1.0 } else { 0.0 }).abs() < 1e-14));
        }
    }
}
