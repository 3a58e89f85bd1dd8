//! From a URDF tree and an overlay to the spec's chain of bodies.
//!
//! The chain runs from the base link to the tool link. Each URDF joint on it
//! becomes one spec body (its child link): a moving joint's DOF first, then
//! the overlay's elastic DOFs; a fixed or locked joint a welded body. Links
//! that hang off the chain through fixed or locked joints are welded into the
//! link they hang from (parallel-axis theorem).
//!
//! Frames. A spec body's frame is its link's URDF frame, except where the
//! joint axis is not `+x`, `+y` or `+z`: then the frame is turned by a fixed
//! `A` (a half turn for `-x -y -z`, the shortest turn of `z` onto the axis
//! otherwise) so that the DOF is about or along a coordinate axis. With `A_p`
//! of the parent, the body's `orientation` is `A_p^T R(rpy) A`, the parent's
//! `length` is `A_p^T xyz`, and its mass data are turned by `A^T`.

use crate::description::{Joint, JointType, Link, Robot};
use crate::frames::{MassProperties, Transform, about, to_rpy};
use crate::overlay::{Motion, Overlay};
use flexdae_spec::{Body, Dof, DofKind, MotorLimits};
use nalgebra::{Matrix3, Vector3};
use std::collections::HashMap;

/// The URDF indexed by link.
pub struct Tree<'a> {
    links: HashMap<&'a str, &'a Link>,
    /// The joint whose child each link is.
    parent: HashMap<&'a str, &'a Joint>,
    children: HashMap<&'a str, Vec<&'a Joint>>,
}

impl<'a> Tree<'a> {
    /// Index `robot`; a link with two parents or a joint to an unknown link is an error.
    pub fn new(robot: &'a Robot, problems: &mut Vec<String>) -> Self {
        let links: HashMap<&str, &Link> = robot.links.iter().map(|l| (l.name.as_str(), l)).collect();
        let (mut parent, mut children) = (HashMap::new(), HashMap::<&str, Vec<&Joint>>::new());
        for joint in &robot.joints {
            for end in [&joint.parent, &joint.child] {
                if !links.contains_key(end.as_str()) {
                    problems.push(format!("{}: no link named '{end}'", joint.at()));
                }
            }
            if parent.insert(joint.child.as_str(), joint).is_some() {
                problems.push(format!("{}: its child link {} is the child of another joint too (a URDF is a tree)", joint.at(), joint.child));
            }
            children.entry(joint.parent.as_str()).or_default().push(joint);
        }
        let tree = Self { links, parent, children };
        if let Some(joint) = tree.in_a_loop() {
            problems.push(format!("{}: the joints above its child link {} run in a loop (a URDF is a tree)", joint.at(), joint.child));
        }
        tree
    }

    /// A joint whose ancestors lead back to it, if any.
    fn in_a_loop(&self) -> Option<&'a Joint> {
        let mut names: Vec<&str> = self.parent.keys().copied().collect();
        names.sort_unstable();
        names.into_iter().find_map(|start| {
            let mut link = start;
            for _ in 0..=self.parent.len() {
                match self.parent.get(link) {
                    Some(joint) => link = joint.parent.as_str(),
                    None => return None,
                }
            }
            self.parent.get(start).copied()
        })
    }

    /// The links without a parent joint.
    pub fn roots(&self) -> Vec<&'a str> {
        let mut roots: Vec<&str> = self.links.keys().copied().filter(|l| !self.parent.contains_key(l)).collect();
        roots.sort_unstable();
        roots
    }

    /// The joints from `base` down to `tool`, in that order.
    fn path(&self, base: &str, tool: &str) -> Result<Vec<&'a Joint>, String> {
        if !self.links.contains_key(tool) {
            return Err(format!("tool.link: no link named '{tool}' in the URDF"));
        }
        let mut joints = Vec::new();
        let mut link = tool;
        while link != base {
            let Some(joint) = self.parent.get(link) else {
                return Err(format!("tool.link: '{tool}' does not hang below the base link '{base}'"));
            };
            joints.push(*joint);
            link = joint.parent.as_str();
        }
        joints.reverse();
        Ok(joints)
    }
}

/// The joint's unit axis, or why it has none.
fn unit_axis(joint: &Joint) -> Result<Vector3<f64>, String> {
    let axis = Vector3::from(joint.axis);
    let norm = axis.norm();
    if !(norm.is_finite() && norm > 1e-12) {
        return Err(format!("{}: axis {:?} has no direction", joint.at(), joint.axis));
    }
    Ok(axis / norm)
}

/// A frame turn `A` that puts the DOF on a coordinate axis, and that axis's letter.
fn aligned(axis: &Vector3<f64>) -> (Matrix3<f64>, char) {
    for (k, letter) in ['x', 'y', 'z'].into_iter().enumerate() {
        let unit = Vector3::ith(k, 1.0);
        if *axis == unit {
            return (Matrix3::identity(), letter);
        }
        if *axis == -unit {
            // a half turn about another coordinate axis: exact entries
            let flip = if letter == 'z' { Vector3::new(1.0, -1.0, -1.0) } else { Vector3::new(-1.0, -1.0, 1.0) };
            return (Matrix3::from_diagonal(&flip), letter);
        }
    }
    let normal = Vector3::z().cross(axis);
    (about(&normal.normalize(), normal.norm().atan2(axis.z)), 'z')
}

/// A name the spec accepts (`[A-Za-z][A-Za-z0-9_]*`).
pub fn spec_name(urdf_name: &str) -> String {
    let name: String = urdf_name.chars().map(|c| if c.is_ascii_alphanumeric() { c } else { '_' }).collect();
    if name.starts_with(|c: char| c.is_ascii_alphabetic()) { name } else { format!("l_{name}") }
}

/// A link's own mass data, in its frame.
fn own_mass(link: &Link) -> MassProperties {
    let [xx, yy, zz, xy, xz, yz] = link.inertial.inertia;
    let tensor = Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz);
    let at = Transform::origin(link.inertial.origin.xyz, link.inertial.origin.rpy);
    MassProperties { mass: link.inertial.mass, com: Vector3::zeros(), inertia: tensor }.moved(&at)
}

/// Where a joint puts its child at `position` (the joint's origin, then its motion).
fn placement(joint: &Joint, position: f64) -> Result<Transform, String> {
    let origin = Transform::origin(joint.origin.xyz, joint.origin.rpy);
    let motion = match joint.kind {
        JointType::Fixed => return Ok(origin),
        JointType::Revolute | JointType::Continuous => Transform { rotation: about(&unit_axis(joint)?, position), translation: Vector3::zeros() },
        JointType::Prismatic => Transform { rotation: Matrix3::identity(), translation: unit_axis(joint)? * position },
        _ => {
            return Err(format!("{}: a {} joint cannot be imported (revolute, continuous, prismatic and fixed can)", joint.at(), joint.kind));
        }
    };
    Ok(origin.then(&motion))
}

/// The conversion's running state.
pub struct Converter<'a> {
    tree: &'a Tree<'a>,
    overlay: &'a Overlay,
    /// One line per problem of the overlay.
    pub problems: Vec<String>,
    /// One line per problem of the URDF (what cannot be imported).
    pub urdf_problems: Vec<String>,
    /// What was done that a user should know (welded links, turned frames).
    pub notes: Vec<String>,
    /// The joints the import read: the chain's, and those of the links welded into it.
    pub used: Vec<String>,
}

impl<'a> Converter<'a> {
    /// A converter of `tree` with `overlay`.
    pub fn new(tree: &'a Tree<'a>, overlay: &'a Overlay) -> Self {
        Self { tree, overlay, problems: Vec::new(), urdf_problems: Vec::new(), notes: Vec::new(), used: Vec::new() }
    }

    /// The spec's bodies from `base` to the tool link, a comment on each
    /// (where it comes from), and the last one's turn `A`.
    pub fn bodies(&mut self, base: &str) -> Option<(Vec<Body>, Vec<String>, Matrix3<f64>)> {
        let chain = self.tree.path(base, &self.overlay.tool.link).map_err(|e| self.problems.push(e)).ok()?;
        if chain.is_empty() {
            self.problems.push(format!("tool.link: '{base}' is the base link itself: nothing moves"));
            return None;
        }
        let on_chain: Vec<&str> = chain.iter().map(|j| j.name.as_str()).collect();
        self.used.extend(on_chain.iter().map(|j| j.to_string()));
        self.mark_ground(base, &on_chain);
        let base_link = self.tree.links[base];
        let mut bodies =
            vec![Body { name: spec_name(base), mass: 0.0, com: [0.0; 3], inertia: [0.0; 6], length: [0.0; 3], orientation: [0.0; 3], joint: Vec::new() }];
        set_mass(&mut bodies[0], &own_mass(base_link), &Matrix3::identity());
        let mut comments = vec![format!("URDF link {base}, the base (fixed to the ground)")];
        let mut turn = Matrix3::identity();
        for joint in chain {
            // on a problem, go on to find the others; nothing is returned then
            let Some((body, next_turn)) = self.body(joint, &turn, bodies.last_mut()?, &on_chain) else { continue };
            bodies.push(body);
            turn = next_turn;
            let locked = match self.overlay.role(&joint.name).and_then(|r| r.motion.clone()) {
                Some(Motion::Locked(at)) => format!(", locked at {at}"),
                _ => String::new(),
            };
            comments.push(format!("URDF link {}, joint {} ({}{locked})", joint.child, joint.name, joint.kind));
        }
        Some((bodies, comments, turn))
    }

    /// The body of one chain joint; sets the parent's `length`.
    fn body(&mut self, joint: &Joint, parent_turn: &Matrix3<f64>, parent: &mut Body, on_chain: &[&str]) -> Option<(Body, Matrix3<f64>)> {
        let locked = matches!(self.overlay.role(&joint.name).and_then(|r| r.motion.as_ref()), Some(Motion::Locked(_)));
        if joint.mimic && !locked {
            self.urdf_problems.push(format!("{}: a mimic joint between base and tool cannot be imported (lock it in the overlay)", joint.at()));
            return None;
        }
        if !matches!(joint.kind, JointType::Revolute | JointType::Continuous | JointType::Prismatic | JointType::Fixed) {
            let kind = &joint.kind;
            self.urdf_problems.push(format!("{}: a {kind} joint cannot be imported (revolute, continuous, prismatic and fixed can)", joint.at()));
            return None;
        }
        let role = self.overlay.role(&joint.name);
        let motion = role.and_then(|r| r.motion.clone());
        let (placed, turn, mut dofs) = self.placed_motion(joint, motion.as_ref())?;
        for (i, e) in role.map_or(&[][..], |r| &r.elastic).iter().enumerate() {
            if dofs.iter().any(|d: &Dof| d.axis == e.axis) {
                self.problems.push(format!("joints.{}.elastic[{i}].axis: {} is the joint's own motion", joint.name, e.axis));
            }
            dofs.push(Dof {
                axis: e.axis.clone(),
                kind: DofKind::Elastic,
                spring: e.law.spring.clone(),
                damping: e.law.damping,
                motor_inertia: None,
                motor_limits: MotorLimits::default(),
            });
        }
        parent.length = (parent_turn.transpose() * placed.translation).into();
        let relative = parent_turn.transpose() * placed.rotation * turn;
        let orientation = if relative == placed.rotation && !matches!(motion, Some(Motion::Locked(_))) { joint.origin.rpy } else { to_rpy(&relative) };
        let child = joint.child.as_str();
        let mut body = Body { name: spec_name(child), mass: 0.0, com: [0.0; 3], inertia: [0.0; 6], length: [0.0; 3], orientation, joint: dofs };
        let mass = self.welded_mass(child, on_chain)?;
        set_mass(&mut body, &mass, &turn);
        Some((body, turn))
    }

    /// Where a chain joint puts its child, the frame turn `A` of the child's
    /// body, and the joint's own DOF (none if fixed or locked).
    fn placed_motion(&mut self, joint: &Joint, motion: Option<&Motion>) -> Option<(Transform, Matrix3<f64>, Vec<Dof>)> {
        let moves = !matches!(joint.kind, JointType::Fixed);
        Some(match (motion, moves) {
            (Some(Motion::Locked(at)), true) => (placement(joint, *at).map_err(|e| self.urdf_problems.push(e)).ok()?, Matrix3::identity(), Vec::new()),
            (None, false) => (placement(joint, 0.0).ok()?, Matrix3::identity(), Vec::new()),
            (Some(m), true) => {
                let axis = unit_axis(joint).map_err(|e| self.urdf_problems.push(e)).ok()?;
                let (turn, letter) = aligned(&axis);
                if turn != Matrix3::identity() {
                    self.notes.push(format!(
                        "joint {}: its axis {:?} is not +x, +y or +z: body {}'s frame is the link's turned so that the axis is its {letter}",
                        joint.name,
                        axis.as_slice(),
                        spec_name(&joint.child)
                    ));
                }
                let dof = self.motion_dof(joint, m, letter)?;
                (placement(joint, 0.0).map_err(|e| self.urdf_problems.push(e)).ok()?, turn, vec![dof])
            }
            (None, true) => {
                self.problems.push(format!("joints.{}: missing (a {} joint between base and tool: give actuated, passive or locked)", joint.name, joint.kind));
                return None;
            }
            (Some(_), false) => {
                self.problems.push(format!("joints.{}: a fixed joint in the URDF; only elastic DOFs may be added to it", joint.name));
                return None;
            }
        })
    }

    /// The spec DOF of a joint's own motion.
    fn motion_dof(&mut self, joint: &Joint, motion: &Motion, letter: char) -> Option<Dof> {
        let kind = if matches!(joint.kind, JointType::Prismatic) { 't' } else { 'r' };
        let axis = format!("{kind}{letter}");
        let from_urdf = |v: Option<f64>| v.filter(|&v| v > 0.0);
        match motion {
            Motion::Actuated { gearbox, motor_inertia, limits } => {
                // limits the overlay does not give come from the URDF's <limit>
                let limits = MotorLimits { torque: limits.torque.or(from_urdf(joint.effort)), speed: limits.speed.or(from_urdf(joint.velocity)) };
                Some(Dof {
                    axis,
                    kind: DofKind::Actuated,
                    spring: gearbox.spring.clone(),
                    damping: gearbox.damping,
                    motor_inertia: Some(*motor_inertia),
                    motor_limits: limits,
                })
            }
            Motion::Passive(law) => Some(Dof {
                axis,
                kind: DofKind::Elastic,
                spring: law.spring.clone(),
                damping: law.damping,
                motor_inertia: None,
                motor_limits: MotorLimits::default(),
            }),
            Motion::Locked(_) => None,
        }
    }

    /// The joints of what hangs off the base link beside the chain: fixed to
    /// the ground, whatever the overlay says of them.
    fn mark_ground(&mut self, link: &str, on_chain: &[&str]) {
        for joint in self.tree.children.get(link).map_or(&[][..], Vec::as_slice) {
            if !on_chain.contains(&joint.name.as_str()) {
                self.used.push(joint.name.clone());
                self.mark_ground(&joint.child, on_chain);
            }
        }
    }

    /// A chain link's mass data with everything that hangs off it, in its frame.
    fn welded_mass(&mut self, link: &str, on_chain: &[&str]) -> Option<MassProperties> {
        let mut mass = own_mass(self.tree.links[link]);
        for joint in self.tree.children.get(link).map_or(&[][..], Vec::as_slice) {
            if on_chain.contains(&joint.name.as_str()) {
                continue;
            }
            self.used.push(joint.name.clone());
            let role = self.overlay.role(&joint.name);
            if role.is_some_and(|r| !r.elastic.is_empty()) {
                self.problems.push(format!("joints.{}.elastic: the joint is off the chain from base to tool; only chain joints may add DOFs", joint.name));
            }
            let at = match (&joint.kind, role.and_then(|r| r.motion.clone())) {
                (JointType::Fixed, None) => 0.0,
                (JointType::Fixed, Some(_)) => {
                    self.problems.push(format!("joints.{}: a fixed joint in the URDF; nothing to say of it", joint.name));
                    0.0
                }
                (_, Some(Motion::Locked(at))) => at,
                (kind, _) => {
                    self.problems.push(format!(
                        "joints.{}: a {kind} joint off the chain (at link {link}) must be locked, e.g. joints: {{{}: {{locked: 0.0}}}}",
                        joint.name, joint.name
                    ));
                    continue;
                }
            };
            let pose = placement(joint, at).map_err(|e| self.urdf_problems.push(e)).ok()?;
            let branch = self.welded_mass(&joint.child, on_chain)?;
            if branch.mass > 0.0 {
                self.notes.push(format!("link {}: welded into {} ({} kg)", joint.child, spec_name(link), branch.mass));
            }
            mass = mass.welded(&branch.moved(&pose));
        }
        Some(mass)
    }
}

/// Write mass data (in the link's frame) into a body whose frame is the link's turned by `turn`.
fn set_mass(body: &mut Body, mass: &MassProperties, turn: &Matrix3<f64>) {
    let seen = mass.moved(&Transform { rotation: turn.transpose(), translation: Vector3::zeros() });
    let j = seen.inertia;
    body.mass = seen.mass;
    body.com = seen.com.into();
    body.inertia = [j[(0, 0)], j[(1, 1)], j[(2, 2)], j[(0, 1)], j[(0, 2)], j[(1, 2)]];
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn alignment_puts_the_axis_on_a_coordinate_axis() {
        for axis in [Vector3::new(0.0, -1.0, 0.0), Vector3::new(0.0, 0.0, -1.0), Vector3::new(-1.0, 0.0, 0.0), Vector3::new(1.0, 2.0, -2.0) / 3.0, Vector3::y()]
        {
            let (turn, letter) = aligned(&axis);
            let k = ['x', 'y', 'z'].iter().position(|c| *c == letter).unwrap();
            assert!((turn * Vector3::ith(k, 1.0) - axis).amax() < 1e-15, "{axis:?}");
            assert!((turn.determinant() - 1.0).abs() < 1e-15);
        }
    }

    #[test]
    fn names_are_made_fit_for_the_spec() {
        assert_eq!(spec_name("panda_link0"), "panda_link0");
        assert_eq!(spec_name("base-link.1"), "base_link_1");
        assert_eq!(spec_name("0link"), "l_0link");
    }
}
