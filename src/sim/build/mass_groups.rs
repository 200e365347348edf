//! Mass groups (thesis 2.2's rigid parts): URDF links joined by `fixed` joints are merged into
//! one rapier body (platform + wedges; base + actuator axes), with mass, CoM and inertia from the
//! model by parallel-axis sums; the design variants (platform mass, link twist inertia, the
//! rigid payload) and the compliant links' halves are applied to the groups here.
//!
//! Owns: [`GroupMass`], the grouping of links ([`MassGroups`]), each rapier body's home frame
//! (at its group's CoM) and the insertion of the group bodies ([`insert_bodies`]).
//!
//! May use: [`crate::model`], rapier (bodies only), [`super::payloads`] (the rigid payload's
//! mass), [`crate::sim::convert`].

use super::payloads::add_rigid_payload;
use crate::model::{JointKind, Machine};
use crate::sim::SimError;
use crate::sim::config::{BaseSupport, TwinConfig};
use crate::sim::convert::{to_rapier_mat, to_rapier_pose};
use nalgebra::{Isometry3, Matrix3, Point3, Translation3, Vector3};
use rapier3d_f64::math::Vector;
use rapier3d_f64::prelude::{MassProperties, PhysicsWorld, RigidBodyBuilder, RigidBodyHandle};

/// Mass properties of a merged group, in the group body's frame.
#[derive(Debug, Clone, Copy)]
pub(crate) struct GroupMass {
    pub(crate) mass_kg: f64,
    pub(crate) com_m: Vector3<f64>,
    pub(crate) inertia_kgm2: Matrix3<f64>,
}

impl GroupMass {
    pub(crate) fn zero() -> Self {
        Self {
            mass_kg: 0.0,
            com_m: Vector3::zeros(),
            inertia_kgm2: Matrix3::zeros(),
        }
    }

    /// Add a part (mass, CoM, inertia about its CoM, all in the group frame): parallel-axis sum.
    pub(crate) fn add(&mut self, m: f64, c: Vector3<f64>, i: Matrix3<f64>) {
        let total = self.mass_kg + m;
        if total <= 0.0 {
            return;
        }
        let com = (self.com_m * self.mass_kg + c * m) / total;
        let shift = |mass: f64, d: Vector3<f64>| {
            (Matrix3::identity() * d.dot(&d) - d * d.transpose()) * mass
        };
        self.inertia_kgm2 =
            self.inertia_kgm2 + shift(self.mass_kg, self.com_m - com) + i + shift(m, c - com);
        self.com_m = com;
        self.mass_kg = total;
    }
}

/// The merged groups of a machine and the home frames of their rapier bodies.
pub(super) struct MassGroups {
    /// Group (its root link) of each model link.
    pub(super) roots: Vec<usize>,
    pub(super) platform_group: usize,
    pub(super) base_group: usize,
    /// The link body of each chain (child of the slider-side cardan's inner revolute).
    pub(super) link_of_chain: [usize; 3],
    /// Mass of each group, indexed by its root: variants and payload applied, split links halved.
    pub(super) masses: Vec<GroupMass>,
    /// The platform group before the payload (the inverse-dynamics oracle adds it itself).
    pub(super) platform_parts_mass: GroupMass,
    /// Each chain's link half when the links are split (compliant twin), else zero.
    pub(super) link_halves: [GroupMass; 3],
    /// Home pose of each link's rapier body (its group's CoM, axes of the representative link).
    pub(super) body_home: Vec<Isometry3<f64>>,
    /// Pose of each link frame in its rapier body's frame.
    pub(super) link_in_body: Vec<Isometry3<f64>>,
}

/// Root of `i` in the union-find forest `g` (with path halving).
fn find(g: &mut [usize], mut i: usize) -> usize {
    while g[i] != i {
        g[i] = g[g[i]];
        i = g[i];
    }
    i
}

/// Group root of every link: union-find over the fixed joints.
fn group_roots(machine: &Machine) -> Vec<usize> {
    let n = machine.bodies.len();
    let mut group: Vec<usize> = (0..n).collect();
    for j in machine.joints.iter().filter(|j| j.kind == JointKind::Fixed) {
        let (a, b) = (find(&mut group, j.parent), find(&mut group, j.child));
        if a != b {
            group[b] = a;
        }
    }
    (0..n).map(|i| find(&mut group, i)).collect()
}

/// Representative link of each link's group: the platform or base role if the group holds it,
/// else the root.
fn representatives(machine: &Machine, roots: &[usize]) -> Vec<usize> {
    let roles = &machine.roles;
    let mut rep: Vec<usize> = roots.to_vec();
    for special in [roles.platform, roles.base] {
        let r = roots[special];
        for (i, root) in roots.iter().enumerate() {
            if *root == r {
                rep[i] = special;
            }
        }
    }
    rep
}

/// Inertia of link `i` about its CoM in its representative's frame (`rel`: link in
/// representative), with the axial moment replaced by the twist inertia for the chains' links.
fn link_inertia(
    machine: &Machine,
    config: &TwinConfig,
    link_of_chain: &[usize; 3],
    i: usize,
    rel: &Isometry3<f64>,
) -> Result<Matrix3<f64>, SimError> {
    let body = &machine.bodies[i];
    let r = rel.rotation.to_rotation_matrix();
    let mut inertia = r.matrix() * body.inertia_kgm2 * r.matrix().transpose();
    if link_of_chain.contains(&i)
        && let Some(ax) = config.link_twist_inertia_kgm2
    {
        // Replace the axial moment (about the link line) keeping the transverse ones.
        let u = machine.geometry.link_unit(
            &machine.home_platform_m,
            link_of_chain.iter().position(|&l| l == i).unwrap_or(0),
        )?;
        let u_body = body.home.rotation.inverse() * u;
        let u_rel = rel.rotation * u_body;
        let current = u_rel.dot(&(inertia * u_rel));
        inertia += u_rel * u_rel.transpose() * (ax - current);
    }
    Ok(inertia)
}

/// Group the machine's links and compute every group's mass (see the module doc). With
/// `split_links`, each chain's link is two rapier bodies, its two halves joined by the link
/// spring: both keep the link's CoM and take half its mass and inertia (a lumped split, the
/// spring at mid-link).
pub(super) fn mass_groups(
    machine: &Machine,
    config: &TwinConfig,
    split_links: bool,
) -> Result<MassGroups, SimError> {
    let n = machine.bodies.len();
    let roles = &machine.roles;
    let roots = group_roots(machine);
    let rep = representatives(machine, &roots);
    let platform_group = roots[roles.platform];
    let base_group = roots[roles.base];
    let link_of_chain: [usize; 3] =
        std::array::from_fn(|i| machine.joints[roles.lower_cardans[i][1]].child);
    let mut masses = vec![GroupMass::zero(); n];
    for (i, body) in machine.bodies.iter().enumerate() {
        let rel = machine.bodies[rep[i]].home.inverse() * body.home;
        let com = rel * Point3::from(body.com_m);
        let inertia = link_inertia(machine, config, &link_of_chain, i, &rel)?;
        masses[roots[i]].add(body.mass_kg, com.coords, inertia);
    }
    if let Some(m) = config.platform_mass_kg {
        let g = &mut masses[platform_group];
        let k = m / g.mass_kg;
        g.mass_kg = m;
        g.inertia_kgm2 *= k;
    }
    let platform_parts_mass = masses[platform_group];
    if let Some(p) = &config.payload {
        add_rigid_payload(&mut masses[platform_group], p);
    }
    let mut link_halves = [GroupMass::zero(); 3];
    if split_links {
        for (i, &l) in link_of_chain.iter().enumerate() {
            let g = &mut masses[roots[l]];
            g.mass_kg *= 0.5;
            g.inertia_kgm2 *= 0.5;
            link_halves[i] = *g;
        }
    }
    // Every rapier body's frame sits at its group's centre of mass (axes of the representative
    // link). Why: with the 200 kg payload's CoM 0.5 m above the TCP and the body frame at the
    // TCP, the multibody root went unstable within 0.1 s (measured); with the frame at the CoM
    // it is stable.
    let body_home: Vec<Isometry3<f64>> = (0..n)
        .map(|i| machine.bodies[rep[i]].home * Translation3::from(masses[roots[i]].com_m))
        .collect();
    let link_in_body = (0..n)
        .map(|i| body_home[i].inverse() * machine.bodies[i].home)
        .collect();
    Ok(MassGroups {
        roots,
        platform_group,
        base_group,
        link_of_chain,
        masses,
        platform_parts_mass,
        link_halves,
        body_home,
        link_in_body,
    })
}

/// The rapier body of every group and of every link.
pub(super) struct Bodies {
    /// Indexed by group root (`None` for links that are not a root).
    pub(super) of_group: Vec<Option<RigidBodyHandle>>,
    /// Indexed by model link (merged links share a handle).
    pub(super) of_link: Vec<RigidBodyHandle>,
}

impl Bodies {
    /// The body of group `g` (a root).
    pub(super) fn group(&self, g: usize) -> RigidBodyHandle {
        self.of_group[g].expect("every group has a body")
    }
}

/// A dynamic body at `home` with the given mass properties about its origin.
pub(super) fn dynamic_body(home: &Isometry3<f64>, m: &GroupMass) -> RigidBodyBuilder {
    RigidBodyBuilder::dynamic()
        .pose(to_rapier_pose(home))
        .can_sleep(false)
        .additional_mass_properties(MassProperties::with_inertia_matrix(
            Vector::ZERO,
            m.mass_kg,
            to_rapier_mat(&m.inertia_kgm2),
        ))
}

/// Insert one rapier body per group, in link order. The base is fixed (the ground) unless the
/// compliant machine stands on its rubber feet.
pub(super) fn insert_bodies(
    world: &mut PhysicsWorld,
    config: &TwinConfig,
    groups: &MassGroups,
) -> Bodies {
    let n = groups.roots.len();
    let on_feet = config.compliant && config.base == BaseSupport::RubberFeet;
    let mut of_group = vec![None; n];
    for i in 0..n {
        let g = groups.roots[i];
        if of_group[g].is_some() {
            continue;
        }
        let m = &groups.masses[g];
        let builder = if g == groups.base_group && !on_feet {
            RigidBodyBuilder::fixed()
                .pose(to_rapier_pose(&groups.body_home[i]))
                .can_sleep(false)
                .additional_mass_properties(MassProperties::with_inertia_matrix(
                    Vector::ZERO,
                    m.mass_kg,
                    to_rapier_mat(&m.inertia_kgm2),
                ))
        } else {
            dynamic_body(&groups.body_home[i], m)
        };
        of_group[g] = Some(world.insert_body(builder));
    }
    let of_link = (0..n)
        .map(|i| of_group[groups.roots[i]].expect("every group has a body"))
        .collect();
    Bodies { of_group, of_link }
}
