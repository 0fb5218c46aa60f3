//! A pose: every node's local and world transform, and its morph weights, at one time.
//!
//! Node transforms start from their rest values; each channel of the clip overwrites the
//! property it drives with its sampled value. World transforms are then composed from the
//! roots down, `world(n) = world(parent(n)) * local(n)`, visiting the nodes in an order
//! fixed when the scene was loaded ([`Nodes::order`]: every parent before its children), so
//! the pass is one matrix product per node with no recursion.

use glam::{Mat4, Quat, Vec3};

use super::clip::{Clip, Property};
use super::sample::sample;

/// A node's transform as the file gives it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Transform {
    /// Translation, rotation and scale, composed as `T * R * S` (animatable).
    Trs {
        /// Translation.
        translation: Vec3,
        /// Unit rotation.
        rotation: Quat,
        /// Scale.
        scale: Vec3,
    },
    /// A matrix (glTF nodes with `matrix` cannot be animated).
    Matrix(Mat4),
}

impl Transform {
    /// The transform as a matrix.
    pub fn matrix(&self) -> Mat4 {
        match *self {
            Transform::Trs {
                translation,
                rotation,
                scale,
            } => Mat4::from_scale_rotation_translation(scale, rotation, translation),
            Transform::Matrix(m) => m,
        }
    }
}

/// One node of the scene hierarchy.
#[derive(Clone, Debug, PartialEq)]
pub struct Node {
    /// The file's name, or `node N`.
    pub name: String,
    /// The parent node, if any.
    pub parent: Option<usize>,
    /// The rest transform.
    pub rest: Transform,
    /// The node's morph weights (the node's own, else its mesh's defaults; empty without
    /// targets).
    pub weights: Vec<f32>,
}

/// The node hierarchy.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Nodes {
    /// The nodes, by file index.
    pub nodes: Vec<Node>,
    /// Every node once, each parent before its children.
    pub order: Vec<usize>,
}

impl Nodes {
    /// Nodes with parents given by `parent`; a parent index out of range, or one that would
    /// close a cycle, is cut (the node becomes a root), so [`Nodes::order`] always exists.
    pub fn new(mut nodes: Vec<Node>) -> Self {
        let n = nodes.len();
        for node in &mut nodes {
            if node.parent.is_some_and(|p| p >= n) {
                node.parent = None;
            }
        }
        let mut children = vec![Vec::new(); n];
        for (i, node) in nodes.iter().enumerate() {
            if let Some(p) = node.parent {
                children[p].push(i);
            }
        }
        let mut order = Vec::with_capacity(n);
        let mut seen = vec![false; n];
        let mut stack = Vec::new();
        // Roots first; whatever is left hangs from a cycle: it is cut at the first node met.
        // Every other node is reached from its one parent, so parents precede children.
        let starts: Vec<usize> = (0..n)
            .filter(|&i| nodes[i].parent.is_none())
            .chain(0..n)
            .collect();
        for s in starts {
            if seen[s] {
                continue;
            }
            if nodes[s].parent.is_some() {
                nodes[s].parent = None;
            }
            seen[s] = true;
            stack.push(s);
            while let Some(v) = stack.pop() {
                order.push(v);
                for &c in &children[v] {
                    if !seen[c] {
                        seen[c] = true;
                        stack.push(c);
                    }
                }
            }
        }
        Self { nodes, order }
    }

    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }
}

/// Every node's transforms and weights at one time.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Pose {
    /// Local transforms, by node.
    pub local: Vec<Transform>,
    /// World transforms, by node.
    pub world: Vec<Mat4>,
    /// Morph weights, by node.
    pub weights: Vec<Vec<f32>>,
}

impl Pose {
    /// The rest pose of `nodes`.
    pub fn rest(nodes: &Nodes) -> Self {
        let mut p = Pose {
            local: nodes.nodes.iter().map(|n| n.rest).collect(),
            world: vec![Mat4::IDENTITY; nodes.len()],
            weights: nodes.nodes.iter().map(|n| n.weights.clone()).collect(),
        };
        p.compose(nodes);
        p
    }

    /// The pose of `nodes` at time `t` (seconds) of `clip` (`None`: the rest pose).
    pub fn at(nodes: &Nodes, clip: Option<&Clip>, t: f32) -> Self {
        let mut p = Pose {
            local: nodes.nodes.iter().map(|n| n.rest).collect(),
            world: vec![Mat4::IDENTITY; nodes.len()],
            weights: nodes.nodes.iter().map(|n| n.weights.clone()).collect(),
        };
        if let Some(clip) = clip {
            let mut buf = Vec::new();
            for c in clip.channels() {
                let Some(s) = clip.samplers().get(c.sampler) else {
                    continue;
                };
                if c.node >= nodes.len() {
                    continue;
                }
                buf.clear();
                buf.resize(s.width(), 0.0);
                sample(s, t, c.property == Property::Rotation, &mut buf);
                let local = &mut p.local[c.node];
                let trs = match *local {
                    Transform::Trs {
                        translation,
                        rotation,
                        scale,
                    } => Some((translation, rotation, scale)),
                    Transform::Matrix(_) => None,
                };
                match (c.property, trs) {
                    (Property::Weights, _) => {
                        let w = &mut p.weights[c.node];
                        w.resize(buf.len(), 0.0);
                        w.copy_from_slice(&buf);
                    }
                    (_, None) => {}
                    (prop, Some((mut t3, mut r, mut s3))) => {
                        match prop {
                            Property::Translation => t3 = Vec3::from_slice(&buf),
                            Property::Scale => s3 = Vec3::from_slice(&buf),
                            _ => r = Quat::from_slice(&buf).normalize(),
                        }
                        if !r.is_finite() {
                            r = Quat::IDENTITY;
                        }
                        *local = Transform::Trs {
                            translation: t3,
                            rotation: r,
                            scale: s3,
                        };
                    }
                }
            }
        }
        p.compose(nodes);
        p
    }

    /// Recomputes the world transforms from the local ones.
    fn compose(&mut self, nodes: &Nodes) {
        for &v in &nodes.order {
            let local = self.local[v].matrix();
            self.world[v] = match nodes.nodes[v].parent {
                Some(p) => self.world[p] * local,
                None => local,
            };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::anim::clip::{Channel, Interpolation, Sampler};

    fn node(parent: Option<usize>, translation: Vec3) -> Node {
        Node {
            name: String::new(),
            parent,
            rest: Transform::Trs {
                translation,
                rotation: Quat::IDENTITY,
                scale: Vec3::ONE,
            },
            weights: Vec::new(),
        }
    }

    #[test]
    fn worlds_compose_down_the_hierarchy_and_cycles_are_cut() {
        // 2 is the parent of 0, which is the parent of 1; 3 and 4 form a cycle.
        let nodes = Nodes::new(vec![
            node(Some(2), Vec3::X),
            node(Some(0), Vec3::Y),
            node(None, Vec3::Z),
            node(Some(4), Vec3::X),
            node(Some(3), Vec3::X),
            node(Some(99), Vec3::X),
        ]);
        assert_eq!(nodes.order.len(), 6);
        let p = Pose::rest(&nodes);
        assert_eq!(p.world[1].transform_point3(Vec3::ZERO), Vec3::ONE);
        // One of the cycle's nodes became a root.
        let roots = [3, 4]
            .iter()
            .filter(|&&i| nodes.nodes[i].parent.is_none())
            .count();
        assert_eq!(roots, 1);
        assert_eq!(nodes.nodes[5].parent, None);
    }

    #[test]
    fn a_channel_moves_its_node_and_its_children() {
        let nodes = Nodes::new(vec![node(None, Vec3::ZERO), node(Some(0), Vec3::X)]);
        let s = Sampler::new(
            vec![0.0, 2.0],
            vec![0.0, 0.0, 0.0, 0.0, 4.0, 0.0],
            Interpolation::Linear,
            3,
        )
        .unwrap();
        let clip = Clip::new(
            "up".into(),
            vec![Channel {
                node: 0,
                property: Property::Translation,
                sampler: 0,
            }],
            vec![s],
            |_| 3,
        )
        .unwrap();
        let p = Pose::at(&nodes, Some(&clip), 1.0);
        assert_eq!(
            p.world[1].transform_point3(Vec3::ZERO),
            Vec3::new(1.0, 2.0, 0.0)
        );
    }
}
