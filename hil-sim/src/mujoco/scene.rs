//! What the MuJoCo slave reads from its model once: the driven joints, the
//! force sensor, the tool's geoms, the removals, the start pose, and the
//! scene's surfaces as the truth the metrics compare with.

use mujoco_rs::prelude::*;

use super::{err, MujocoError};
use crate::plant::{Surface, SurfaceKind, Vec3};

/// `(sensor data address, site)` of the force sensor `name`.
pub(super) fn force_sensor(model: &MjModel, name: &str) -> Result<(usize, usize), MujocoError> {
    let id = model
        .name_to_id(MjtObjBase::mjOBJ_SENSOR, name)
        .ok_or_else(|| err("force_sensor", format!("the model has no sensor `{name}`")))?;
    if model.sensor_type()[id] != MjtSensor::mjSENS_FORCE {
        return Err(err(
            "force_sensor",
            format!("`{name}` is not a force sensor (<force site=\"...\"/>)"),
        ));
    }
    Ok((
        model.sensor_adr()[id] as usize,
        model.sensor_objid()[id] as usize,
    ))
}

/// `(dof, qpos address)` of each driven joint: the named ones, or every
/// hinge from the world down to the tool site's body.
pub(super) fn driven_joints(
    model: &MjModel,
    site: usize,
    names: Option<&[String]>,
) -> Result<Vec<(usize, usize)>, MujocoError> {
    let ids: Vec<usize> = match names {
        Some(names) => names
            .iter()
            .map(|n| {
                model
                    .name_to_id(MjtObjBase::mjOBJ_JOINT, n)
                    .ok_or_else(|| err("joints", format!("the model has no joint `{n}`")))
            })
            .collect::<Result<_, _>>()?,
        None => chain_hinges(model, model.site_bodyid()[site] as usize),
    };
    if ids.is_empty() {
        return Err(err(
            "joints",
            "no hinge joint between the world and the tool site: name the joints",
        ));
    }
    let mut out = Vec::with_capacity(ids.len());
    for j in ids {
        let kind = model.jnt_type()[j];
        if !matches!(kind, MjtJoint::mjJNT_HINGE | MjtJoint::mjJNT_SLIDE) {
            return Err(err(
                "joints",
                format!("joint {j} is not a hinge or slide joint (J^T F drives one-dof joints)"),
            ));
        }
        out.push((
            model.jnt_dofadr()[j] as usize,
            model.jnt_qposadr()[j] as usize,
        ));
    }
    Ok(out)
}

/// The hinge joints on the chain from the world to `body`, base first.
fn chain_hinges(model: &MjModel, mut body: usize) -> Vec<usize> {
    let mut joints = Vec::new();
    while body != 0 {
        let (adr, num) = (model.body_jntadr()[body], model.body_jntnum()[body]);
        for j in (adr.max(0)..adr.max(0) + num).rev() {
            if model.jnt_type()[j as usize] == MjtJoint::mjJNT_HINGE {
                joints.push(j as usize);
            }
        }
        body = model.body_parentid()[body] as usize;
    }
    joints.reverse();
    joints
}

/// Is `body` `root` or below it?
fn is_below(model: &MjModel, mut body: usize, root: usize) -> bool {
    loop {
        if body == root {
            return true;
        }
        if body == 0 {
            return false;
        }
        body = model.body_parentid()[body] as usize;
    }
}

/// The geoms of `root` and of every body below it.
pub(super) fn subtree_geoms(model: &MjModel, root: usize) -> Vec<usize> {
    (0..model.geom_bodyid().len())
        .filter(|&g| is_below(model, model.geom_bodyid()[g] as usize, root))
        .collect()
}

/// `remove = [[t, "body"]]` as `(t, the body's geoms)`, in time order.
pub(super) fn removals(
    model: &MjModel,
    remove: &[(f64, String)],
) -> Result<Vec<(f64, Vec<usize>)>, MujocoError> {
    let mut out = remove
        .iter()
        .map(|(t, name)| {
            let body = model
                .name_to_id(MjtObjBase::mjOBJ_BODY, name)
                .ok_or_else(|| err("remove", format!("the model has no body `{name}`")))?;
            if body == 0 {
                return Err(err("remove", "the world body cannot be removed"));
            }
            Ok((*t, subtree_geoms(model, body)))
        })
        .collect::<Result<Vec<_>, _>>()?;
    out.sort_by(|a, b| a.0.total_cmp(&b.0));
    Ok(out)
}

/// What a force sensor at `site` reads of the weight of the bodies beyond
/// it (world frame, N): MuJoCo's sensor reports the parent's force on
/// them, which holds their weight up.
pub(super) fn weight_beyond(model: &MjModel, site: usize) -> Vec3 {
    let body = model.site_bodyid()[site] as usize;
    let g = model.opt().gravity;
    Vec3::new(g[0], g[1], g[2]) * model.body_subtreemass()[body]
}

/// The model's keyframe `home` if it has one, else `qpos0`.
pub(super) fn start_pose(data: &mut MjData<Box<MjModel>>) {
    match data.model().name_to_id(MjtObjBase::mjOBJ_KEY, "home") {
        // The key exists, so the index is valid.
        Some(k) => data.reset_keyframe(k).unwrap_or_else(|_| data.reset()),
        None => data.reset(),
    }
}

/// The radius of the tool's tip: the largest sphere among its geoms, m
/// (0 without one). The tool *site* stops this far from a surface.
fn tool_radius_m(model: &MjModel, tool_geoms: &[usize]) -> f64 {
    tool_geoms
        .iter()
        .filter(|&&g| model.geom_type()[g] == MjtGeomBase::mjGEOM_SPHERE)
        .map(|&g| model.geom_size()[g][0])
        .fold(0.0, f64::max)
}

/// The scene's surfaces in the task frame (origin at the tool site's
/// start), as the tool site meets them: each colliding plane, and the face
/// of each colliding box that faces the tool's start, pushed out by the
/// tool's radius. A box on a slide joint with a spring is a spring surface
/// of that stiffness; the others are walls (their contact stiffness is
/// MuJoCo's, not recorded). Removed bodies' surfaces carry their time.
pub(super) fn truth_surfaces(
    data: &MjData<Box<MjModel>>,
    site: usize,
    tool_geoms: &[usize],
    origin_m: Vec3,
    removals: &[(f64, Vec<usize>)],
) -> Result<Vec<Surface>, MujocoError> {
    let model = data.model();
    let radius = tool_radius_m(model, tool_geoms);
    let arm_root = model.body_rootid()[model.site_bodyid()[site] as usize] as usize;
    let mut out = Vec::new();
    for g in 0..model.geom_bodyid().len() {
        let body = model.geom_bodyid()[g] as usize;
        let collides = model.geom_contype()[g] != 0 || model.geom_conaffinity()[g] != 0;
        if !collides || model.body_rootid()[body] as usize == arm_root && body != 0 {
            continue;
        }
        let Some((n, p)) = facing_plane(data, g, origin_m) else {
            continue;
        };
        let point = p + n * radius - origin_m;
        let truth_err = |e| err("model", format!("geom {g}'s surface: {e}"));
        let mut s = match spring_of(model, body) {
            Some(k) => Surface::new(SurfaceKind::Spring, n, point, k, 0.0),
            None => Surface::new(SurfaceKind::Wall, n, point, 0.0, 0.0),
        }
        .and_then(|s| s.with_mu(model.geom_friction()[g][0]))
        .map_err(truth_err)?;
        if let Some((t, _)) = removals.iter().find(|(_, gs)| gs.contains(&g)) {
            s = s.removed_at(*t).map_err(truth_err)?;
        }
        out.push(s);
    }
    Ok(out)
}

/// `(outward normal, point)` in world coordinates of geom `g`'s surface
/// facing `from` in the current pose: a plane's, or the face of a box
/// `from` is farthest outside of. None for other shapes, or a box `from`
/// is inside.
fn facing_plane(data: &MjData<Box<MjModel>>, g: usize, from: Vec3) -> Option<(Vec3, Vec3)> {
    let model = data.model();
    let (pos, rot) = (Vec3::from(data.geom_xpos()[g]), data.geom_xmat()[g]);
    let axis = |i: usize| Vec3::new(rot[i], rot[3 + i], rot[6 + i]);
    match model.geom_type()[g] {
        MjtGeomBase::mjGEOM_PLANE => Some((axis(2), pos)),
        MjtGeomBase::mjGEOM_BOX => {
            let size = model.geom_size()[g];
            (0..3)
                .flat_map(|i| [1.0, -1.0].map(|s| (axis(i) * s, pos + axis(i) * (s * size[i]))))
                .map(|(n, p)| (n.dot(from - p), n, p))
                .filter(|(d, _, _)| *d > 0.0)
                .max_by(|a, b| a.0.total_cmp(&b.0))
                .map(|(_, n, p)| (n, p))
        }
        _ => None,
    }
}

/// The stiffness of a spring-mounted object: a slide joint of `body` with
/// a spring, N/m.
fn spring_of(model: &MjModel, body: usize) -> Option<f64> {
    let (adr, num) = (model.body_jntadr()[body], model.body_jntnum()[body]);
    (adr.max(0)..adr.max(0) + num)
        .map(|j| j as usize)
        .find(|&j| model.jnt_type()[j] == MjtJoint::mjJNT_SLIDE && model.jnt_stiffness()[j] > 0.0)
        .map(|j| model.jnt_stiffness()[j])
}
