//! The animation half of a glTF file: its node hierarchy, animations, skins and morph
//! targets, decoded into a [`Rig`] for the mesh the loader built.
//!
//! Everything is checked before it is used, with errors that name the animation, sampler,
//! skin or primitive and the accessor that holds the bad data:
//! - samplers: key times a finite, strictly increasing `SCALAR` float accessor; values as many
//!   as the keys, the interpolation and the property need, all finite (see [`Sampler::new`]);
//!   a channel's sampler index in range (gltf-json checks it first) and its width matching
//!   its property;
//! - skins: an inverse-bind accessor of `MAT4` floats with at least one matrix per joint, all
//!   finite;
//! - `JOINTS_0` and `WEIGHTS_0`: `VEC4`, one per vertex, weights finite and not negative,
//!   every weighted joint inside the skin (see [`SkinWeights::new`]);
//! - morph targets: `VEC3` deltas, one per vertex, finite.
//!
//! Accessors go through the loader's bounded reader (`read_floats`), so counts are checked
//! against the bytes that hold them before anything is allocated; each is decoded once and
//! shared by every placement.

use std::borrow::Cow;
use std::collections::HashMap;
use std::path::Path;
use std::sync::Arc;

use ::gltf::accessor::{DataType, Dimensions};
use ::gltf::animation::Property as GProperty;
use ::gltf::mesh::Semantic;
use glam::{Mat4, Quat, Vec3};

use super::gltf::{PartRecord, read_floats};
use super::{LoadError, Location, display_name};
use crate::anim::{
    Channel, Clip, Interpolation, MorphTarget, Node, Nodes, Part, Property, Rig, Sampler, Skin,
    SkinWeights, Transform,
};

/// Decoded float accessors, by index, shared between uses.
struct Floats<'a, 'b> {
    buffers: &'a [Cow<'b, [u8]>],
    cache: HashMap<usize, Arc<Vec<f32>>>,
}

impl Floats<'_, '_> {
    fn get(&mut self, acc: &::gltf::Accessor) -> Result<Arc<Vec<f32>>, String> {
        if let Some(v) = self.cache.get(&acc.index()) {
            return Ok(Arc::clone(v));
        }
        let v = Arc::new(read_floats(acc, self.buffers)?);
        self.cache.insert(acc.index(), Arc::clone(&v));
        Ok(v)
    }
}

/// `acc` as VEC3s, checked: `count` of them (when given), all finite.
fn vec3s(
    floats: &mut Floats,
    acc: &::gltf::Accessor,
    count: Option<usize>,
) -> Result<Vec<Vec3>, String> {
    let i = acc.index();
    if acc.dimensions() != Dimensions::Vec3 {
        return Err(format!("accessor {i} is {:?}, not VEC3", acc.dimensions()));
    }
    if let Some(n) = count
        && acc.count() != n
    {
        return Err(format!(
            "accessor {i} has {} elements for {n} vertices",
            acc.count()
        ));
    }
    let v = floats.get(acc)?;
    if let Some(k) = v.iter().position(|x| !x.is_finite()) {
        return Err(format!("accessor {i}: value {k} is not a finite number"));
    }
    Ok(v.chunks_exact(3).map(Vec3::from_slice).collect())
}

/// Decodes the rig of a glTF document whose mesh the loader built with `parts`
/// (`vertices` in all).
pub(super) fn decode(
    doc: &::gltf::Document,
    buffers: &[Cow<'_, [u8]>],
    parts: &[PartRecord],
    vertices: usize,
    path: &Path,
    warnings: &mut Vec<String>,
) -> Result<Rig, LoadError> {
    let err = |msg: String| {
        LoadError::new(
            path,
            Location::None,
            format!("{msg}; the file's animation data is corrupt - re-export it"),
        )
    };
    let mut floats = Floats {
        buffers,
        cache: HashMap::new(),
    };
    // Morph targets per mesh: the most over its primitives.
    let mesh_targets: Vec<usize> = doc
        .meshes()
        .map(|m| {
            m.primitives()
                .map(|p| p.morph_targets().len())
                .max()
                .unwrap_or(0)
        })
        .collect();

    // Nodes: one parent each (the first that lists it), rest transforms, default weights.
    let n = doc.nodes().len();
    let mut parent = vec![None; n];
    for node in doc.nodes() {
        for c in node.children() {
            if parent[c.index()].is_none() && c.index() != node.index() {
                parent[c.index()] = Some(node.index());
            }
        }
    }
    let mut bad_transforms = 0;
    let nodes: Vec<Node> = doc
        .nodes()
        .map(|node| {
            let rest = match node.transform() {
                ::gltf::scene::Transform::Matrix { matrix } => {
                    let m = Mat4::from_cols_array_2d(&matrix);
                    if m.is_finite() {
                        Transform::Matrix(m)
                    } else {
                        bad_transforms += 1;
                        Transform::Matrix(Mat4::IDENTITY)
                    }
                }
                ::gltf::scene::Transform::Decomposed {
                    translation,
                    rotation,
                    scale,
                } => {
                    let (t, r, s) = (
                        Vec3::from(translation),
                        Quat::from_array(rotation).normalize(),
                        Vec3::from(scale),
                    );
                    if t.is_finite() && r.is_finite() && s.is_finite() {
                        Transform::Trs {
                            translation: t,
                            rotation: r,
                            scale: s,
                        }
                    } else {
                        bad_transforms += 1;
                        Transform::Trs {
                            translation: Vec3::ZERO,
                            rotation: Quat::IDENTITY,
                            scale: Vec3::ONE,
                        }
                    }
                }
            };
            let targets = node
                .mesh()
                .and_then(|m| mesh_targets.get(m.index()).copied())
                .unwrap_or(0);
            let given = node
                .weights()
                .or_else(|| node.mesh().and_then(|m| m.weights()))
                .unwrap_or(&[]);
            let mut weights: Vec<f32> = given
                .iter()
                .map(|w| if w.is_finite() { *w } else { 0.0 })
                .collect();
            weights.resize(targets, 0.0);
            Node {
                name: node
                    .name()
                    .map(str::to_owned)
                    .unwrap_or_else(|| format!("node {}", node.index())),
                parent: parent[node.index()],
                rest,
                weights,
            }
        })
        .collect();
    if bad_transforms > 0 {
        warnings.push(format!(
            "{bad_transforms} node(s) have a transform with NaN or infinite values; they use the \
             identity"
        ));
    }
    let nodes = Nodes::new(nodes);

    // Animations.
    let mut clips = Vec::new();
    for anim in doc.animations() {
        let ai = anim.index();
        let name = anim
            .name()
            .map(str::to_owned)
            .unwrap_or_else(|| format!("animation {ai}"));
        let what = format!("animation {ai} ('{}')", display_name(&name));
        // A sampler's width is the property of the first channel that uses it.
        let mut widths: Vec<Option<usize>> = vec![None; anim.samplers().count()];
        let mut channels = Vec::new();
        for (ci, ch) in anim.channels().enumerate() {
            let target = ch.target();
            let node = target.node().index();
            let property = match target.property() {
                GProperty::Translation => Property::Translation,
                GProperty::Rotation => Property::Rotation,
                GProperty::Scale => Property::Scale,
                GProperty::MorphTargetWeights => Property::Weights,
            };
            let width = match property {
                Property::Rotation => 4,
                Property::Weights => nodes.nodes.get(node).map_or(0, |n| n.weights.len()),
                _ => 3,
            };
            if property == Property::Weights && width == 0 {
                return Err(err(format!(
                    "{what} channel {ci} animates the morph weights of node {node}, which has \
                     no mesh with morph targets"
                )));
            }
            let si = ch.sampler().index();
            if let Some(slot) = widths.get_mut(si)
                && slot.is_none()
            {
                *slot = Some(width);
            }
            channels.push(Channel {
                node,
                property,
                sampler: si,
            });
        }
        let mut samplers = Vec::new();
        for (si, s) in anim.samplers().enumerate() {
            let input = s.input();
            let output = s.output();
            let sw = format!("{what} sampler {si}");
            if input.dimensions() != Dimensions::Scalar || input.data_type() != DataType::F32 {
                return Err(err(format!(
                    "{sw}: input accessor {} is {:?} {:?}, not SCALAR float times",
                    input.index(),
                    input.dimensions(),
                    input.data_type()
                )));
            }
            let times = floats
                .get(&input)
                .map_err(|e| err(format!("{sw}: input accessor {}: {e}", input.index())))?;
            let values = floats
                .get(&output)
                .map_err(|e| err(format!("{sw}: output accessor {}: {e}", output.index())))?;
            let interpolation = match s.interpolation() {
                ::gltf::animation::Interpolation::Step => Interpolation::Step,
                ::gltf::animation::Interpolation::Linear => Interpolation::Linear,
                ::gltf::animation::Interpolation::CubicSpline => Interpolation::CubicSpline,
            };
            // An unused sampler is checked with its own element width.
            let width = widths
                .get(si)
                .copied()
                .flatten()
                .unwrap_or_else(|| output.dimensions().multiplicity());
            let sampler = Sampler::new(times.to_vec(), values.to_vec(), interpolation, width)
                .map_err(|e| {
                    let acc = match e {
                        crate::anim::SamplerError::Empty
                        | crate::anim::SamplerError::NonFiniteTime(_)
                        | crate::anim::SamplerError::NotIncreasing(_) => {
                            format!("input accessor {}", input.index())
                        }
                        _ => format!("output accessor {}", output.index()),
                    };
                    err(format!("{sw}: {acc}: {e}"))
                })?;
            samplers.push(sampler);
        }
        let clip = Clip::new(name, channels, samplers, |c| match c.property {
            Property::Rotation => 4,
            Property::Weights => nodes.nodes.get(c.node).map_or(0, |n| n.weights.len()),
            _ => 3,
        })
        .map_err(|e| err(format!("{what}: {e}")))?;
        clips.push(clip);
    }

    // Skins.
    let mut skins = Vec::new();
    for skin in doc.skins() {
        let si = skin.index();
        let joints: Vec<usize> = skin.joints().map(|j| j.index()).collect();
        let inverse_bind = match skin.inverse_bind_matrices() {
            None => vec![Mat4::IDENTITY; joints.len()],
            Some(acc) => {
                let ai = acc.index();
                let e =
                    |m: String| err(format!("skin {si}: inverseBindMatrices accessor {ai}: {m}"));
                if acc.dimensions() != Dimensions::Mat4 || acc.data_type() != DataType::F32 {
                    return Err(e(format!(
                        "it is {:?} {:?}, not MAT4 float",
                        acc.dimensions(),
                        acc.data_type()
                    )));
                }
                if acc.count() < joints.len() {
                    return Err(e(format!(
                        "it has {} matrices for the skin's {} joints",
                        acc.count(),
                        joints.len()
                    )));
                }
                let v = floats.get(&acc).map_err(&e)?;
                if let Some(k) = v.iter().position(|x| !x.is_finite()) {
                    return Err(e(format!("value {k} is not a finite number")));
                }
                v.chunks_exact(16)
                    .take(joints.len())
                    .map(Mat4::from_cols_slice)
                    .collect()
            }
        };
        skins.push(Skin {
            name: skin
                .name()
                .map(str::to_owned)
                .unwrap_or_else(|| format!("skin {si}")),
            joints,
            inverse_bind,
        });
    }

    // Parts: bind-space data of every placed primitive, shared between placements.
    let mut skin_cache: HashMap<(usize, usize, usize), Arc<SkinWeights>> = HashMap::new();
    let mut target_cache: HashMap<(usize, usize), Arc<Vec<MorphTarget>>> = HashMap::new();
    let mut pos_cache: HashMap<usize, Arc<Vec<Vec3>>> = HashMap::new();
    let mut nrm_cache: HashMap<usize, Arc<Vec<Vec3>>> = HashMap::new();
    let mut unskinned = 0;
    let mut unweighted = 0;
    let mut out_parts = Vec::with_capacity(parts.len());
    for r in parts {
        let (Some(node), Some(mesh)) = (doc.nodes().nth(r.node), doc.meshes().nth(r.mesh)) else {
            continue;
        };
        let Some(prim) = mesh.primitives().nth(r.primitive) else {
            continue;
        };
        let what = format!("mesh {} primitive {}", r.mesh, r.primitive);
        let Some(pos) = prim.get(&Semantic::Positions) else {
            continue;
        };
        let positions = match pos_cache.get(&pos.index()) {
            Some(p) => Arc::clone(p),
            None => {
                let p = Arc::new(
                    vec3s(&mut floats, &pos, Some(r.count))
                        .map_err(|e| err(format!("{what}: POSITION: {e}")))?,
                );
                pos_cache.insert(pos.index(), Arc::clone(&p));
                p
            }
        };
        let normals = match prim.get(&Semantic::Normals) {
            Some(a) if a.dimensions() == Dimensions::Vec3 && a.count() == r.count => {
                match nrm_cache.get(&a.index()) {
                    Some(v) => Some(Arc::clone(v)),
                    None => {
                        // The loader already replaced bad normals in the mesh; here a bad one
                        // is zero (renormalised to nothing, so the vertex keeps its last one).
                        let raw = floats
                            .get(&a)
                            .map_err(|e| err(format!("{what}: NORMAL: {e}")))?;
                        let v: Arc<Vec<Vec3>> = Arc::new(
                            raw.chunks_exact(3)
                                .map(|c| {
                                    let v = Vec3::from_slice(c);
                                    if v.is_finite() { v } else { Vec3::ZERO }
                                })
                                .collect(),
                        );
                        nrm_cache.insert(a.index(), Arc::clone(&v));
                        Some(v)
                    }
                }
            }
            _ => None,
        };
        let targets = match target_cache.get(&(r.mesh, r.primitive)) {
            Some(t) => Arc::clone(t),
            None => {
                let mut ts = Vec::new();
                for (ti, t) in prim.morph_targets().enumerate() {
                    let tw = format!("{what} morph target {ti}");
                    let positions = t
                        .positions()
                        .map(|a| vec3s(&mut floats, &a, Some(r.count)))
                        .transpose()
                        .map_err(|e| err(format!("{tw}: POSITION: {e}")))?;
                    let normals = t
                        .normals()
                        .map(|a| vec3s(&mut floats, &a, Some(r.count)))
                        .transpose()
                        .map_err(|e| err(format!("{tw}: NORMAL: {e}")))?;
                    ts.push(MorphTarget { positions, normals });
                }
                let ts = Arc::new(ts);
                target_cache.insert((r.mesh, r.primitive), Arc::clone(&ts));
                ts
            }
        };
        let skin = match node.skin() {
            None => None,
            Some(skin) => {
                let si = skin.index();
                let joint_count = skins.get(si).map_or(0, |s| s.joints.len());
                match (
                    prim.get(&Semantic::Joints(0)),
                    prim.get(&Semantic::Weights(0)),
                ) {
                    (Some(ja), Some(wa)) => {
                        let key = (si, r.mesh, r.primitive);
                        if let Some(w) = skin_cache.get(&key) {
                            Some((si, Arc::clone(w)))
                        } else {
                            let w = skin_weights(&mut floats, &ja, &wa, r.count, joint_count)
                                .map_err(|e| err(format!("{what} (skin {si}): {e}")))?;
                            unweighted += w.unweighted;
                            let w = Arc::new(w);
                            skin_cache.insert(key, Arc::clone(&w));
                            Some((si, w))
                        }
                    }
                    _ => {
                        unskinned += 1;
                        None
                    }
                }
            }
        };
        out_parts.push(Part {
            node: r.node,
            mesh: r.mesh,
            first_vertex: r.first_vertex,
            positions,
            normals,
            skin,
            targets,
        });
    }
    if unskinned > 0 {
        warnings.push(format!(
            "{unskinned} primitive(s) of skinned nodes have no JOINTS_0/WEIGHTS_0; they follow \
             their node instead"
        ));
    }
    if unweighted > 0 {
        warnings.push(format!(
            "{unweighted} skinned vertices have all-zero weights; they follow their first joint"
        ));
    }
    Ok(Rig {
        nodes,
        clips,
        skins,
        parts: out_parts,
        vertex_count: vertices,
        mesh_targets,
    })
}

/// The joints and weights of a primitive of `count` vertices, checked against a skin of
/// `joint_count` joints.
fn skin_weights(
    floats: &mut Floats,
    ja: &::gltf::Accessor,
    wa: &::gltf::Accessor,
    count: usize,
    joint_count: usize,
) -> Result<SkinWeights, String> {
    let (ji, wi) = (ja.index(), wa.index());
    if ja.dimensions() != Dimensions::Vec4
        || !matches!(ja.data_type(), DataType::U8 | DataType::U16)
    {
        return Err(format!(
            "JOINTS_0 accessor {ji} is {:?} {:?}, not VEC4 of unsigned bytes or shorts",
            ja.dimensions(),
            ja.data_type()
        ));
    }
    if wa.dimensions() != Dimensions::Vec4 {
        return Err(format!(
            "WEIGHTS_0 accessor {wi} is {:?}, not VEC4",
            wa.dimensions()
        ));
    }
    for (name, a) in [("JOINTS_0", ja), ("WEIGHTS_0", wa)] {
        if a.count() != count {
            return Err(format!(
                "{name} accessor {} has {} elements for {count} vertices",
                a.index(),
                a.count()
            ));
        }
    }
    let j = floats
        .get(ja)
        .map_err(|e| format!("JOINTS_0 accessor {ji}: {e}"))?;
    let w = floats
        .get(wa)
        .map_err(|e| format!("WEIGHTS_0 accessor {wi}: {e}"))?;
    let joints: Vec<[u32; 4]> = j.chunks_exact(4).map(joint_indices).collect();
    let weights: Vec<[f32; 4]> = w
        .chunks_exact(4)
        .map(|c| [c[0], c[1], c[2], c[3]])
        .collect();
    SkinWeights::new(joints, weights, joint_count).map_err(|e| match e {
        crate::anim::WeightError::JointOutOfRange { .. } => {
            format!("JOINTS_0 accessor {ji}: {e}")
        }
        _ => format!("WEIGHTS_0 accessor {wi}: {e}"),
    })
}

/// Four float joint indices as integers (a non-integral or negative value becomes `u32::MAX`,
/// which no skin has).
fn joint_indices(c: &[f32]) -> [u32; 4] {
    let one = |x: f32| {
        if (0.0..=f32::from(u16::MAX)).contains(&x) && x.fract() == 0.0 {
            x as u32
        } else {
            u32::MAX
        }
    };
    [one(c[0]), one(c[1]), one(c[2]), one(c[3])]
}
