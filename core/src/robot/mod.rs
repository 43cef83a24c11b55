//! The robot model: bodies, actuated joints, keypoints, default pose and PD gains, built from a URDF and
//! a small TOML file. Another robot is another pair of files, not new code.

mod config;
mod urdf;

use std::collections::HashMap;
use std::path::Path;

pub use config::{PdGains, RobotConfig};
pub use urdf::{parse_urdf, Collision, Inertial, JointKind, Shape, Urdf, UrdfJoint, UrdfLink};

use crate::math::{DMat3, DVec3, Pose};

#[derive(Debug, thiserror::Error)]
pub enum RobotError {
    #[error("{file}:{line}: {message}")]
    Urdf { file: String, line: u32, message: String },
    #[error("{file}: {message}")]
    Config { file: String, message: String },
    #[error("cannot read {file}: {source}")]
    Io { file: String, source: std::io::Error },
}

/// A rigid body of the articulation. Links joined by fixed joints are folded into one body.
#[derive(Clone, Debug)]
pub struct Body {
    pub name: String,
    pub parent: Option<usize>,
    /// The actuated joint between this body and its parent, as an index into [`RobotModel::joints`].
    pub joint: Option<usize>,
    /// This body's frame in its parent's frame at zero joint angle (the joint frame).
    pub origin: Pose,
    /// Mass properties in this body's frame, folded links included.
    pub inertial: Inertial,
    pub collisions: Vec<Collision>,
}

#[derive(Clone, Debug)]
pub struct Joint {
    pub name: String,
    /// The child body this joint moves.
    pub body: usize,
    /// Unit axis in the child body's frame.
    pub axis: DVec3,
    pub lower: f64,
    pub upper: f64,
    /// Largest torque magnitude the actuator can apply (N·m).
    pub effort: f64,
    /// Largest speed (rad/s).
    pub velocity: f64,
    pub stiffness: f64,
    pub damping: f64,
    pub default_position: f64,
    pub lower_body: bool,
}

/// A tracked point: a body's origin or a frame fixed to a body.
#[derive(Clone, Debug)]
pub struct Keypoint {
    pub name: String,
    pub body: usize,
    pub offset: DVec3,
    pub lower_body: bool,
}

#[derive(Clone, Debug)]
pub struct RobotModel {
    pub name: String,
    /// Parents come before their children; body 0 is the floating root.
    pub bodies: Vec<Body>,
    /// In the configured order used by actions, observations and motions.
    pub joints: Vec<Joint>,
    pub keypoints: Vec<Keypoint>,
    /// Bodies allowed to touch the ground.
    pub feet: Vec<usize>,
    pub spawn_height: f64,
}

const H1_CONFIG: &str = include_str!("../../../assets/robots/h1/h1.toml");
const H1_URDF: &str = include_str!("../../../assets/robots/h1/h1.urdf");

impl RobotModel {
    /// The Unitree H1, embedded in the binary.
    pub fn h1() -> RobotModel {
        Self::from_texts(
            H1_CONFIG,
            "assets/robots/h1/h1.toml",
            H1_URDF,
            "assets/robots/h1/h1.urdf",
        )
        .expect("the embedded H1 description is valid (checked by tests)")
    }

    /// The embedded H1, parsed once per process, for callers that only read it many times over (the run
    /// config's checks at every parse, the fuzz targets).
    pub fn h1_cached() -> &'static RobotModel {
        static H1: std::sync::OnceLock<RobotModel> = std::sync::OnceLock::new();
        H1.get_or_init(RobotModel::h1)
    }

    /// Loads a robot from its TOML file; the URDF path inside it is relative to that file.
    pub fn from_config_file(path: &Path) -> Result<RobotModel, RobotError> {
        let read = |p: &Path| {
            std::fs::read_to_string(p).map_err(|source| RobotError::Io {
                file: p.display().to_string(),
                source,
            })
        };
        let config_text = read(path)?;
        let config = RobotConfig::parse(&config_text, &path.display().to_string())?;
        let urdf_path = path.parent().unwrap_or(Path::new(".")).join(&config.urdf);
        let urdf_text = read(&urdf_path)?;
        let urdf = parse_urdf(&urdf_text, &urdf_path.display().to_string())?;
        Self::build(&urdf, &config, &path.display().to_string())
    }

    pub fn from_texts(config: &str, config_file: &str, urdf: &str, urdf_file: &str) -> Result<RobotModel, RobotError> {
        let config_parsed = RobotConfig::parse(config, config_file)?;
        let urdf = parse_urdf(urdf, urdf_file)?;
        Self::build(&urdf, &config_parsed, config_file)
    }

    /// Builds the model from a parsed URDF and its configuration.
    pub fn build(urdf: &Urdf, config: &RobotConfig, config_file: &str) -> Result<RobotModel, RobotError> {
        let cfg_err = |message: String| RobotError::Config {
            file: config_file.to_string(),
            message,
        };
        let tree = LinkTree::new(urdf).map_err(cfg_err)?;

        // Fold fixed-joint children into their parent; keep a frame for each folded link.
        let mut bodies: Vec<Body> = Vec::new();
        let mut frames: HashMap<String, (usize, Pose)> = HashMap::new();
        let mut revolute_of_body: Vec<Option<&UrdfJoint>> = Vec::new();
        for &link_index in &tree.order {
            let link = &urdf.links[link_index];
            let joint = tree.parent_joint[link_index].map(|j| &urdf.joints[j]);
            match joint {
                Some(j) if matches!(j.kind, JointKind::Fixed) => {
                    let (body, parent_offset) = frames[&j.parent];
                    let offset = parent_offset.compose(&j.origin);
                    fold_link_into(&mut bodies[body], link, &offset);
                    frames.insert(link.name.clone(), (body, offset));
                }
                _ => {
                    let parent = joint.map(|j| frames[&j.parent]);
                    if let Some((_, offset)) = parent {
                        if offset != Pose::IDENTITY {
                            return Err(cfg_err(format!(
                                "link '{}' hangs from a fixed-joint frame; attach it to a body link instead",
                                link.name
                            )));
                        }
                    }
                    let index = bodies.len();
                    let mut body = Body {
                        name: link.name.clone(),
                        parent: parent.map(|(b, _)| b),
                        joint: None,
                        origin: joint.map(|j| j.origin).unwrap_or(Pose::IDENTITY),
                        inertial: Inertial {
                            mass: 0.0,
                            center_of_mass: DVec3::ZERO,
                            inertia: DMat3::ZERO,
                        },
                        collisions: Vec::new(),
                    };
                    fold_link_into(&mut body, link, &Pose::IDENTITY);
                    bodies.push(body);
                    revolute_of_body.push(joint);
                    frames.insert(link.name.clone(), (index, Pose::IDENTITY));
                }
            }
        }

        let mut joints = Vec::with_capacity(config.joints.len());
        for (index, name) in config.joints.iter().enumerate() {
            let body = revolute_of_body
                .iter()
                .position(|j| j.is_some_and(|j| &j.name == name))
                .ok_or_else(|| cfg_err(format!("joints[{index}]: '{name}' is not a revolute joint of the URDF")))?;
            if joints.iter().any(|j: &Joint| &j.name == name) {
                return Err(cfg_err(format!("joints[{index}]: '{name}' is listed twice")));
            }
            let urdf_joint = revolute_of_body[body].expect("found above");
            let JointKind::Revolute {
                axis,
                lower,
                upper,
                effort,
                velocity,
            } = urdf_joint.kind
            else {
                unreachable!("only revolute joints create bodies with a joint")
            };
            bodies[body].joint = Some(index);
            joints.push(Joint {
                name: name.clone(),
                body,
                axis,
                lower,
                upper,
                effort,
                velocity,
                stiffness: config.pd.stiffness_for(name).map_err(&cfg_err)?,
                damping: config.pd.damping_for(name).map_err(&cfg_err)?,
                default_position: config.default_pose.get(name).copied().unwrap_or(0.0),
                lower_body: config.lower_body_joints.contains(name),
            });
        }
        if let Some(missing) = revolute_of_body
            .iter()
            .flatten()
            .find(|j| !config.joints.contains(&j.name))
        {
            return Err(cfg_err(format!(
                "the URDF's revolute joint '{}' is not listed in `joints`",
                missing.name
            )));
        }
        for name in config.default_pose.keys().chain(&config.lower_body_joints) {
            if !config.joints.contains(name) {
                return Err(cfg_err(format!(
                    "'{name}' is used in the config but is not in `joints`"
                )));
            }
        }
        for j in &joints {
            if j.default_position < j.lower || j.default_position > j.upper {
                return Err(cfg_err(format!(
                    "default_pose.{} = {} is outside the joint's limits [{}, {}]",
                    j.name, j.default_position, j.lower, j.upper
                )));
            }
        }

        let frame = |name: &str, field: &str| {
            frames
                .get(name)
                .copied()
                .ok_or_else(|| cfg_err(format!("{field}: '{name}' is not a link of the URDF")))
        };
        let mut keypoints = Vec::with_capacity(config.keypoints.len());
        for (i, name) in config.keypoints.iter().enumerate() {
            let (body, offset) = frame(name, &format!("keypoints[{i}]"))?;
            if offset.rotation.angle_between(glam::DQuat::IDENTITY) > 1e-9 {
                return Err(cfg_err(format!("keypoints[{i}]: frame '{name}' must not be rotated")));
            }
            keypoints.push(Keypoint {
                name: name.clone(),
                body,
                offset: offset.translation,
                lower_body: config.lower_body_keypoints.contains(name),
            });
        }
        for name in &config.lower_body_keypoints {
            if !config.keypoints.contains(name) {
                return Err(cfg_err(format!("lower_body_keypoints: '{name}' is not in `keypoints`")));
            }
        }
        let feet = config
            .feet
            .iter()
            .map(|name| {
                let (body, _) = frame(name, "feet")?;
                Ok(body)
            })
            .collect::<Result<Vec<_>, RobotError>>()?;
        Ok(RobotModel {
            name: config.name.clone(),
            bodies,
            joints,
            keypoints,
            feet,
            spawn_height: config.spawn_height,
        })
    }

    pub fn num_joints(&self) -> usize {
        self.joints.len()
    }

    pub fn num_keypoints(&self) -> usize {
        self.keypoints.len()
    }

    pub fn default_q(&self) -> Vec<f64> {
        self.joints.iter().map(|j| j.default_position).collect()
    }

    pub fn body_index(&self, name: &str) -> Option<usize> {
        self.bodies.iter().position(|b| b.name == name)
    }

    pub fn joint_index(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }

    pub fn keypoint_index(&self, name: &str) -> Option<usize> {
        self.keypoints.iter().position(|k| k.name == name)
    }

    pub fn total_mass(&self) -> f64 {
        self.bodies.iter().map(|b| b.inertial.mass).sum()
    }

    /// True when `ancestor` is `body` or lies on the path from `body` to the root.
    pub fn is_ancestor(&self, ancestor: usize, body: usize) -> bool {
        let mut current = Some(body);
        while let Some(b) = current {
            if b == ancestor {
                return true;
            }
            current = self.bodies[b].parent;
        }
        false
    }

    /// Clamps joint positions into their limits; returns how many were clamped.
    pub fn clamp_to_limits(&self, q: &mut [f64]) -> usize {
        let mut clamped = 0;
        for (v, j) in q.iter_mut().zip(&self.joints) {
            let c = v.clamp(j.lower, j.upper);
            if c != *v {
                clamped += 1;
                *v = c;
            }
        }
        clamped
    }
}

/// Parent links before children, from the one root link.
struct LinkTree {
    order: Vec<usize>,
    parent_joint: Vec<Option<usize>>,
}

impl LinkTree {
    fn new(urdf: &Urdf) -> Result<LinkTree, String> {
        let index: HashMap<&str, usize> = urdf
            .links
            .iter()
            .enumerate()
            .map(|(i, l)| (l.name.as_str(), i))
            .collect();
        if index.len() != urdf.links.len() {
            return Err("the URDF has two links with the same name".into());
        }
        let mut parent_joint = vec![None; urdf.links.len()];
        let mut children: Vec<Vec<usize>> = vec![Vec::new(); urdf.links.len()];
        for (ji, j) in urdf.joints.iter().enumerate() {
            let p = *index
                .get(j.parent.as_str())
                .ok_or(format!("joint '{}': unknown parent link '{}'", j.name, j.parent))?;
            let c = *index
                .get(j.child.as_str())
                .ok_or(format!("joint '{}': unknown child link '{}'", j.name, j.child))?;
            if parent_joint[c].replace(ji).is_some() {
                return Err(format!("link '{}' is the child of two joints", j.child));
            }
            children[p].push(c);
        }
        let roots: Vec<usize> = (0..urdf.links.len()).filter(|&l| parent_joint[l].is_none()).collect();
        let [root] = roots[..] else {
            return Err(format!(
                "the URDF must have exactly one root link, found {}",
                roots.len()
            ));
        };
        let mut order = Vec::with_capacity(urdf.links.len());
        let mut stack = vec![root];
        while let Some(l) = stack.pop() {
            order.push(l);
            stack.extend(children[l].iter().rev());
        }
        if order.len() != urdf.links.len() {
            return Err("the URDF's joints form a cycle".into());
        }
        Ok(LinkTree { order, parent_joint })
    }
}

/// Adds a link's mass and collisions to `body`, the link's frame being `offset` in the body's frame.
fn fold_link_into(body: &mut Body, link: &UrdfLink, offset: &Pose) {
    for c in &link.collisions {
        body.collisions.push(Collision {
            origin: offset.compose(&c.origin),
            shape: c.shape.clone(),
        });
    }
    let Some(add) = &link.inertial else { return };
    if add.mass <= 0.0 {
        return;
    }
    let r = DMat3::from_quat(offset.rotation);
    let add_com = offset.transform_point(add.center_of_mass);
    let add_inertia = r * add.inertia * r.transpose();
    let own = &body.inertial;
    let mass = own.mass + add.mass;
    let com = (own.center_of_mass * own.mass + add_com * add.mass) / mass;
    let shift = |m: f64, d: DVec3| (DMat3::IDENTITY * d.length_squared() - outer(d, d)) * m;
    let inertia =
        own.inertia + shift(own.mass, own.center_of_mass - com) + add_inertia + shift(add.mass, add_com - com);
    body.inertial = Inertial {
        mass,
        center_of_mass: com,
        inertia,
    };
}

fn outer(a: DVec3, b: DVec3) -> DMat3 {
    DMat3::from_cols(a * b.x, a * b.y, a * b.z)
}

#[cfg(test)]
mod tests;
