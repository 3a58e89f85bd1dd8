//! Reading a URDF: the parts that make the dynamics, that is each link's
//! inertial data and each joint's type, origin, axis, limits and links.
//! Visuals, collisions, transmissions and simulator tags are not read (a
//! mesh without a file name does not stop an import). Every problem names
//! its line; defaults are URDF's (no `<origin>`: zero, no `<axis>`: `1 0 0`,
//! no `<inertial>`: massless).

use roxmltree::Node;
use std::fmt;

/// A URDF `origin`: translation, then roll-pitch-yaw turn.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Pose {
    /// Translation.
    pub xyz: [f64; 3],
    /// Turn, `Rz(yaw) Ry(pitch) Rx(roll)`.
    pub rpy: [f64; 3],
}

/// A link's `<inertial>`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Inertial {
    /// Frame of the centre of mass and the inertia axes, in the link's frame.
    pub origin: Pose,
    /// Mass.
    pub mass: f64,
    /// Inertia about the centre of mass, `ixx iyy izz ixy ixz iyz`.
    pub inertia: [f64; 6],
}

/// A URDF link.
#[derive(Debug, Clone, PartialEq)]
pub struct Link {
    /// Its name.
    pub name: String,
    /// Its mass data (zero if it has none).
    pub inertial: Inertial,
}

/// A joint's `type`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum JointType {
    /// A rotation within limits.
    Revolute,
    /// A rotation without limits.
    Continuous,
    /// A translation.
    Prismatic,
    /// No motion.
    Fixed,
    /// Another type (floating, planar, ...): not imported.
    Other(String),
}

impl fmt::Display for JointType {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::Revolute => "revolute",
            Self::Continuous => "continuous",
            Self::Prismatic => "prismatic",
            Self::Fixed => "fixed",
            Self::Other(kind) => kind,
        })
    }
}

/// A URDF joint.
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    /// Its name.
    pub name: String,
    /// Its type.
    pub kind: JointType,
    /// The child's frame at zero motion, in the parent's frame.
    pub origin: Pose,
    /// Parent link.
    pub parent: String,
    /// Child link.
    pub child: String,
    /// Axis, in the joint's frame (not normalised).
    pub axis: [f64; 3],
    /// `<limit effort>`, if given.
    pub effort: Option<f64>,
    /// `<limit velocity>`, if given.
    pub velocity: Option<f64>,
    /// Whether it mimics another joint.
    pub mimic: bool,
    /// Its line in the file.
    pub line: u32,
}

impl Joint {
    /// `line L: joint NAME`, to start a message.
    pub fn at(&self) -> String {
        format!("line {}: joint {}", self.line, self.name)
    }
}

/// A URDF robot: its name, links and joints.
#[derive(Debug, Clone, PartialEq)]
pub struct Robot {
    /// The robot's name.
    pub name: String,
    /// Links, in file order.
    pub links: Vec<Link>,
    /// Joints, in file order.
    pub joints: Vec<Joint>,
}

/// Reads attributes, collecting problems with their lines.
struct Reader<'a, 'input> {
    doc: &'a roxmltree::Document<'input>,
    problems: Vec<String>,
}

impl<'input> Reader<'_, 'input> {
    fn line(&self, node: Node) -> u32 {
        self.doc.text_pos_at(node.range().start).row
    }

    fn fail(&mut self, node: Node, what: String) {
        let line = self.line(node);
        self.problems.push(format!("line {line}: {what}"));
    }

    /// `K` finite numbers from attribute `attribute` of `node`, or `default` if it is absent.
    fn numbers<const K: usize>(&mut self, node: Node, attribute: &str, default: Option<[f64; K]>, what: &str) -> [f64; K] {
        let Some(text) = node.attribute(attribute) else {
            if default.is_none() {
                self.fail(node, format!("{what}: <{}> has no {attribute}", node.tag_name().name()));
            }
            return default.unwrap_or([0.0; K]);
        };
        let values: Vec<Option<f64>> = text.split_whitespace().map(|v| v.parse::<f64>().ok().filter(|x| x.is_finite())).collect();
        match <[Option<f64>; K]>::try_from(values) {
            Ok(values) if values.iter().all(Option::is_some) => values.map(|v| v.unwrap_or_default()),
            _ => {
                self.fail(node, format!("{what}: {attribute}=\"{text}\" must be {K} finite number{}", if K > 1 { "s" } else { "" }));
                [0.0; K]
            }
        }
    }

    fn pose(&mut self, parent: Node, what: &str) -> Pose {
        match child(parent, "origin") {
            Some(origin) => Pose { xyz: self.numbers(origin, "xyz", Some([0.0; 3]), what), rpy: self.numbers(origin, "rpy", Some([0.0; 3]), what) },
            None => Pose::default(),
        }
    }

    fn name(&mut self, node: Node) -> String {
        match node.attribute("name") {
            Some(name) => name.to_owned(),
            None => {
                self.fail(node, format!("<{}> without a name", node.tag_name().name()));
                String::new()
            }
        }
    }

    fn link(&mut self, node: Node) -> Link {
        let name = self.name(node);
        let what = format!("link {name}");
        let inertial = child(node, "inertial").map_or_else(Inertial::default, |inertial| {
            let mass = child(inertial, "mass").map_or(0.0, |m| self.numbers::<1>(m, "value", None, &what)[0]);
            let inertia = child(inertial, "inertia")
                .map_or([0.0; 6], |i| ["ixx", "iyy", "izz", "ixy", "ixz", "iyz"].map(|key| self.numbers::<1>(i, key, Some([0.0]), &what)[0]));
            Inertial { origin: self.pose(inertial, &what), mass, inertia }
        });
        Link { name, inertial }
    }

    fn joint(&mut self, node: Node) -> Joint {
        let name = self.name(node);
        let what = format!("joint {name}");
        let kind = match node.attribute("type").unwrap_or("") {
            "revolute" => JointType::Revolute,
            "continuous" => JointType::Continuous,
            "prismatic" => JointType::Prismatic,
            "fixed" => JointType::Fixed,
            other => JointType::Other(other.to_owned()),
        };
        let mut end = |tag: &str| match child(node, tag).and_then(|n| n.attribute("link")) {
            Some(link) => link.to_owned(),
            None => {
                self.fail(node, format!("{what}: no <{tag} link=...>"));
                String::new()
            }
        };
        let (parent, child_link) = (end("parent"), end("child"));
        let axis = child(node, "axis").map_or([1.0, 0.0, 0.0], |a| self.numbers(a, "xyz", Some([1.0, 0.0, 0.0]), &what));
        let limit = child(node, "limit");
        let mut limit_value = |key: &str| limit.filter(|l| l.attribute(key).is_some()).map(|l| self.numbers::<1>(l, key, None, &what)[0]);
        let (effort, velocity) = (limit_value("effort"), limit_value("velocity"));
        let (origin, line) = (self.pose(node, &what), self.line(node));
        Joint { origin, name, kind, parent, child: child_link, axis, effort, velocity, mimic: child(node, "mimic").is_some(), line }
    }
}

/// The first child element of `node` named `tag`.
fn child<'a, 'input>(node: Node<'a, 'input>, tag: &str) -> Option<Node<'a, 'input>> {
    node.children().find(|n| n.has_tag_name(tag))
}

/// Parse URDF text; every problem, one line each, on failure.
pub fn parse(text: &str) -> Result<Robot, Vec<String>> {
    let doc = roxmltree::Document::parse(text).map_err(|e| vec![format!("invalid XML: {e}")])?;
    let root = doc.root_element();
    if !root.has_tag_name("robot") {
        return Err(vec![format!("the root element is <{}>, not <robot>", root.tag_name().name())]);
    }
    let mut reader = Reader { doc: &doc, problems: Vec::new() };
    let name = root.attribute("name").unwrap_or_default().to_owned();
    let links = root.children().filter(|n| n.has_tag_name("link")).map(|n| reader.link(n)).collect();
    let joints = root.children().filter(|n| n.has_tag_name("joint")).map(|n| reader.joint(n)).collect();
    if reader.problems.is_empty() { Ok(Robot { name, links, joints }) } else { Err(reader.problems) }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_what_the_dynamics_need_with_urdf_defaults() {
        let text = r#"<robot name="r">
  <link name="a"><visual><geometry><mesh/></geometry></visual></link>
  <link name="b"><inertial><origin xyz="0 0 0.1"/><mass value="2"/><inertia ixx="1" iyy="2" izz="3" ixy="0.1"/></inertial></link>
  <joint name="j" type="revolute"><parent link="a"/><child link="b"/><limit effort="10" velocity="2" lower="-1" upper="1"/></joint>
</robot>"#;
        let robot = parse(text).unwrap();
        assert_eq!(robot.links[0].inertial, Inertial::default());
        assert_eq!(robot.links[1].inertial.inertia, [1.0, 2.0, 3.0, 0.1, 0.0, 0.0]);
        assert_eq!(robot.links[1].inertial.origin.xyz, [0.0, 0.0, 0.1]);
        let j = &robot.joints[0];
        assert_eq!((j.kind.clone(), j.axis, j.origin, j.effort, j.velocity), (JointType::Revolute, [1.0, 0.0, 0.0], Pose::default(), Some(10.0), Some(2.0)));
    }

    #[test]
    fn problems_name_their_line() {
        let text = "<robot name=\"r\">\n<link name=\"a\"/>\n<joint name=\"j\" type=\"fixed\">\n<parent link=\"a\"/>\n<origin xyz=\"0 nan 0\"/>\n</joint>\n<link><inertial><mass value=\"x\"/></inertial></link>\n</robot>";
        let problems = parse(text).unwrap_err();
        assert_eq!(
            problems,
            [
                "line 7: <link> without a name",
                "line 7: link : value=\"x\" must be 1 finite number",
                "line 3: joint j: no <child link=...>",
                "line 5: joint j: xyz=\"0 nan 0\" must be 3 finite numbers",
            ]
        );
        assert!(parse("<robot><link").unwrap_err()[0].starts_with("invalid XML: "));
        assert_eq!(parse("<model/>").unwrap_err(), ["the root element is <model>, not <robot>"]);
    }
}
