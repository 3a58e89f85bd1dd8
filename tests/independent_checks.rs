//! The generated equations against derivations that share nothing with Kane's
//! method as the code generator applies it:
//! - the planar robot against the closed-form Lagrangian of a planar n-link
//!   chain, written out by hand (mass matrix, Coriolis, gravity, springs);
//! - every robot against energy: `1/2 v^T M_a v` equals the kinetic energy summed
//!   body by body from the body frames, `g` is minus the gradient of the
//!   potential energy, and `d/dt (1/2 v^T M_a v) = v^T (M_a v' - c)` along a motion.

// The closed form is written with the indices of its formulas.
#![allow(clippy::needless_range_loop)]

use flexdae_model::{Model, RobotInfo, State};
use flexdae_planar5dof::Planar5dof;
use flexdae_robots::{ROBOTS, RobotVisitor};
use flexdae_tests::{random_parameters, random_state, random_vector, rng};
use nalgebra::{Matrix3, SVector, Vector2, Vector3};

fn param(info: &RobotInfo, values: &[f64], name: &str) -> f64 {
    values[info.parameter_index(name).unwrap_or_else(|| panic!("no parameter {name}"))]
}

/// Relative difference of two numbers or arrays, scaled by the larger magnitude.
fn rel(a: f64, b: f64, floor: f64) -> f64 {
    (a - b).abs() / a.abs().max(b.abs()).max(floor)
}

/// A point's position, first and second partial derivatives.
type PointDerivatives = (Vector2<f64>, Vec<Vector2<f64>>, Vec<Vec<Vector2<f64>>>);

/// A planar chain of revolute joints about y (positive turns +x toward -z),
/// in the xz-plane, each link with an (x, z) length and centre of mass.
struct PlanarChain {
    mass: Vec<f64>,
    inertia_yy: Vec<f64>,
    com: Vec<Vector2<f64>>,
    length: Vec<Vector2<f64>>,
    tool: Vector2<f64>,
    gravity: Vector2<f64>,
}

impl PlanarChain {
    /// `R(theta) r` in base (x, z) coordinates, and its derivative in theta.
    fn rotate(theta: f64, r: &Vector2<f64>) -> (Vector2<f64>, Vector2<f64>) {
        let (s, c) = theta.sin_cos();
        (Vector2::new(c * r.x + s * r.y, -s * r.x + c * r.y), Vector2::new(-s * r.x + c * r.y, -c * r.x - s * r.y))
    }

    /// Position of a point of link `k` with offset `r`, its partial derivatives
    /// `dp/dq_i` and second derivatives `d2p/dq_i dq_l`.
    fn point(&self, q: &[f64], k: usize, r: &Vector2<f64>) -> PointDerivatives {
        let n = q.len();
        let theta: Vec<f64> = q
            .iter()
            .scan(0.0, |acc, qi| {
                *acc += qi;
                Some(*acc)
            })
            .collect();
        let mut p = Vector2::zeros();
        let mut dp = vec![Vector2::zeros(); n];
        let mut ddp = vec![vec![Vector2::zeros(); n]; n];
        for a in 0..=k {
            let offset = if a < k { self.length[a] } else { *r };
            let (value, derivative) = Self::rotate(theta[a], &offset);
            p += value;
            for i in 0..=a {
                dp[i] += derivative;
                for l in 0..=a {
                    ddp[i][l] -= value; // d2/dtheta2 of R r is -R r
                }
            }
        }
        (p, dp, ddp)
    }

    fn mass_matrix(&self, q: &[f64]) -> (Vec<Vec<f64>>, Vec<Vec<Vec<f64>>>) {
        let n = q.len();
        let mut m = vec![vec![0.0; n]; n];
        let mut dm = vec![vec![vec![0.0; n]; n]; n]; // dm[l][i][j] = dM_ij/dq_l
        for k in 0..n {
            let (_, dp, ddp) = self.point(q, k, &self.com[k]);
            for i in 0..n {
                for j in 0..n {
                    let rotational = if i <= k && j <= k { self.inertia_yy[k] } else { 0.0 };
                    m[i][j] += self.mass[k] * dp[i].dot(&dp[j]) + rotational;
                    for l in 0..n {
                        dm[l][i][j] += self.mass[k] * (ddp[i][l].dot(&dp[j]) + dp[i].dot(&ddp[j][l]));
                    }
                }
            }
        }
        (m, dm)
    }

    /// Lagrange: `c = -(dM/dt) v + 1/2 d(v^T M v)/dq`.
    fn coriolis(&self, q: &[f64], v: &[f64]) -> Vec<f64> {
        let n = q.len();
        let (_, dm) = self.mass_matrix(q);
        (0..n)
            .map(|i| {
                let mdot_v: f64 = (0..n).map(|j| (0..n).map(|l| dm[l][i][j] * v[l] * v[j]).sum::<f64>()).sum();
                let dt_dq: f64 = (0..n).map(|j| (0..n).map(|l| dm[i][j][l] * v[j] * v[l]).sum::<f64>()).sum();
                -mdot_v + 0.5 * dt_dq
            })
            .collect()
    }

    /// `g = -dV/dq` with `V = -sum_k m_k g . p_k`.
    fn gravity(&self, q: &[f64]) -> Vec<f64> {
        let n = q.len();
        let mut g = vec![0.0; n];
        for k in 0..n {
            let (_, dp, _) = self.point(q, k, &self.com[k]);
            for i in 0..n {
                g[i] += self.mass[k] * self.gravity.dot(&dp[i]);
            }
        }
        g
    }

    fn tool(&self, q: &[f64]) -> Vector2<f64> {
        self.point(q, q.len() - 1, &self.tool).0
    }
}

fn planar_chain(values: &[f64]) -> PlanarChain {
    let info = Planar5dof::INFO;
    let p = |name: &str| param(info, values, name);
    let bodies = ["rb1", "rb2", "rb3"];
    let xz = |prefix: &str| Vector2::new(p(&format!("{prefix}.x")), p(&format!("{prefix}.z")));
    PlanarChain {
        mass: bodies.iter().map(|b| p(&format!("{b}.mass"))).collect(),
        inertia_yy: bodies.iter().map(|b| p(&format!("{b}.inertia.yy"))).collect(),
        com: bodies.iter().map(|b| xz(&format!("{b}.com"))).collect(),
        length: bodies.iter().map(|b| xz(&format!("{b}.length"))).collect(),
        tool: xz("tool.offset"),
        gravity: xz("gravity"),
    }
}

#[test]
fn planar_robot_matches_the_closed_form_planar_chain() {
    let info = Planar5dof::INFO;
    let mut worst: f64 = 0.0;
    for sample in 0..50 {
        let mut rng = rng(sample);
        let values = random_parameters(info, &mut rng);
        let robot = Planar5dof::from_parameters(&values).unwrap();
        let chain = planar_chain(&values);
        let x: State<3, 2> = random_state(&mut rng);
        let (q, v) = (x.q_a.as_slice(), x.v_a.as_slice());

        let (m_closed, _) = chain.mass_matrix(q);
        let m = robot.mass_matrix(&x.q_a);
        let m_scale = m.amax();
        for i in 0..3 {
            for j in 0..3 {
                worst = worst.max(rel(m[(i, j)], m_closed[i][j], m_scale));
            }
        }
        let c = robot.coriolis(&x.q_a, &x.v_a);
        let g = robot.gravity(&x.q_a);
        let (c_closed, g_closed) = (chain.coriolis(q, v), chain.gravity(q));
        for i in 0..3 {
            worst = worst.max(rel(c[i], c_closed[i], c.amax().max(1e-3)));
            worst = worst.max(rel(g[i], g_closed[i], g.amax().max(1e-3)));
        }
        let z = robot.output(&x.q_a);
        let tool = chain.tool(q);
        worst = worst.max((z[0] - tool.x).abs()).max((z[1] - tool.y).abs());

        // springs: actuated rb1, rb2 (gearbox), elastic rb3
        let (tau_a, tau_m) = robot.spring_forces(&x);
        for (k, body) in ["rb1", "rb2"].iter().enumerate() {
            let gearbox = param(info, &values, &format!("{body}.joint.ry.stiffness")) * (x.q_a[k] - x.q_m[k])
                + param(info, &values, &format!("{body}.joint.ry.damping")) * (x.v_a[k] - x.v_m[k]);
            worst = worst.max(rel(tau_a[k], -gearbox, 1.0)).max(rel(tau_m[k], gearbox, 1.0));
        }
        let elastic = param(info, &values, "rb3.joint.ry.stiffness") * x.q_a[2] + param(info, &values, "rb3.joint.ry.damping") * x.v_a[2];
        worst = worst.max(rel(tau_a[2], -elastic, 1.0));
    }
    println!("planar5dof vs closed form: worst relative difference {worst:.2e}");
    assert!(worst < 1e-12, "worst relative difference {worst:.3e}");
}

#[test]
fn planar_robot_paper_values_at_the_linearisation_point() {
    // Table I at q = (0, 0.3, 0): M_a(3,3) = J3 + m3 xi3^2 = 50 + 200 * 0.1^2.
    let robot = Planar5dof::nominal();
    let q = SVector::<f64, 3>::new(0.0, 0.3, 0.0);
    let m = robot.mass_matrix(&q);
    assert!((m[(2, 2)] - 52.0).abs() < 1e-12, "{m}");
    let chain = planar_chain(Planar5dof::INFO.nominal_parameters);
    let (closed, _) = chain.mass_matrix(q.as_slice());
    for i in 0..3 {
        for j in 0..3 {
            assert!((m[(i, j)] - closed[i][j]).abs() < 1e-9 * closed[0][0], "M[{i}][{j}]");
        }
    }
}

/// Angular velocity in body coordinates from a rotation's time derivative:
/// `skew(w) = R^T R'`.
fn body_rate(r: &Matrix3<f64>, r_dot: &Matrix3<f64>) -> Vector3<f64> {
    let s = r.transpose() * r_dot;
    Vector3::new(s[(2, 1)] - s[(1, 2)], s[(0, 2)] - s[(2, 0)], s[(1, 0)] - s[(0, 1)]) / 2.0
}

struct EnergyChecks {
    seed: u64,
}

/// Worst relative errors of (kinetic energy, gravity, power balance).
type EnergyErrors = [f64; 3];

impl RobotVisitor for EnergyChecks {
    type Output = EnergyErrors;

    fn visit<const N: usize, const M: usize, R: Model<N, M>>(self, robot: R) -> EnergyErrors {
        let info = R::INFO;
        let values = robot.parameters().to_vec();
        let mut rng = rng(self.seed);
        let x: State<N, M> = random_state(&mut rng);
        let (q, v) = (x.q_a, x.v_a);
        let h = 1e-5;

        // kinetic energy body by body, from finite differences of the body frames
        let mut kinetic = 0.0;
        let mut potential_gradient = SVector::<f64, N>::zeros();
        let gravity = Vector3::new(param(info, &values, "gravity.x"), param(info, &values, "gravity.y"), param(info, &values, "gravity.z"));
        for (b, name) in info.bodies.iter().enumerate() {
            let frame = |t: f64| robot.body_frame(&(q + v * t), b).expect("body index in range");
            let ((p_plus, r_plus), (p_minus, r_minus), (_, r)) = (frame(h), frame(-h), frame(0.0));
            let com_velocity = (p_plus - p_minus) / (2.0 * h);
            let omega = body_rate(&r, &((r_plus - r_minus) / (2.0 * h)));
            let mass = param(info, &values, &format!("{name}.mass"));
            let j = |k: &str| param(info, &values, &format!("{name}.inertia.{k}"));
            let inertia = Matrix3::new(j("xx"), j("xy"), j("xz"), j("xy"), j("yy"), j("yz"), j("xz"), j("yz"), j("zz"));
            kinetic += 0.5 * mass * com_velocity.norm_squared() + 0.5 * omega.dot(&(inertia * omega));
            for i in 0..N {
                let mut dq = SVector::<f64, N>::zeros();
                dq[i] = h;
                let dp = (robot.body_frame(&(q + dq), b).unwrap().0 - robot.body_frame(&(q - dq), b).unwrap().0) / (2.0 * h);
                potential_gradient[i] -= mass * gravity.dot(&dp);
            }
        }
        let m = robot.mass_matrix(&q);
        let kinetic_from_m = 0.5 * v.dot(&(m * v));
        let ke_error = rel(kinetic, kinetic_from_m, 1e-9);
        let g = robot.gravity(&q);
        let g_error = (g + potential_gradient).amax() / g.amax().max(1e-6);

        // power balance along q(t) = q + v t + a t^2 / 2
        let a: SVector<f64, N> = random_vector(&mut rng, 3.0);
        let energy = |t: f64| {
            let (qt, vt) = (q + v * t + a * (t * t / 2.0), v + a * t);
            0.5 * vt.dot(&(robot.mass_matrix(&qt) * vt))
        };
        let power_fd = (energy(h) - energy(-h)) / (2.0 * h);
        let power = v.dot(&(m * a - robot.coriolis(&q, &v)));
        let scale = v.dot(&(m * a)).abs().max((v.dot(&robot.coriolis(&q, &v))).abs()).max(1e-9);
        [ke_error, g_error, (power - power_fd).abs() / scale]
    }
}

#[test]
fn every_robot_satisfies_the_energy_checks() {
    let mut failures = Vec::new();
    for info in ROBOTS {
        let mut worst = [0.0_f64; 3];
        for sample in 0..20 {
            let params = random_parameters(info, &mut rng(500 + sample));
            let errors = flexdae_robots::visit(info.name, &params, EnergyChecks { seed: sample }).unwrap().unwrap();
            for (w, e) in worst.iter_mut().zip(errors) {
                *w = w.max(e);
            }
        }
        println!("{}: kinetic energy {:.2e}, gravity {:.2e}, power balance {:.2e} (worst relative)", info.name, worst[0], worst[1], worst[2]);
        for (what, e) in ["kinetic energy", "gravity = -dV/dq", "power balance"].iter().zip(worst) {
            if e > 1e-6 {
                failures.push(format!("{}: {what}: relative error {e:.3e}", info.name));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn the_registry_holds_a_spatial_robot() {
    // the energy checks must cover a robot with rotations about several axes and a translation
    assert!(
        ROBOTS.iter().any(|r| ["rx", "rz"].iter().all(|a| r.dofs.iter().any(|d| d.ends_with(a)))
            && r.dofs.iter().any(|d| ["tx", "ty", "tz"].iter().any(|a| d.ends_with(&format!(".{a}"))))),
        "no spatial robot with rotations and translations among {:?}",
        ROBOTS.iter().map(|r| r.name).collect::<Vec<_>>()
    );
}
