//! A URDF reader: links with inertials and collision primitives, revolute and fixed joints.
//!
//! Errors name the file and the line of the offending element. Besides URDF's box, cylinder and sphere
//! it reads `<capsule radius length>` (a capsule along local z, as SDF and Drake write it).

use crate::math::{quat_from_rpy, DMat3, DVec3, Pose};

use super::RobotError;

#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    Box {
        half_extents: DVec3,
    },
    /// Along the local z axis; `half_length` excludes the caps.
    Capsule {
        radius: f64,
        half_length: f64,
    },
    /// Along the local z axis.
    Cylinder {
        radius: f64,
        half_length: f64,
    },
    Sphere {
        radius: f64,
    },
}

#[derive(Clone, Debug, PartialEq)]
pub struct Collision {
    pub origin: Pose,
    pub shape: Shape,
}

/// Mass properties in the link frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Inertial {
    pub mass: f64,
    pub center_of_mass: DVec3,
    /// About the centre of mass, in the link frame's axes.
    pub inertia: DMat3,
}

#[derive(Clone, Debug, PartialEq)]
pub struct UrdfLink {
    pub name: String,
    pub inertial: Option<Inertial>,
    pub collisions: Vec<Collision>,
}

#[derive(Clone, Debug, PartialEq)]
pub enum JointKind {
    Revolute {
        axis: DVec3,
        lower: f64,
        upper: f64,
        effort: f64,
        velocity: f64,
    },
    Fixed,
}

#[derive(Clone, Debug, PartialEq)]
pub struct UrdfJoint {
    pub name: String,
    pub parent: String,
    pub child: String,
    /// The child link's frame in the parent link's frame at zero joint angle.
    pub origin: Pose,
    pub kind: JointKind,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Urdf {
    pub name: String,
    pub links: Vec<UrdfLink>,
    pub joints: Vec<UrdfJoint>,
}

struct Ctx<'a> {
    file: &'a str,
    doc: &'a roxmltree::Document<'a>,
}

impl Ctx<'_> {
    fn err(&self, node: roxmltree::Node, message: impl Into<String>) -> RobotError {
        let line = self.doc.text_pos_at(node.range().start).row;
        RobotError::Urdf {
            file: self.file.to_string(),
            line,
            message: message.into(),
        }
    }

    fn attr<'n>(&self, node: roxmltree::Node<'n, 'n>, name: &str) -> Result<&'n str, RobotError> {
        node.attribute(name).ok_or_else(|| {
            self.err(
                node,
                format!("<{}> is missing attribute '{name}'", node.tag_name().name()),
            )
        })
    }

    fn number(&self, node: roxmltree::Node, name: &str) -> Result<f64, RobotError> {
        let text = self.attr(node, name)?;
        parse_finite(text).ok_or_else(|| {
            self.err(
                node,
                format!(
                    "attribute '{name}' of <{}> is not a finite number: '{text}'",
                    node.tag_name().name()
                ),
            )
        })
    }

    fn vector(&self, node: roxmltree::Node, name: &str, default: Option<DVec3>) -> Result<DVec3, RobotError> {
        let Some(text) = node.attribute(name) else {
            return default.ok_or_else(|| {
                self.err(
                    node,
                    format!("<{}> is missing attribute '{name}'", node.tag_name().name()),
                )
            });
        };
        let parts: Option<Vec<f64>> = text.split_whitespace().map(parse_finite).collect();
        match parts.as_deref() {
            Some([x, y, z]) => Ok(DVec3::new(*x, *y, *z)),
            _ => Err(self.err(
                node,
                format!(
                    "attribute '{name}' of <{}> must be three finite numbers, got '{text}'",
                    node.tag_name().name()
                ),
            )),
        }
    }

    fn origin(&self, parent: roxmltree::Node) -> Result<Pose, RobotError> {
        match child(parent, "origin") {
            None => Ok(Pose::IDENTITY),
            Some(o) => {
                let xyz = self.vector(o, "xyz", Some(DVec3::ZERO))?;
                let rpy = self.vector(o, "rpy", Some(DVec3::ZERO))?;
                Ok(Pose::new(xyz, quat_from_rpy(rpy.x, rpy.y, rpy.z)))
            }
        }
    }

    fn positive(&self, node: roxmltree::Node, name: &str) -> Result<f64, RobotError> {
        let v = self.number(node, name)?;
        if v <= 0.0 {
            return Err(self.err(node, format!("attribute '{name}' must be positive, got {v}")));
        }
        Ok(v)
    }
}

fn parse_finite(text: &str) -> Option<f64> {
    text.trim().parse::<f64>().ok().filter(|v| v.is_finite())
}

fn child<'a, 'i>(node: roxmltree::Node<'a, 'i>, tag: &str) -> Option<roxmltree::Node<'a, 'i>> {
    node.children().find(|c| c.is_element() && c.tag_name().name() == tag)
}

fn children<'a, 'i>(node: roxmltree::Node<'a, 'i>, tag: &'a str) -> impl Iterator<Item = roxmltree::Node<'a, 'i>> + 'a {
    node.children()
        .filter(move |c| c.is_element() && c.tag_name().name() == tag)
}

/// Parses URDF text; `file` is only used in error messages.
pub fn parse_urdf(text: &str, file: &str) -> Result<Urdf, RobotError> {
    let doc = roxmltree::Document::parse(text).map_err(|e| RobotError::Urdf {
        file: file.to_string(),
        line: e.pos().row,
        message: format!("not well-formed XML: {e}"),
    })?;
    let ctx = Ctx { file, doc: &doc };
    let root = doc.root_element();
    if root.tag_name().name() != "robot" {
        return Err(ctx.err(
            root,
            format!("the root element must be <robot>, found <{}>", root.tag_name().name()),
        ));
    }
    let name = root.attribute("name").unwrap_or("robot").to_string();
    let links = children(root, "link")
        .map(|l| parse_link(&ctx, l))
        .collect::<Result<Vec<_>, _>>()?;
    let joints = children(root, "joint")
        .map(|j| parse_joint(&ctx, j))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(Urdf { name, links, joints })
}

fn parse_link(ctx: &Ctx, node: roxmltree::Node) -> Result<UrdfLink, RobotError> {
    let name = ctx.attr(node, "name")?.to_string();
    let inertial = match child(node, "inertial") {
        None => None,
        Some(i) => {
            let origin = ctx.origin(i)?;
            let mass_node = child(i, "mass").ok_or_else(|| ctx.err(i, "<inertial> has no <mass>"))?;
            let mass = ctx.number(mass_node, "value")?;
            if mass < 0.0 {
                return Err(ctx.err(mass_node, format!("mass must not be negative, got {mass}")));
            }
            let t = child(i, "inertia").ok_or_else(|| ctx.err(i, "<inertial> has no <inertia>"))?;
            let (ixx, ixy, ixz) = (ctx.number(t, "ixx")?, ctx.number(t, "ixy")?, ctx.number(t, "ixz")?);
            let (iyy, iyz, izz) = (ctx.number(t, "iyy")?, ctx.number(t, "iyz")?, ctx.number(t, "izz")?);
            let local = DMat3::from_cols(
                DVec3::new(ixx, ixy, ixz),
                DVec3::new(ixy, iyy, iyz),
                DVec3::new(ixz, iyz, izz),
            );
            // Express the tensor in the link's axes: R I Rᵀ.
            let r = DMat3::from_quat(origin.rotation);
            let inertia = r * local * r.transpose();
            Some(Inertial {
                mass,
                center_of_mass: origin.translation,
                inertia,
            })
        }
    };
    let collisions = children(node, "collision")
        .map(|c| {
            let origin = ctx.origin(c)?;
            let geometry = child(c, "geometry").ok_or_else(|| ctx.err(c, "<collision> has no <geometry>"))?;
            let shape_node = geometry
                .children()
                .find(|n| n.is_element())
                .ok_or_else(|| ctx.err(geometry, "<geometry> is empty"))?;
            let shape = match shape_node.tag_name().name() {
                "box" => {
                    let size = ctx.vector(shape_node, "size", None)?;
                    if size.min_element() <= 0.0 {
                        return Err(ctx.err(shape_node, "box sizes must be positive"));
                    }
                    Shape::Box {
                        half_extents: size / 2.0,
                    }
                }
                "capsule" => Shape::Capsule {
                    radius: ctx.positive(shape_node, "radius")?,
                    half_length: ctx.positive(shape_node, "length")? / 2.0,
                },
                "cylinder" => Shape::Cylinder {
                    radius: ctx.positive(shape_node, "radius")?,
                    half_length: ctx.positive(shape_node, "length")? / 2.0,
                },
                "sphere" => Shape::Sphere {
                    radius: ctx.positive(shape_node, "radius")?,
                },
                other => {
                    return Err(ctx.err(
                        shape_node,
                        format!("collision geometry <{other}> is not supported (use box, capsule, cylinder or sphere)"),
                    ))
                }
            };
            Ok(Collision { origin, shape })
        })
        .collect::<Result<Vec<_>, RobotError>>()?;
    Ok(UrdfLink {
        name,
        inertial,
        collisions,
    })
}

fn parse_joint(ctx: &Ctx, node: roxmltree::Node) -> Result<UrdfJoint, RobotError> {
    let name = ctx.attr(node, "name")?.to_string();
    let kind_name = ctx.attr(node, "type")?;
    let link_of = |tag: &str| -> Result<String, RobotError> {
        let n = child(node, tag).ok_or_else(|| ctx.err(node, format!("joint '{name}' has no <{tag}>")))?;
        Ok(ctx.attr(n, "link")?.to_string())
    };
    let parent = link_of("parent")?;
    let child_link = link_of("child")?;
    let origin = ctx.origin(node)?;
    let kind = match kind_name {
        "fixed" => JointKind::Fixed,
        "revolute" => {
            let axis = match child(node, "axis") {
                None => DVec3::X,
                Some(a) => ctx.vector(a, "xyz", None)?,
            };
            if axis.length() < 1e-9 {
                return Err(ctx.err(node, format!("joint '{name}' has a zero axis")));
            }
            let limit =
                child(node, "limit").ok_or_else(|| ctx.err(node, format!("revolute joint '{name}' has no <limit>")))?;
            let (lower, upper) = (ctx.number(limit, "lower")?, ctx.number(limit, "upper")?);
            if lower > upper {
                return Err(ctx.err(
                    limit,
                    format!("joint '{name}': lower limit {lower} is above upper limit {upper}"),
                ));
            }
            JointKind::Revolute {
                axis: axis.normalize(),
                lower,
                upper,
                effort: ctx.positive(limit, "effort")?,
                velocity: ctx.positive(limit, "velocity")?,
            }
        }
        other => {
            return Err(ctx.err(
                node,
                format!("joint '{name}' has type '{other}'; only revolute and fixed are supported"),
            ))
        }
    };
    Ok(UrdfJoint {
        name,
        parent,
        child: child_link,
        origin,
        kind,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn err_text(text: &str) -> String {
        parse_urdf(text, "bad.urdf").unwrap_err().to_string()
    }

    #[test]
    fn malformed_xml_names_file_and_line() {
        let e = err_text("<robot name=\"r\">\n<link name=\"a\">\n</robot>");
        assert!(e.contains("bad.urdf:3"), "{e}");
    }

    #[test]
    fn bad_number_names_its_line() {
        let text = "<robot name=\"r\">\n  <link name=\"a\">\n    <inertial>\n      <mass value=\"nan\"/>\n      <inertia ixx=\"1\" ixy=\"0\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"1\"/>\n    </inertial>\n  </link>\n</robot>";
        let e = err_text(text);
        assert!(e.contains("bad.urdf:4") && e.contains("value"), "{e}");
    }

    #[test]
    fn unsupported_joint_type_is_refused() {
        let text = "<robot name=\"r\"><link name=\"a\"/><link name=\"b\"/>\n<joint name=\"j\" type=\"planar\"><parent link=\"a\"/><child link=\"b\"/></joint></robot>";
        let e = err_text(text);
        assert!(e.contains("planar") && e.contains(":2"), "{e}");
    }

    #[test]
    fn inertia_is_rotated_into_the_link_frame() {
        let text = r#"<robot name="r"><link name="a"><inertial><origin xyz="0 0 1" rpy="0 0 1.5707963267948966"/>
            <mass value="2"/><inertia ixx="1" ixy="0" ixz="0" iyy="2" iyz="0" izz="3"/></inertial></link></robot>"#;
        let urdf = parse_urdf(text, "r.urdf").unwrap();
        let i = urdf.links[0].inertial.as_ref().unwrap();
        // A quarter turn about z swaps the x and y moments.
        assert!((i.inertia.x_axis.x - 2.0).abs() < 1e-9 && (i.inertia.y_axis.y - 1.0).abs() < 1e-9);
        assert_eq!(i.center_of_mass, DVec3::new(0.0, 0.0, 1.0));
    }
}
