//! The kinematic geometry derived from the URDF (never from constants): per chain the base
//! radius s, platform radius b and link length l, which must agree between chains; the actuator
//! angles; the home platform and slider heights, checked against the IK (thesis 2.1.1).

use super::checks::Checker;
use super::machine::{Body, Joint, RoleIndex};
use super::params::LimitsParams;
use super::{Inconsistency, ModelError};
use crate::kinematics::{Geometry, Limits};
use nalgebra::Vector3;

/// What the URDF's home pose gives the kinematics.
pub(super) struct DerivedGeometry {
    pub(super) geometry: Geometry,
    pub(super) home_platform_m: Vector3<f64>,
    pub(super) home_slider_m: [f64; 3],
    pub(super) limits: Limits,
}

/// Derive and check the geometry.
pub(super) fn derive_geometry(
    bodies: &[Body],
    joints: &[Joint],
    roles: &RoleIndex,
    lp: &LimitsParams,
    cu: &Checker,
) -> Result<DerivedGeometry, ModelError> {
    let (platform, sliders) = (roles.platform, roles.sliders);
    let (lower, upper) = (roles.lower_cardans, roles.upper_cardans);
    let world_point = |j: usize| -> Vector3<f64> {
        let jt = &joints[j];
        (bodies[jt.parent].home * jt.frame_parent)
            .translation
            .vector
    };
    let pc = bodies[platform].home.translation.vector;
    let mut s = [0.0; 3];
    let mut b = [0.0; 3];
    let mut l = [0.0; 3];
    let mut ang = [0.0; 3];
    let mut qz = [0.0; 3];
    for i in 0..3 {
        let sl = &joints[sliders[i]];
        let ax_world = (bodies[sl.parent].home * sl.frame_parent).rotation * sl.axis.into_inner();
        if (ax_world - Vector3::z()).norm() > 1e-9 {
            let found = ax_world.into();
            let el = format!("joint `{}`", sl.name);
            return Err(cu.inconsistent(&el, Inconsistency::SliderNotVertical { found }));
        }
        let lo = world_point(lower[i][0]);
        let up = world_point(upper[i][0]);
        s[i] = (lo.x * lo.x + lo.y * lo.y).sqrt();
        ang[i] = lo.y.atan2(lo.x).rem_euclid(std::f64::consts::TAU);
        b[i] = ((up.x - pc.x).powi(2) + (up.y - pc.y).powi(2)).sqrt();
        l[i] = (up - lo).norm();
        qz[i] = lo.z;
        if (up.z - pc.z).abs() > 1e-6 {
            let el = format!("joint `{}`", joints[upper[i][0]].name);
            let (cardan_z_m, tcp_z_m) = (up.z, pc.z);
            return Err(cu.inconsistent(
                &el,
                Inconsistency::TcpOffPlane {
                    cardan_z_m,
                    tcp_z_m,
                },
            ));
        }
    }
    for i in 1..3 {
        for (name, v) in [
            ("base radius s", s),
            ("platform radius b", b),
            ("link length l", l),
        ] {
            if (v[i] - v[0]).abs() > 1e-6 {
                return Err(cu.inconsistent(
                    "robot",
                    Inconsistency::ChainsDiffer {
                        quantity: name,
                        first_m: v[0],
                        other_m: v[i],
                        chain: i + 1,
                    },
                ));
            }
        }
    }
    let geometry =
        Geometry::with_angles(s[0], b[0], l[0], ang).map_err(|e| cu.inconsistent("robot", e))?;
    let home_platform_m = pc;
    let limits = Limits {
        home_m: home_platform_m.into(),
        stroke_m: lp.stroke_m,
        swing_max_rad: lp.swing_max_deg.to_radians(),
    };
    let q_home = geometry
        .inverse(&home_platform_m)
        .map_err(|e| cu.inconsistent("robot", e))?;
    for i in 0..3 {
        if (q_home[i] - qz[i]).abs() > 1e-6 {
            let el = format!("joint `{}`", joints[sliders[i]].name);
            let (found_m, ik_m) = (qz[i], q_home[i]);
            return Err(cu.inconsistent(&el, Inconsistency::HomeOffIk { found_m, ik_m }));
        }
    }
    Ok(DerivedGeometry {
        geometry,
        home_platform_m,
        home_slider_m: qz,
        limits,
    })
}
