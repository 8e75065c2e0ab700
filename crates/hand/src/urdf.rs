//! A URDF reader: links with visual and collision geometry, and revolute, continuous, prismatic and
//! fixed joints with origins, axes and limits. Elements the kinematics does not use (inertia,
//! materials, dynamics, transmissions) are ignored.

use std::path::{Path, PathBuf};

use geom::vec3::{norm, scale, Vec3};
use roxmltree::Node;

use crate::error::{HandError, Result};
use crate::pose::Pose;

/// A parsed robot description, links and joints in file order.
#[derive(Debug, Clone, PartialEq)]
pub struct Urdf {
    /// `<robot name>`.
    pub name: String,
    pub links: Vec<UrdfLink>,
    pub joints: Vec<UrdfJoint>,
    /// The directory of the file, for resolving relative mesh paths (None for in-memory text).
    pub base_dir: Option<PathBuf>,
    /// The file path or a description, used in error messages.
    pub source: String,
}

/// A `<link>`.
#[derive(Debug, Clone, PartialEq)]
pub struct UrdfLink {
    pub name: String,
    /// `<visual>` elements that have a `<geometry>` (empty visuals are skipped).
    pub visuals: Vec<GeometryElement>,
    pub collisions: Vec<GeometryElement>,
}

/// A `<visual>` or `<collision>`: geometry placed at `origin` in the link frame.
#[derive(Debug, Clone, PartialEq)]
pub struct GeometryElement {
    pub origin: Pose,
    pub geometry: Geometry,
}

/// URDF geometry (sizes in metres; the primitives are centred, cylinders and capsules along z).
#[derive(Debug, Clone, PartialEq)]
pub enum Geometry {
    Box {
        size: Vec3,
    },
    Cylinder {
        radius: f64,
        length: f64,
    },
    Sphere {
        radius: f64,
    },
    Capsule {
        radius: f64,
        length: f64,
    },
    /// `filename` as written (`package://pkg/path`, `file://`, relative or absolute), per-axis `scale`.
    Mesh {
        filename: String,
        scale: Vec3,
    },
}

/// Joint types the kinematics supports.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    /// Rotation about `axis` by `q`, limited.
    Revolute,
    /// Unlimited rotation about `axis`.
    Continuous,
    /// Translation along `axis` by `q`, limited.
    Prismatic,
    /// No motion.
    Fixed,
}

impl JointKind {
    /// True for joints with a coordinate `q`.
    pub fn is_actuated(self) -> bool {
        self != JointKind::Fixed
    }
}

/// A `<joint>`: `T_child = T_parent · origin · motion(axis, q)`.
#[derive(Debug, Clone, PartialEq)]
pub struct UrdfJoint {
    pub name: String,
    pub kind: JointKind,
    pub parent: String,
    pub child: String,
    pub origin: Pose,
    /// Unit axis in the joint frame (default x, as URDF specifies).
    pub axis: Vec3,
    /// `(lower, upper)`; `None` for continuous and fixed joints.
    pub limits: Option<(f64, f64)>,
}

impl Urdf {
    /// Reads and parses a URDF file.
    pub fn from_file(path: impl AsRef<Path>) -> Result<Urdf> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path)
            .map_err(|e| HandError::io(path, "cannot read URDF", e))?;
        let mut urdf = Urdf::parse(&text, &path.display().to_string())?;
        urdf.base_dir = path.parent().map(Path::to_path_buf);
        Ok(urdf)
    }

    /// Parses URDF text; `source` names it in errors. Text after the first `</robot>` is ignored, as
    /// tinyxml-based readers do (the Isaac Gym ShadowHand file ends with a stray second `</robot>`).
    pub fn parse(text: &str, source: &str) -> Result<Urdf> {
        let doc = roxmltree::Document::parse(text).or_else(|e| {
            let xml_error = || HandError::Xml {
                source_name: source.to_string(),
                message: e.to_string(),
            };
            let end = text.find("</robot>").map(|i| i + "</robot>".len());
            match end.filter(|&i| i < text.trim_end().len()) {
                Some(i) => roxmltree::Document::parse(&text[..i]).map_err(|_| xml_error()),
                None => Err(xml_error()),
            }
        })?;
        let robot = doc.root_element();
        if robot.tag_name().name() != "robot" {
            return Err(HandError::urdf(
                source,
                format!(
                    "root element is <{}>, expected <robot>",
                    robot.tag_name().name()
                ),
            ));
        }
        let cx = Context { source };
        let mut links = Vec::new();
        let mut joints = Vec::new();
        for node in robot.children().filter(Node::is_element) {
            match node.tag_name().name() {
                "link" => links.push(cx.link(node)?),
                "joint" => joints.push(cx.joint(node)?),
                _ => {}
            }
        }
        if links.is_empty() {
            return Err(HandError::urdf(source, "no <link> elements"));
        }
        Ok(Urdf {
            name: robot.attribute("name").unwrap_or("").to_string(),
            links,
            joints,
            base_dir: None,
            source: source.to_string(),
        })
    }

    /// Resolves a mesh `filename`: `package://pkg/rest` is looked up as a directory `pkg` (or one whose
    /// `package.xml` names `pkg`) among the ancestors of the URDF's directory and their children;
    /// `file://` and absolute paths are used as they are; anything else is relative to the URDF's directory.
    pub fn resolve_mesh_path(&self, filename: &str) -> Result<PathBuf> {
        let base = self.base_dir.clone().unwrap_or_else(|| PathBuf::from("."));
        if let Some(rest) = filename.strip_prefix("package://") {
            let (package, relative) = rest.split_once('/').unwrap_or((rest, ""));
            for ancestor in base.ancestors() {
                let candidates = [ancestor.to_path_buf(), ancestor.join(package)];
                for dir in candidates {
                    if is_package_dir(&dir, package) {
                        return Ok(dir.join(relative));
                    }
                }
            }
            return Err(HandError::urdf(
                &self.source,
                format!(
                    "mesh {filename:?}: package {package:?} not found above {}",
                    base.display()
                ),
            ));
        }
        let plain = filename.strip_prefix("file://").unwrap_or(filename);
        let p = Path::new(plain);
        Ok(if p.is_absolute() {
            p.to_path_buf()
        } else {
            base.join(p)
        })
    }
}

fn is_package_dir(dir: &Path, package: &str) -> bool {
    if !dir.is_dir() {
        return false;
    }
    let manifest = dir.join("package.xml");
    match std::fs::read_to_string(&manifest) {
        Ok(text) => text.contains(&format!("<name>{package}</name>")),
        Err(_) => dir.file_name().is_some_and(|n| n == package),
    }
}

struct Context<'a> {
    source: &'a str,
}

impl Context<'_> {
    fn err(&self, node: Node, message: String) -> HandError {
        let pos = node.document().text_pos_at(node.range().start);
        HandError::urdf(self.source, format!("line {}: {message}", pos.row))
    }

    fn attr<'n>(&self, node: Node<'n, '_>, name: &str) -> Result<&'n str> {
        node.attribute(name).ok_or_else(|| {
            self.err(
                node,
                format!("<{}> lacks the attribute {name:?}", node.tag_name().name()),
            )
        })
    }

    fn number(&self, node: Node, name: &str, text: &str) -> Result<f64> {
        text.trim()
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| {
                self.err(
                    node,
                    format!("attribute {name:?} = {text:?} is not a finite number"),
                )
            })
    }

    fn vec3(&self, node: Node, name: &str, default: Vec3) -> Result<Vec3> {
        let Some(text) = node.attribute(name) else {
            return Ok(default);
        };
        let parts: Vec<&str> = text.split_whitespace().collect();
        if parts.len() != 3 {
            return Err(self.err(
                node,
                format!("attribute {name:?} = {text:?} needs three numbers"),
            ));
        }
        let mut v = [0.0; 3];
        for (k, p) in parts.iter().enumerate() {
            v[k] = self.number(node, name, p)?;
        }
        Ok(v)
    }

    fn child<'n, 'i>(&self, node: Node<'n, 'i>, tag: &str) -> Option<Node<'n, 'i>> {
        node.children().find(|c| c.has_tag_name(tag))
    }

    fn origin(&self, node: Node) -> Result<Pose> {
        match self.child(node, "origin") {
            None => Ok(Pose::IDENTITY),
            Some(o) => Ok(Pose::from_xyz_rpy(
                self.vec3(o, "xyz", [0.0; 3])?,
                self.vec3(o, "rpy", [0.0; 3])?,
            )),
        }
    }

    fn positive(&self, node: Node, name: &str) -> Result<f64> {
        let v = self.number(node, name, self.attr(node, name)?)?;
        if v <= 0.0 {
            return Err(self.err(node, format!("{name} = {v} must be positive")));
        }
        Ok(v)
    }

    fn geometry(&self, element: Node) -> Result<Option<GeometryElement>> {
        let Some(g) = self.child(element, "geometry") else {
            return Ok(None);
        };
        let Some(shape) = g.children().find(Node::is_element) else {
            return Err(self.err(g, "<geometry> has no shape".into()));
        };
        let geometry = match shape.tag_name().name() {
            "box" => {
                let size = self.vec3(shape, "size", [f64::NAN; 3])?;
                if size.iter().any(|s| !(s.is_finite() && *s > 0.0)) {
                    return Err(self.err(shape, "<box> needs a positive size=\"x y z\"".into()));
                }
                Geometry::Box { size }
            }
            "cylinder" => Geometry::Cylinder {
                radius: self.positive(shape, "radius")?,
                length: self.positive(shape, "length")?,
            },
            "capsule" => Geometry::Capsule {
                radius: self.positive(shape, "radius")?,
                length: self.positive(shape, "length")?,
            },
            "sphere" => Geometry::Sphere {
                radius: self.positive(shape, "radius")?,
            },
            "mesh" => Geometry::Mesh {
                filename: self.attr(shape, "filename")?.to_string(),
                scale: self.vec3(shape, "scale", [1.0; 3])?,
            },
            other => return Err(self.err(shape, format!("unsupported geometry <{other}>"))),
        };
        Ok(Some(GeometryElement {
            origin: self.origin(element)?,
            geometry,
        }))
    }

    fn link(&self, node: Node) -> Result<UrdfLink> {
        let mut visuals = Vec::new();
        let mut collisions = Vec::new();
        for c in node.children().filter(Node::is_element) {
            match c.tag_name().name() {
                "visual" => visuals.extend(self.geometry(c)?),
                "collision" => collisions.extend(self.geometry(c)?),
                _ => {}
            }
        }
        Ok(UrdfLink {
            name: self.attr(node, "name")?.to_string(),
            visuals,
            collisions,
        })
    }

    fn joint(&self, node: Node) -> Result<UrdfJoint> {
        let name = self.attr(node, "name")?.to_string();
        let kind = match self.attr(node, "type")? {
            "revolute" => JointKind::Revolute,
            "continuous" => JointKind::Continuous,
            "prismatic" => JointKind::Prismatic,
            "fixed" => JointKind::Fixed,
            other => {
                return Err(self.err(
                    node,
                    format!("joint {name:?} has unsupported type {other:?} (revolute, continuous, prismatic, fixed)"),
                ))
            }
        };
        let link_ref = |tag: &str| -> Result<String> {
            let c = self
                .child(node, tag)
                .ok_or_else(|| self.err(node, format!("joint {name:?} has no <{tag}>")))?;
            Ok(self.attr(c, "link")?.to_string())
        };
        let (parent, child) = (link_ref("parent")?, link_ref("child")?);
        let axis = match self.child(node, "axis") {
            Some(a) => self.vec3(a, "xyz", [1.0, 0.0, 0.0])?,
            None => [1.0, 0.0, 0.0],
        };
        let len = norm(axis);
        if kind.is_actuated() && len < 1e-12 {
            return Err(self.err(node, format!("joint {name:?} has a zero axis")));
        }
        let limits = match kind {
            JointKind::Revolute | JointKind::Prismatic => {
                let l = self.child(node, "limit").ok_or_else(|| {
                    self.err(node, format!("{kind:?} joint {name:?} has no <limit>"))
                })?;
                let lower = self.number(l, "lower", l.attribute("lower").unwrap_or("0"))?;
                let upper = self.number(l, "upper", l.attribute("upper").unwrap_or("0"))?;
                if lower > upper {
                    return Err(self.err(
                        l,
                        format!("joint {name:?}: lower limit {lower} > upper {upper}"),
                    ));
                }
                Some((lower, upper))
            }
            _ => None,
        };
        Ok(UrdfJoint {
            name,
            kind,
            parent,
            child,
            origin: self.origin(node)?,
            axis: if len > 0.0 {
                scale(axis, 1.0 / len)
            } else {
                axis
            },
            limits,
        })
    }
}
