//! The zero dynamics at a state: whether a causal feedforward exists (the
//! paper's minimum-phase condition). The feedforward's constructors that face
//! a user (the C library, the command line) check it before the first step.

use crate::linalg::smallest_eigenvectors;
use flexdae_model::{Model, State};
use nalgebra::DMatrix;

/// Why [`zero_dynamics`] has no answer at a state.
#[derive(Debug, Clone, PartialEq)]
pub enum ZeroDynamicsError {
    /// `dGamma/dq_a` has rank below `M`: the outputs are not independent here.
    OutputRank,
    /// The motors' spring forces do not act on `M` independent directions.
    MotorRank,
    /// The projected inertia is singular: some output does not respond to the
    /// motors through the springs with relative degree two, and the
    /// feedforward DAE has a higher index than the solver is built for. A
    /// structural cause: the tool pose's acceleration behind a joint with `d`
    /// rotational DOFs spans at most `3 + (motors from that joint on) + (3 - d)`
    /// directions, so with six outputs every joint needs at least `d` motors
    /// from it to the tool (a tool body on an elastic ball joint fails this).
    /// Others: a body without inertia behind an elastic DOF, or elastic
    /// rotations whose axes and an earlier actuated joint's are linearly
    /// dependent at the state (tilt about both axes normal to a joint that
    /// follows one normal to it, the tilts unloaded): turning that joint while
    /// the tilts undo it moves only bodies that no elastic DOF carries.
    RelativeDegree {
        /// The internal motion (arm DOFs, named) along which the elastic
        /// equations have no inertia: `+1.000 a.rz +0.84 b.rx ..`.
        motion: String,
    },
    /// The eigenvalue iteration did not converge.
    Eigenvalues,
}

impl std::fmt::Display for ZeroDynamicsError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::OutputRank => "the output Jacobian dGamma/dq_a has rank below the number of outputs",
            Self::MotorRank => "the motor springs act on fewer independent directions than there are motors",
            Self::RelativeDegree { motion } => {
                return write!(
                    f,
                    "the arm inertia projected on the unactuated equations and the output null space is singular: \
                     along the internal motion {motion}, which keeps the outputs fixed, the elastic DOFs' equations have no inertia"
                );
            }
            Self::Eigenvalues => "the eigenvalue iteration did not converge",
        })
    }
}

impl std::error::Error for ZeroDynamicsError {}

/// Poles (1/s) of the zero dynamics, linearised at the state `x` with arm
/// accelerations `a_a`: the motion the arm's elastic DOFs make while the
/// motors keep the output `Gamma(q_a)` on its path. Causal feedforward needs
/// every real part negative (the paper's minimum-phase condition).
///
/// Linearising `M_a a_a + R_q dq_a + R_v dv_a + B_q dq_m + B_v dv_m = 0` and
/// `C dq_a = 0` (`R`, `B` the residual's Jacobians, `C = dGamma/dq_a`), the
/// arm positions lie in the null space of `C`, `dq_a = T eta`, and the motor
/// springs act through `B`, whose left null space `W` (the unactuated
/// equations) removes them: `W^T M_a T eta'' + W^T R_v T eta' + W^T R_q T eta
/// = 0`, `2 (N - M)` poles from a standard eigenproblem of its companion
/// matrix. Not included: the `M` first-order poles `-k/d` of the actuated
/// spring-dampers themselves, which are stable for positive `k` and `d`.
pub fn zero_dynamics<const N: usize, const M: usize, R: Model<N, M>>(
    robot: &R,
    x: &State<N, M>,
    a_a: &nalgebra::SVector<f64, N>,
) -> Result<Vec<nalgebra::Complex<f64>>, ZeroDynamicsError> {
    let free = N - M;
    if free == 0 {
        return Ok(Vec::new());
    }
    let jac = robot.arm_residual_jacobians(x, a_a);
    let output = robot.output_jacobian(&x.q_a);
    let c = DMatrix::from_fn(M, N, |i, j| output[(i, j)]);
    let motors = DMatrix::from_fn(N, 2 * M, |i, j| if j < M { jac.dq_m[(i, j)] } else { jac.dv_m[(i, j - M)] });
    let t = smallest_eigenvectors(c.transpose() * &c, free).ok_or(ZeroDynamicsError::OutputRank)?;
    let w = smallest_eigenvectors(&motors * motors.transpose(), free).ok_or(ZeroDynamicsError::MotorRank)?;
    let project = |m: &nalgebra::SMatrix<f64, N, N>| w.transpose() * DMatrix::from_fn(N, N, |i, j| m[(i, j)]) * &t;
    let a2 = project(&robot.mass_matrix(&x.q_a));
    let a1 = project(&jac.dv_a);
    let a0 = project(&jac.dq_a);
    let svd = a2.clone().svd(false, true);
    let (sizes, v_t) = (&svd.singular_values, svd.v_t.as_ref().ok_or(ZeroDynamicsError::Eigenvalues)?);
    let smallest = sizes.imin();
    let degenerate = || ZeroDynamicsError::RelativeDegree { motion: named_motion((&t * v_t.row(smallest).transpose()).as_slice(), R::INFO.dofs) };
    if sizes[smallest] <= 1e-12 * sizes.max() {
        return Err(degenerate());
    }
    let lu = a2.lu();
    let (Some(k), Some(d)) = (lu.solve(&a0), lu.solve(&a1)) else { return Err(degenerate()) };
    let companion = DMatrix::from_fn(2 * free, 2 * free, |i, j| match (i < free, j < free) {
        (true, true) => 0.0,
        (true, false) => f64::from(u8::from(j - free == i)),
        (false, true) => -k[(i - free, j)],
        (false, false) => -d[(i - free, j - free)],
    });
    let schur = nalgebra::Schur::try_new(companion, f64::EPSILON, 100_000).ok_or(ZeroDynamicsError::Eigenvalues)?;
    let mut poles: Vec<_> = schur.complex_eigenvalues().iter().copied().collect();
    poles.sort_by(|a, b| b.re.total_cmp(&a.re));
    Ok(poles)
}

/// `+1.000 a.rz +0.841 b.rx ..`: the entries of `motion` above 1e-3 of its
/// largest with their DOF names, scaled to make that entry `+1`.
pub fn named_motion(motion: &[f64], dofs: &[&str]) -> String {
    let largest = motion.iter().copied().fold(0.0_f64, |m, a| if a.abs() > m.abs() { a } else { m });
    let terms: Vec<String> =
        motion.iter().zip(dofs).filter(|(a, _)| a.abs() > 1e-3 * largest.abs()).map(|(a, name)| format!("{:+.3} {name}", a / largest)).collect();
    terms.join(" ")
}

#[cfg(test)]
mod tests {
    use super::named_motion;

    #[test]
    fn a_motion_is_named_by_its_dofs_with_its_largest_entry_as_plus_one() {
        let dofs = ["base.rz", "arm.ry", "arm.rx", "arm.rz"];
        assert_eq!(named_motion(&[-0.5, 1e-9, -0.42, 0.27], &dofs), "+1.000 base.rz +0.840 arm.rx -0.540 arm.rz");
    }
}
