//! The flexible-joint twin's stiffnesses and dampers are the ones its spec
//! derives: a least-squares match of the compliance from a force at the tool
//! body's centre of mass to the tool point, recomputed here from planar5dof.

use flexdae_model::Model;
use flexdae_planar5dof::Planar5dof;
use flexdae_planar5dof_fj::Planar5dofFj;
use nalgebra::{DMatrix, DVector, Matrix2x3, SVector, Vector3};

fn value<R: Model<N, M>, const N: usize, const M: usize>(robot: &R, name: &str) -> f64 {
    robot.parameters()[R::INFO.parameter_index(name).unwrap()]
}

/// `d point / d q` of a point `offset` along body 3's x axis, by central differences.
fn point_jacobian(robot: &Planar5dof, q: &SVector<f64, 3>, offset: f64) -> Matrix2x3<f64> {
    let point = |q: &SVector<f64, 3>| {
        let (_, rotation) = robot.body_frame(q, 2).unwrap();
        let (tool, _) = robot.tool_pose(q);
        // the tool point is 0.2 along x from joint 3; the point is `offset` along x
        let joint3 = tool - rotation * Vector3::new(0.2, 0.0, 0.0);
        let p = joint3 + rotation * Vector3::new(offset, 0.0, 0.0);
        nalgebra::Vector2::new(p.x, p.z)
    };
    let mut j = Matrix2x3::zeros();
    for i in 0..3 {
        let mut dq = SVector::<f64, 3>::zeros();
        dq[i] = 1e-6;
        j.set_column(i, &((point(&(q + dq)) - point(&(q - dq))) / 2e-6));
    }
    j
}

fn fitted(k: [f64; 3], tool: &Matrix2x3<f64>, com: &Matrix2x3<f64>) -> (f64, f64) {
    let full: nalgebra::Matrix2<f64> = (0..3).map(|i| tool.column(i) * com.column(i).transpose() / k[i]).sum();
    // unknowns 1/k1', 1/k2': columns 1 and 2 of the flexible-joint model (q3 welded at 0)
    let a = DMatrix::from_fn(4, 2, |r, c| (tool.column(c) * com.column(c).transpose())[(r % 2, r / 2)]);
    let b = DVector::from_fn(4, |r, _| full[(r % 2, r / 2)]);
    let x = a.svd(true, true).solve(&b, 1e-15).unwrap();
    (1.0 / x[0], 1.0 / x[1])
}

#[test]
fn fj_springs_match_the_tool_compliance_of_the_full_model() {
    let full = Planar5dof::nominal();
    let fj = Planar5dofFj::nominal();
    let q = SVector::<f64, 3>::new(0.0, 0.3, 0.0);
    let com3 = value(&full, "rb3.com.x");
    let (tool, com) = (point_jacobian(&full, &q, 0.2), point_jacobian(&full, &q, com3));
    let k = ["rb1.joint.ry.stiffness", "rb2.joint.ry.stiffness", "rb3.joint.ry.stiffness"].map(|n| value(&full, n));
    let d = ["rb1.joint.ry.damping", "rb2.joint.ry.damping", "rb3.joint.ry.damping"].map(|n| value(&full, n));
    let (k1, k2) = fitted(k, &tool, &com);
    let (d1, d2) = fitted(d, &tool, &com);
    let close = |a: f64, b: f64| (a - b).abs() < 1e-6 * b.abs();
    assert!(close(value(&fj, "rb1.joint.ry.stiffness"), k1), "k1' = {k1}");
    assert!(close(value(&fj, "rb2.joint.ry.stiffness"), k2), "k2' = {k2}");
    assert!(close(value(&fj, "rb1.joint.ry.damping"), d1), "d1' = {d1}");
    assert!(close(value(&fj, "rb2.joint.ry.damping"), d2), "d2' = {d2}");
    // everything else is the full model's
    for name in Planar5dofFj::INFO.parameter_names.iter().filter(|n| !n.contains(".joint.")) {
        assert_eq!(value(&fj, name), value(&full, name), "{name}");
    }
}
