//! The compliant machine's springs (thesis 2.3, calibrated on the EMA of 3.1): rail bushings
//! carriage → base, screw springs nut → carriage, the link spring — each link split in two
//! halves joined by it ([`LinkCompliance::Split`]), or folded in series into the rail bushing's
//! rotation about the link axis and into the screw ([`LinkCompliance::Folded`], the compliant
//! twin's default) — and the seven rubber feet base → ground. Every spring is a [`Bushing`]
//! (force-based motors: implicit, see [`crate::sim::bushing`]).
//!
//! Owns: where each spring is anchored and on which axes it acts. The spring constants come from
//! the parameter file's `[compliance]` section through [`crate::sim::bushing`].
//!
//! May use: rapier joints, [`crate::model`], [`crate::sim::bushing`], [`crate::sim::convert`].

use super::drive::SliderFrame;
use super::mass_groups::{MassGroups, dynamic_body};
use crate::model::params::{ComplianceParams, ScrewParams};
use crate::model::{Body, Machine};
use crate::sim::bushing::{Bushing, ExplicitDamper, LinkSpring, SolverPath};
use crate::sim::config::{LinkCompliance, Topology, TwinConfig};
use crate::sim::convert::{to_rapier_pose, to_rapier_vec};
use crate::sim::hysteretic::{FootBranch, MaxwellFoot};
use crate::sim::{SimError, SolverSettings};
use nalgebra::{Isometry3, Matrix3, Point3, Rotation3, SymmetricEigen, UnitQuaternion, Vector3};
use rapier3d_f64::math::Vector;
use rapier3d_f64::prelude::{
    GenericJoint, ImpulseJointHandle, JointAxesMask, PhysicsWorld, RigidBodyHandle,
};

/// The `[compliance]` section when the twin is compliant (`None`: rigid).
pub(super) fn compliance(
    machine: &Machine,
    config: &TwinConfig,
) -> Result<Option<ComplianceParams>, SimError> {
    if !config.compliant {
        return Ok(None);
    }
    let c = machine
        .params
        .compliance
        .clone()
        .ok_or(SimError::MissingCompliance)?;
    if config.topology != Topology::Multibody {
        return Err(SimError::NeedsMultibody {
            feature: "the compliant twin (link springs)",
        });
    }
    Ok(Some(c))
}

/// The compliant links' lower halves and the spring between the halves.
pub(super) struct LinkHalves {
    /// Lower-half body of each chain's link (`None` when rigid).
    pub(super) lower: [Option<RigidBodyHandle>; 3],
    pub(super) spring: Option<LinkSpring>,
}

/// Insert the links' lower halves (the upper halves are the link groups' own bodies).
pub(super) fn insert_link_halves(
    world: &mut PhysicsWorld,
    compliance: Option<&ComplianceParams>,
    groups: &MassGroups,
) -> LinkHalves {
    let spring = compliance.map(|c| LinkSpring::new(&c.link, &c.bearings));
    let mut lower = [None; 3];
    if spring.is_some() {
        for (i, &l) in groups.link_of_chain.iter().enumerate() {
            let body = dynamic_body(&groups.body_home[l], &groups.link_halves[i]);
            lower[i] = Some(world.insert_body(body));
        }
    }
    LinkHalves { lower, spring }
}

/// The link spring of chain `i` between the two halves, on the link axis: free along and about
/// the axis (the spring's motors), locked across it.
pub(super) fn link_spring_joint(
    machine: &Machine,
    groups: &MassGroups,
    i: usize,
    spring: &LinkSpring,
    solver: &SolverSettings,
) -> Result<GenericJoint, SimError> {
    let u = machine.geometry.link_unit(&machine.home_platform_m, i)?;
    let u_body = groups.body_home[groups.link_of_chain[i]].rotation.inverse() * u;
    let half = &groups.link_halves[i];
    let j_axial = u_body.dot(&(half.inertia_kgm2 * u_body));
    let mut joint = spring
        .bushing(half.mass_kg, j_axial)
        .with_structural_damping(machine.params.structural_damping_s())
        .for_scheme(solver)
        .joint(Vector::ZERO, Vector::ZERO);
    joint.lock_axes(
        JointAxesMask::LIN_Y | JointAxesMask::LIN_Z | JointAxesMask::ANG_Y | JointAxesMask::ANG_Z,
    );
    joint.set_local_axis1(to_rapier_vec(&u_body));
    joint.set_local_axis2(to_rapier_vec(&u_body));
    Ok(joint)
}

/// A chain's link spring folded into its drive ([`crate::sim::LinkCompliance::Folded`]).
pub(super) struct FoldedLink {
    /// The link's unit vector at home (slider side → platform side), world.
    pub(super) u: Vector3<f64>,
    pub(super) spring: LinkSpring,
}

/// The three chains' folded link springs when the twin is compliant with
/// [`crate::sim::LinkCompliance::Folded`] links (`None` otherwise).
pub(super) fn folded_links(
    machine: &Machine,
    config: &TwinConfig,
    compliance: Option<&ComplianceParams>,
) -> Result<Option<[FoldedLink; 3]>, SimError> {
    let Some(c) = compliance.filter(|_| config.links == LinkCompliance::Folded) else {
        return Ok(None);
    };
    let spring = LinkSpring::new(&c.link, &c.bearings);
    let mut u = [Vector3::zeros(); 3];
    for (i, ui) in u.iter_mut().enumerate() {
        *ui = machine.geometry.link_unit(&machine.home_platform_m, i)?;
    }
    Ok(Some(u.map(|u| FoldedLink { u, spring })))
}

/// The screw's axial stiffness with the link's axial compliance in series, N/m. A vertical
/// slider force `F` loads the link with `F / cos φ` along it (φ: the link's angle from the
/// vertical), and the link's stretch `F / (k_a cos φ)` moves the slider's end by `1 / cos φ` of
/// it: in the slider coordinate the link is the spring `k_a cos² φ`.
pub(super) fn screw_with_link(c: &ComplianceParams, link: &FoldedLink) -> ScrewParams {
    let cos_phi = link.u.z.abs();
    let k_link = link.spring.axial_n_per_m * cos_phi * cos_phi;
    let k = 1.0 / (1.0 / c.screw.axial_stiffness_n_per_m + 1.0 / k_link);
    ScrewParams {
        axial_stiffness_n_per_m: k,
        ..c.screw.clone()
    }
}

/// The rail bushing's rotational springs with the link's twist compliance in series about the
/// link axis `u`: `K = (K_rail⁻¹ + u uᵀ / k_twist)⁻¹`, returned as its principal stiffnesses and
/// axes (a proper rotation whose columns are the joint frame's x, y, z). Damping: the rail's
/// ratio on each principal spring with the carriage's inertia, as [`Bushing::rail`] does.
pub(super) fn rail_rotation_with_link(
    rail: &Bushing,
    link: &FoldedLink,
    carriage_inertia_kgm2: f64,
    damping_ratio: f64,
) -> (Bushing, Rotation3<f64>) {
    // The rail's rotational springs are about world x, y, z (the base and carriage frames are
    // parallel to the world at home, as `Bushing::rail` assumes).
    let k_rail = Matrix3::from_diagonal(&Vector3::new(
        rail.stiffness[3],
        rail.stiffness[4],
        rail.stiffness[5],
    ));
    // (K⁻¹ + u uᵀ / k_t)⁻¹ in its stiffness form (Sherman–Morrison): no inverse, so a free rail
    // axis (a zero stiffness) stays free instead of voiding the inversion.
    let ku = k_rail * link.u;
    let k = (k_rail - ku * ku.transpose() / (link.spring.twist_nm_per_rad + link.u.dot(&ku)))
        .symmetric_part();
    let eig = SymmetricEigen::new(k);
    let mut axes = eig.eigenvectors;
    if axes.determinant() < 0.0 {
        axes.set_column(2, &(-axes.column(2)));
    }
    let mut b = Bushing {
        stiffness: [0.0; 6],
        damping: [0.0; 6],
    };
    for a in 0..3 {
        let ka = eig.eigenvalues[a].max(0.0);
        b.stiffness[3 + a] = ka;
        b.damping[3 + a] = 2.0 * damping_ratio * (ka * carriage_inertia_kgm2).sqrt();
    }
    (b, Rotation3::from_matrix_unchecked(axes))
}

/// The rubber feet (parameter file): one under the base centre, the others on a circle, in the
/// floor plane z = 0 of the base link; each a point spring-damper base → ground. Ring foot 1
/// (on the base link's +x axis) carries the levelling asymmetry `feet.foot_1_stiffness_factor`
/// on its stiffness and damping. Returns the feet's explicit dampers (empty unless the solver's
/// law is [`NumericalDamping::Centred`](crate::sim::NumericalDamping::Centred)): each foot's
/// joint keeps the damping less that part.
pub(super) fn insert_feet(
    world: &mut PhysicsWorld,
    machine: &Machine,
    c: &ComplianceParams,
    groups: &MassGroups,
    (ground, base): (RigidBodyHandle, RigidBodyHandle),
    solver: &SolverSettings,
) -> Result<FeetElements, SimError> {
    let maxwell = c
        .feet
        .maxwell()
        .map_err(|source| SimError::FeetDamping { source })?;
    let foot = Bushing::foot(&c.feet)
        .with_structural_damping(c.structure.stiffness_proportional_damping_s);
    let roles = &machine.roles;
    let base_link_home = machine.bodies[roles.base].home;
    let n_ring = c.feet.count - 1;
    let mut out = FeetElements::default();
    for k in 0..c.feet.count {
        let local = if k == 0 {
            Vector3::zeros()
        } else {
            let a = std::f64::consts::TAU * (k - 1) as f64 / n_ring as f64;
            let aspect = c.feet.layout_aspect;
            Vector3::new(a.cos() * aspect, a.sin() / aspect, 0.0) * c.feet.circle_radius_m
        };
        let world_pt = base_link_home * Point3::from(local);
        let in_base = groups.body_home[roles.base].inverse() * world_pt;
        let factor = if k == 1 {
            c.feet.foot_1_stiffness_factor
        } else {
            1.0
        };
        // Hysteretic feet: explicit forces, no joint (`sim::hysteretic`: no numerical damping,
        // the rubber's loss alone).
        if let Some(series) = &maxwell {
            let spring = Bushing::foot_spring(&c.feet).scaled(factor).stiffness;
            let branches = series
                .branches
                .iter()
                .map(|b| FootBranch {
                    stiffness_npm: std::array::from_fn(|a| spring[a] * b.stiffness_ratio),
                    relaxation_time_s: b.relaxation_time_s(),
                    damper_m: [0.0; 3],
                })
                .collect();
            out.maxwell.push(MaxwellFoot::new(
                (
                    to_rapier_vec(&in_base.coords),
                    to_rapier_vec(&world_pt.coords),
                ),
                std::array::from_fn(|a| spring[a] * series.instantaneous_ratio()),
                branches,
                solver.dt_s,
            ));
            continue;
        }
        let stated = foot.scaled(factor);
        let explicit: [f64; 3] = std::array::from_fn(|a| {
            crate::sim::explicit_damping_share(stated.stiffness[a], stated.damping[a], solver)
        });
        let mut implicit = stated;
        for (d, e) in implicit.damping.iter_mut().zip(explicit) {
            *d -= e;
        }
        let joint = world.insert_impulse_joint(
            ground,
            base,
            implicit.for_scheme(solver).joint(
                to_rapier_vec(&world_pt.coords),
                to_rapier_vec(&in_base.coords),
            ),
        );
        if explicit.iter().any(|&e| e > 0.0) {
            out.dampers.push(ExplicitDamper {
                joint,
                point_in_body_m: to_rapier_vec(&in_base.coords),
                damping_nspm: explicit,
            });
        }
    }
    Ok(out)
}

/// The feet's explicit elements: the centred dampers' halves and the hysteretic law's Maxwell
/// branches (each empty unless the solver's law or the model file's asks for it).
#[derive(Debug, Default)]
pub(super) struct FeetElements {
    pub(super) dampers: Vec<ExplicitDamper>,
    pub(super) maxwell: Vec<MaxwellFoot>,
}

/// The screw spring nut → carriage (z only), anchored at the nut's origin and at the slider
/// origin in the carriage, for a carriage of `carriage_kg`. The carriage is a link of the
/// platform's multibody, so the joint takes rapier's generic path (`path`).
pub(super) fn screw_joint(
    c: &ComplianceParams,
    carriage_kg: f64,
    frame: &SliderFrame,
    link: Option<&FoldedLink>,
    path: SolverPath,
    solver: &SolverSettings,
) -> GenericJoint {
    let screw = link.map_or_else(|| c.screw.clone(), |l| screw_with_link(c, l));
    Bushing::screw(&screw, carriage_kg)
        .with_structural_damping(c.structure.stiffness_proportional_damping_s)
        .for_scheme(solver)
        .joint_on(
            Vector::ZERO,
            to_rapier_vec(&frame.in_carriage.translation.vector),
            path,
        )
}

/// The rail bushing base → carriage at the slider origin (`frame`), for the carriage link
/// `carriage`. Its axes in the actuator frame are world x/y/z rotated about z; the bushing is
/// isotropic in the horizontal plane, so world axes serve. The carriage is a link of the
/// platform's multibody: rapier's generic path (`path`), whose angular springs the bushing
/// compensates (`docs/engine.md`, "Generic path").
///
/// With a folded link (`link`) the bushing's rotations go to a second joint at the same anchor
/// whose frame is the principal frame of the rotational springs with the link's twist in
/// series ([`rail_rotation_with_link`]); the first joint keeps the translations. Returns the
/// joints (one, or two with a folded link).
pub(super) fn insert_rail(
    world: &mut PhysicsWorld,
    c: &ComplianceParams,
    carriage: &Body,
    bodies: (RigidBodyHandle, RigidBodyHandle),
    (frame, link): (&SliderFrame, Option<&FoldedLink>),
    path: SolverPath,
    solver: &SolverSettings,
) -> Vec<ImpulseJointHandle> {
    let inertia = carriage.inertia_kgm2[(0, 0)];
    let rail = Bushing::rail(&c.rail, carriage.mass_kg, inertia);
    let finish = |b: &Bushing| {
        b.with_structural_damping(c.structure.stiffness_proportional_damping_s)
            .for_scheme(solver)
    };
    let (a1, a2) = (&frame.in_base.translation, &frame.in_carriage.translation);
    let Some(link) = link else {
        let rj = finish(&rail).joint_on(to_rapier_vec(&a1.vector), to_rapier_vec(&a2.vector), path);
        return vec![world.insert_impulse_joint(bodies.0, bodies.1, rj)];
    };
    let mut translations = rail;
    for a in 3..6 {
        translations.stiffness[a] = 0.0;
        translations.damping[a] = 0.0;
    }
    let tj =
        finish(&translations).joint_on(to_rapier_vec(&a1.vector), to_rapier_vec(&a2.vector), path);
    let (rotations, axes) = rail_rotation_with_link(&rail, link, inertia, c.rail.damping_ratio);
    let mut rj = finish(&rotations).joint_on(Vector::ZERO, Vector::ZERO, path);
    // The frames' axes are the principal axes (world at home) in each body's frame.
    let in_base = frame.in_base.rotation * frame.origin.rotation.inverse();
    let in_carriage = frame.in_carriage.rotation * frame.origin.rotation.inverse();
    let q = UnitQuaternion::from_rotation_matrix(&axes);
    rj.local_frame1 = to_rapier_pose(&Isometry3::from_parts(*a1, in_base * q));
    rj.local_frame2 = to_rapier_pose(&Isometry3::from_parts(*a2, in_carriage * q));
    vec![
        world.insert_impulse_joint(bodies.0, bodies.1, tj),
        world.insert_impulse_joint(bodies.0, bodies.1, rj),
    ]
}
