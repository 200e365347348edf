"""MJCF of the compliant delta shaker, generated from models/delta_shaker.urdf and the model file.

The same mechanism as the rapier twin (`src/sim/build/`, links folded into the drive, the
default), written for MuJoCo's reduced coordinates. What maps to what:

- Bodies: every URDF link a MuJoCo body with its URDF inertial (pos, rotation, inertia); links
  joined by URDF `fixed` joints are jointless children (MuJoCo merges them, as the twin's mass
  groups do: base + the three axes; platform + wedge 1). The links' axial moment is the twin's
  `TwinConfig::LINK_TWIST_INERTIA_KGM2` = 8e-4 kg m^2 (the URDF rod's 5.6e-5 replaced, as
  `mass_groups::link_inertia` does). Optional rigid payload: a jointless child of the platform,
  the twin's `RigidPayload::block(m, 0.5)`.
- The tree is rooted at the world (the twin's multibody is rooted at the platform): base ->
  carriage i -> cross -> link -> cross -> wedge i; chain 1 carries the platform (as the URDF
  does); wedges 2 and 3 hang from their chains by the model file's `[[loop_closure]]` revolutes
  and are welded to the platform by `equality weld` (the URDF's fixed joints `platform_mount_2/3`,
  which close the loops).
- Base on its seven rubber feet: three slides and three hinges at the base group's CoM (small
  motions: micrometres, microradians); each foot is three fixed tendons (x, y, z displacement of
  the foot point, the small-motion kinematics of the base's six joint coordinates) with the
  foot's stiffness (ring foot 1 x the levelling factor). With the hysteretic law
  (`damping_law = "hysteretic"`, as models/delta_shaker.toml sets it) the tendons carry the
  equilibrium spring k_inf
  and the generalised Maxwell series of `model::rubber` (the same least-squares fit, redone
  here) acts through auxiliary coordinates: for each branch b and each eigenvector v of the
  feet's storage stiffness over the base's six coordinates, a coordinate z with the spring
  w_b lam (v.q - z) and the damper w_b lam tau_b (exactly the twin's per-foot branches summed,
  since every foot's branch is w_b times its storage stiffness); each z has an armature of its
  damper x 1 us, a time constant far below tau_b (0.53 ms for the 300 Hz branch). With the
  viscous law each tendon has the dashpot `Bushing::foot` (loss factor at 25 Hz, + beta k).
  `base="anchored"`: no base joints, no feet.
- Carriage on its rail: slides x, y (the rail's 4k, damping 2 zeta sqrt(k m) + beta k), slide z
  free (held by the screw), three hinges about the principal axes of the rail's rotational
  springs with the link's twist in series about the link axis (`compliance::rail_rotation_with_
  link`: K = (K_rail^-1 + u u^T / k_twist)^-1, damping 2 zeta sqrt(k_a J) + beta k_a), all at the
  slider origin (the bushing's anchor).
- Nut (`sim::build::drive`): a body of NUT_BODY_FRACTION (2 %) of the reflected mass
  J_s (2 pi / p)^2 on a slide z to the world (the twin's prismatic guide to the ground; no
  weight, the twin's `gravity_scale(0)`), and the rotor's inerter base -> nut (the other 98 %)
  as the `armature` of a "rotor" slide z relative to the base, held to the nut by a tendon
  equality (nut z - base z at the slider - rotor = 0; soft, as the welds).
- Screw (with the link's axial compliance in series, `compliance::screw_with_link`): a fixed
  tendon rotor - carriage slide z (both relative to the base). On the rotor and not on the nut
  body: the soft equality then carries only the 2 % body's own inertia force, not the screw's
  and the loop's (in the twin the body sits between the screw and the loop; equal while the
  equality holds).
- Servo loop (the model file's PI velocity + P position cascade, no load feedforward): on the
  fixed tendon "servo" = the rotor's slide (the nut relative to the base; reaction on the
  base), MuJoCo's `mujoco.pid` actuator plugin with kp = m Kv (Kp + 1/Ti), kd = m Kv,
  ki = m Kv Kp / Ti (`ServoParams::loop_spring`, `integral_gain`), ctrl[0:3] = the set-points;
  beside it a `general` actuator, ctrl[3:6] = c v_set + m a_set (the velocity and
  acceleration feedforward) and the bias - c_visc dL/dt (the viscous friction, not fed
  forward, as in the twin). The plugin's force is explicit and its integral a rectangle rule
  (the twin: the trapezoid, the integral at the step's middle).
- Cardans: the URDF revolutes as hinges; the six outer axes carry the model file's damping
  (19.5 N m s/rad: a dashpot, or LuGre's micro-damping, which acts while the elements
  pre-slide and is dropped when they slide) and, with `cardan_friction="presliding"` (the EMA's small amplitude, the
  default of `deltatwin modal`), the Dahl elements' tangent stiffness sigma0 as joint stiffness;
  the nuts' Dahl elements as sigma0 = Fc / range on the servo tendon's line (a second tendon).
  `cardan_friction="sliding"` (the drive FRF's regime, the default of `deltatwin modal frf`): no
  spring. `friction=True` adds MuJoCo's dry friction (`frictionloss`, a soft constraint) at the
  Dahl levels (1 N m on the outer axes, 40 N on the nut tendons): the closest MuJoCo element to
  the twin's sliding friction, for the speed workload only.

Friction, gravity's geometric stiffness and everything else the linear model leaves out are
left out of the linearisation by the caller (gravity off there).

Not the same as the twin (each checked against `deltatwin modal`, see mujoco_peer.py):
- topology: rapier's multibody is rooted at the platform and the loops close through the
  compliant rails and screws (no hard loop constraint); here the tree is rooted at the world
  and two welds close the loops at the platform (soft constraints, solref 2 dt, solimp 0.9999);
- the base: six scalar joints (small-rotation composition) and the feet, screw and servo lines
  as fixed tendons, linear in the base's joint coordinates (exact to first order in the base's
  micrometre motion; the carriage's own slide is exact), where rapier has a free body and point
  bushings;
- the rail's rotations: three hinges about the principal axes composed in sequence (first-order
  equal to rapier's three-axis joint frame);
- friction: none (modes and FRF as the linear model: tangent springs or nothing); in the speed
  workload, optionally MuJoCo's Coulomb `frictionloss` at the Dahl levels, not the Dahl law;
- the servo's peak-force cap (14 kN) is not modelled (never reached here);
- the nut's inerter: a rotor slide relative to the base joined to the nut by a soft equality,
  where rapier has the inerter in the loop's motor row;
- numerics: MuJoCo's integrators (Euler: explicit stiffness, explicit tendon and actuator damping,
  implicit joint damping) against rapier's implicit springs under the compensated law.
"""
import math
import os
import tomllib
import xml.etree.ElementTree as ET

import numpy as np

# The twin's fixed facts that are not in the model file (src/sim/config.rs, src/sim/bench.rs).
LINK_TWIST_INERTIA_KGM2 = 8.0e-4
NUT_BODY_FRACTION = 0.02  # src/sim/build/drive.rs: the nut body's share of the reflected mass
GRAVITY_MPS2 = 9.81


def _vec(s, n=3):
    v = [float(x) for x in s.split()] if s else [0.0] * n
    return np.array(v)


def rpy_matrix(rpy):
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    return rz @ ry @ rx


def gravity_of(g):
    return GRAVITY_MPS2 if g else 0.0


class Machine:
    """The URDF and the model file, read into the numbers the twin builds from."""

    def __init__(self, model_path):
        with open(model_path, "rb") as f:
            self.toml = tomllib.load(f)
        urdf_path = os.path.join(os.path.dirname(model_path), self.toml["urdf"])
        root = ET.parse(urdf_path).getroot()
        self.links, self.joints = {}, {}
        for l in root.findall("link"):
            ine = l.find("inertial")
            o = ine.find("origin")
            i = ine.find("inertia").attrib
            R = rpy_matrix(_vec(o.get("rpy")))
            I = np.array([[float(i["ixx"]), float(i["ixy"]), float(i["ixz"])],
                          [float(i["ixy"]), float(i["iyy"]), float(i["iyz"])],
                          [float(i["ixz"]), float(i["iyz"]), float(i["izz"])]])
            self.links[l.get("name")] = {
                "mass": float(ine.find("mass").get("value")),
                "com": _vec(o.get("xyz")),
                "inertia": R @ I @ R.T,  # in the link frame (parallel to the world at home)
            }
        for j in root.findall("joint"):
            o = j.find("origin")
            ax = j.find("axis")
            rpy = _vec(o.get("rpy"))
            assert np.allclose(rpy, 0), "all URDF frames are parallel to the world at home"
            self.joints[j.get("name")] = {
                "type": j.get("type"),
                "parent": j.find("parent").get("link"),
                "child": j.find("child").get("link"),
                "origin": _vec(o.get("xyz")),
                "axis": _vec(ax.get("xyz")) if ax is not None else None,
            }
        self.roles = self.toml["roles"]
        # World position of every link frame at home (the base link at the world origin).
        self.home = {self.roles["base"]: np.zeros(3)}
        pending = list(self.joints.values())
        while pending:
            rest = []
            for j in pending:
                if j["parent"] in self.home:
                    self.home[j["child"]] = self.home[j["parent"]] + j["origin"]
                elif j["child"] in self.home:
                    self.home[j["parent"]] = self.home[j["child"]] - j["origin"]
                else:
                    rest.append(j)
            assert len(rest) < len(pending), "URDF graph not connected"
            pending = rest
        self.closures = {c["name"]: c for c in self.toml.get("loop_closure", [])}
        c = self.toml["compliance"]
        self.c = c
        self.beta = c["structure"]["stiffness_proportional_damping_s"]
        d = self.toml["drive"]
        r = 0.5 * d["screw_diameter_m"]
        m_screw = math.pi * r * r * d["screw_length_m"] * d["screw_density_kgpm3"]
        j_s = d["motor_inertia_kgm2"] + d["coupling_inertia_kgm2"] + 0.5 * m_screw * r * r
        self.ratio = 2 * math.pi / d["lead_m"]
        self.reflected_kg = j_s * self.ratio ** 2
        self.peak_force_n = d["peak_torque_nm"] * self.ratio
        self.platform_tcp = self.home[self.roles["platform"]]

    # --- the chains -----------------------------------------------------------------------
    def chain(self, i):
        """Names of chain i (0-based): slider, carriage, lower cardan joints, link, upper joints."""
        r = self.roles
        slider = r["sliders"][i]
        la, lb = r["lower_cardans"][i]
        ub, ua = r["upper_cardans"][i]
        return slider, la, lb, ub, ua

    def link_unit(self, i):
        """The link's unit vector at home, slider side -> platform side (world)."""
        _, la, lb, ub, _ = self.chain(i)
        lower = self.home[self.joints[lb]["child"]]  # the link frame: lower cardan centre
        upper = self.home[self.joints[ub]["child"]]  # the upper cross: upper cardan centre
        u = upper - lower
        return u / np.linalg.norm(u)

    # --- the springs (src/sim/bushing.rs, src/sim/build/compliance.rs) ----------------------
    def link_spring(self):
        l, b = self.c["link"], self.c["bearings"]
        bar_axial = l["youngs_modulus_pa"] * l["section_side_m"] ** 2 / l["free_length_m"]
        k_ball = b["ball_radial_load_n"] / b["ball_radial_deflection_m"]
        k_tap = b["tapered_radial_load_n"] / b["tapered_radial_deflection_m"]
        per_cardan = 0.5 / k_ball + 0.5 / k_tap
        axial = 1.0 / (1.0 / bar_axial + 2.0 * per_cardan)
        return axial, l["twist_stiffness_nm_per_rad"]

    def carriage(self, i):
        return self.links[self.joints[self.chain(i)[0]]["child"]]

    def rail(self, i):
        """(translational k, c) and the rotational principal (k, c, axes) of chain i."""
        p = self.c["rail"]
        car = self.carriage(i)
        m, J = car["mass"], car["inertia"][0, 0]
        k = p["vertex_stiffness_n_per_m"]
        ha, hw = 0.5 * p["vertex_spacing_along_m"], 0.5 * p["vertex_spacing_across_m"]
        kl, kt, kz = 4 * k, 4 * k * ha * ha, 4 * k * hw * hw
        z = p["damping_ratio"]
        cl = 2 * z * math.sqrt(kl * m) + self.beta * kl
        _, k_twist = self.link_spring()
        K = np.diag([kt, kt, kz])
        u = self.link_unit(i)
        ku = K @ u
        Kf = K - np.outer(ku, ku) / (k_twist + u @ ku)
        Kf = 0.5 * (Kf + Kf.T)
        w, V = np.linalg.eigh(Kf)
        if np.linalg.det(V) < 0:
            V[:, 2] = -V[:, 2]
        w = np.maximum(w, 0.0)
        cr = 2 * z * np.sqrt(w * J) + self.beta * w
        return (kl, cl), (w, cr, V)

    def screw(self, i):
        """The screw with the link's axial compliance in series (k cos^2 phi), N/m, and its damping."""
        s = self.c["screw"]
        axial, _ = self.link_spring()
        cos_phi = abs(self.link_unit(i)[2])
        k_link = axial * cos_phi * cos_phi
        k = 1.0 / (1.0 / s["axial_stiffness_n_per_m"] + 1.0 / k_link)
        c = 2 * s["damping_ratio"] * math.sqrt(k * self.carriage(i)["mass"]) + self.beta * k
        return k, c

    def servo(self):
        """The cascade as a PID on the position error (`ServoParams::loop_spring` and
        `integral_gain`): k = m Kv (Kp + 1/Ti), c = m Kv, ki = m Kv Kp / Ti (0 with a P loop);
        the viscous friction; the reflected mass (the acceleration feedforward's mass)."""
        sp = self.c["servo"]
        m = self.reflected_kg
        c = m * sp["velocity_gain_rad_per_s"]
        ti = sp.get("velocity_integral_time_s", 0.0)
        rate = 1.0 / ti if ti > 0 else 0.0
        k = c * (sp["position_gain_per_s"] + rate)
        ki = c * sp["position_gain_per_s"] * rate
        assert not sp.get("load_feedforward", False), "the peer has no screw-force feedforward"
        assert sp.get("controller_rate_hz", 0.0) == 0.0, "the peer's cascade is continuous"
        return k, c, sp["viscous_friction_nspm"], m, ki

    def feet_series(self):
        """The hysteretic feet's generalised Maxwell series (`model::rubber::MaxwellSeries::
        constant_loss`, the same fit): (k_inf ratio, [(k_b ratio, tau_b s)]), every ratio to the
        storage stiffness at the reference frequency; None with the viscous law."""
        f = self.c["feet"]
        if f.get("damping_law", "viscous") != "hysteretic":
            return None
        eta, f_ref, fb = f["loss_factor"], f["reference_frequency_hz"], f["relaxation_frequencies_hz"]
        parts = lambda x: (x * x / (1 + x * x), x / (1 + x * x))
        pts = fb[0] * (fb[-1] / fb[0]) ** (np.arange(60) / 59.0) if len(fb) > 1 else np.array(fb[:1])
        A = np.array([[parts(f_ / b)[1] - eta * parts(f_ / b)[0] for b in fb] for f_ in pts])
        kb = np.linalg.solve(A.T @ A, A.T @ np.full(len(pts), eta))
        assert (kb > 0).all(), kb
        storage = 1.0 + sum(k * parts(f_ref / b)[0] for k, b in zip(kb, fb))
        return 1.0 / storage, [(k / storage, 1.0 / (2 * math.pi * b)) for k, b in zip(kb, fb)]

    def feet(self):
        """[(point in the world, (kx, ky, kz), (cx, cy, cz))] for the seven feet: the stated
        (storage) stiffness; the viscous law's dashpot + beta k, none with the hysteretic law
        (its loss is the Maxwell branches', `sim::build::compliance::insert_feet`)."""
        f = self.c["feet"]
        w = 2 * math.pi * f["reference_frequency_hz"]
        ks, kv = f["shear_stiffness_n_per_m"], f["vertical_stiffness_n_per_m"]
        k = np.array([ks, ks, kv])
        if self.feet_series() is None:
            c = f["loss_factor"] * k / w + self.beta * k
        else:
            c = 0.0 * k
        n_ring = f["count"] - 1
        out = []
        for n in range(f["count"]):
            if n == 0:
                p = np.zeros(3)
            else:
                a = 2 * math.pi * (n - 1) / n_ring
                # The ring's aspect (`feet.layout_aspect`, 1 = a circle): an ellipse R a by R / a.
                aspect = f.get("layout_aspect", 1.0)
                p = np.array([math.cos(a) * aspect, math.sin(a) / aspect, 0.0]) * f["circle_radius_m"]
            s = f["foot_1_stiffness_factor"] if n == 1 else 1.0
            out.append((self.home[self.roles["base"]] + p, k * s, c * s))
        return out

    def base_com(self):
        """CoM of the base group (base + everything fixed to it), world."""
        group = self.fixed_group(self.roles["base"])
        m = sum(self.links[l]["mass"] for l in group)
        return sum(self.links[l]["mass"] * (self.home[l] + self.links[l]["com"]) for l in group) / m

    def fixed_group(self, link):
        group, grew = {link}, True
        while grew:
            grew = False
            for j in self.joints.values():
                if j["type"] == "fixed" and (j["parent"] in group) != (j["child"] in group):
                    group |= {j["parent"], j["child"]}
                    grew = True
        return group


def _f(v):
    return " ".join(f"{x:.17g}" for x in np.atleast_1d(v))


BASE_COORDS = [f"base_t{a}" for a in "xyz"] + [f"base_r{a}" for a in "xyz"]


def base_point_terms(P, p, axis):
    """Fixed-tendon terms of the small-motion displacement of base point p along `axis`:
    t + theta x (p - P), theta about the base group's CoM P."""
    d = p - P
    e = np.eye(3)[axis]
    # displacement . e = t_e + (theta x d) . e = t_e + theta . (d x e)
    coef = np.cross(d, e)
    terms = [(f"base_t{'xyz'[axis]}", 1.0)]
    terms += [(f"base_r{'xyz'[a]}", coef[a]) for a in range(3) if abs(coef[a]) > 1e-15]
    return terms


def feet_stiffness(mach, P):
    """The feet's storage stiffness over the base's six coordinates, sum_f J^T k J, and the
    coordinates' names."""
    K = np.zeros((6, 6))
    for p, k, _ in mach.feet():
        for a in range(3):
            row = np.zeros(6)
            for jn, co in base_point_terms(P, p, a):
                row[BASE_COORDS.index(jn)] += co
            K += k[a] * np.outer(row, row)
    return K, BASE_COORDS


def build_mjcf(mach, *, base="feet", cardan_friction="sliding", payload_kg=0.0,
               payload_com_m=0.5, gravity=True, dt=1.0 / 8192, integrator="implicitfast",
               solver="Newton", iterations=100, tolerance=1e-10, friction=False,
               weld_timeconst=None):
    """The MJCF text (see the module doc). Returns (xml, info) with info the values used."""
    r = mach.roles
    presliding = cardan_friction == "presliding"
    car = mach.toml["compliance"]["cardan"]
    servo_k, servo_c, c_visc, m_nut, servo_ki = mach.servo()
    on_feet = base == "feet"
    P = mach.base_com()
    info = {"reflected_mass_kg": m_nut, "servo_k_n_per_m": servo_k, "servo_c_ns_per_m": servo_c,
            "servo_ki_n_per_m_s": servo_ki, "viscous_friction_ns_per_m": c_visc,
            "nut_body_kg": NUT_BODY_FRACTION * m_nut,
            "rotor_inertance_kg": (1 - NUT_BODY_FRACTION) * m_nut,
            "base_pivot_m": P.tolist(), "chains": []}

    # Which joints are tree joints: every non-fixed URDF joint except the sliders (the carriage
    # gets its own six rail joints) and the fixed joints that close loops (platform_mount_2/3).
    children = {}
    for name, j in mach.joints.items():
        children.setdefault(j["parent"], []).append(name)
    closing_fixed = set()
    for cl in mach.closures.values():
        # the wedge of a loop closure is fixed to the platform in the URDF: that fixed joint
        # is replaced by a weld, the wedge hangs from its cross by the closure's revolute.
        for name, j in mach.joints.items():
            if j["type"] == "fixed" and cl["child"] in (j["parent"], j["child"]):
                closing_fixed.add(name)
    outer_axes = {mach.chain(i)[1] for i in range(3)} | {mach.chain(i)[4] for i in range(3)}
    twist_links = {mach.joints[mach.chain(i)[2]]["child"]: i for i in range(3)}
    carriages = {mach.joints[mach.chain(i)[0]]["child"]: i for i in range(3)}

    def inertial(el, link, body_pos):
        L = mach.links[link]
        I = L["inertia"].copy()
        if link in twist_links:
            u = mach.link_unit(twist_links[link])
            I = I + np.outer(u, u) * (LINK_TWIST_INERTIA_KGM2 - u @ I @ u)
        ET.SubElement(el, "inertial", pos=_f(L["com"]), mass=_f(L["mass"]),
                      fullinertia=_f([I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]]))

    # LuGre's micro-damping (`outer_axis_damping_law = "lugre"`) acts while the Dahl element
    # pre-slides: a dashpot then, none once it slides (MuJoCo's frictionloss is the sliding).
    # Without a Dahl level the twin's LuGre law is the dashpot (the element is the elastic spring).
    lugre = (car.get("outer_axis_damping_law", "viscous") == "lugre"
             and car["outer_axis_friction_torque_nm"] > 0)
    outer_damping = car["outer_axis_damping_nms_per_rad"] if presliding or not lugre else 0.0

    def outer_joint(el, name, axis):
        kw = dict(name=name, type="hinge", pos="0 0 0", axis=_f(axis),
                  damping=_f(outer_damping))
        if presliding:
            kw["stiffness"] = _f(car["outer_axis_stiffness_nm_per_rad"])
        if friction:
            kw["frictionloss"] = _f(car["outer_axis_friction_torque_nm"])
        ET.SubElement(el, "joint", **kw)

    mj = ET.Element("mujoco", model="delta_shaker_peer")
    ET.SubElement(mj, "compiler", angle="radian", autolimits="true")
    if servo_ki > 0:
        ext = ET.SubElement(ET.SubElement(mj, "extension"), "plugin", plugin="mujoco.pid")
        for i in range(3):
            inst = ET.SubElement(ext, "instance", name=f"pid{i+1}")
            for key, v in (("kp", servo_k), ("ki", servo_ki), ("kd", servo_c)):
                ET.SubElement(inst, "config", key=key, value=_f(v))
    opt = ET.SubElement(mj, "option", timestep=_f(dt), integrator=integrator, solver=solver,
                        iterations=str(iterations), tolerance=_f(tolerance),
                        gravity=_f([0, 0, -gravity_of(gravity)]), cone="pyramidal",
                        jacobian="dense")
    ET.SubElement(opt, "flag", contact="disable")
    tc = weld_timeconst if weld_timeconst is not None else 2.0 * dt
    default = ET.SubElement(mj, "default")
    ET.SubElement(default, "equality", solref=_f([tc, 1.0]), solimp="0.9999 0.99999 0.001 0.5 2")
    ET.SubElement(default, "joint", armature="0", limited="false")
    world = ET.SubElement(mj, "worldbody")

    def add_body(parent_el, link, parent_link, via_joint):
        pos = mach.home[link] - (mach.home[parent_link] if parent_link else 0)
        b = ET.SubElement(parent_el, "body", name=link, pos=_f(pos))
        inertial(b, link, pos)
        if link == r["base"] and on_feet:
            for a, ax in zip("xyz", np.eye(3)):
                ET.SubElement(b, "joint", name=f"base_t{a}", type="slide", pos=_f(P), axis=_f(ax))
            for a, ax in zip("xyz", np.eye(3)):
                ET.SubElement(b, "joint", name=f"base_r{a}", type="hinge", pos=_f(P), axis=_f(ax))
        if link in carriages:
            i = carriages[link]
            (kl, cl), (kr, cr, V) = mach.rail(i)
            for a, ax in zip("xy", np.eye(3)[:2]):
                ET.SubElement(b, "joint", name=f"rail{i+1}_t{a}", type="slide", pos="0 0 0",
                              axis=_f(ax), stiffness=_f(kl), damping=_f(cl))
            ET.SubElement(b, "joint", name=f"rail{i+1}_tz", type="slide", pos="0 0 0", axis="0 0 1")
            for n in range(3):
                ET.SubElement(b, "joint", name=f"rail{i+1}_r{n+1}", type="hinge", pos="0 0 0",
                              axis=_f(V[:, n]), stiffness=_f(kr[n]), damping=_f(cr[n]))
            info["chains"].append({"rail_k": [kl, kl] + list(kr), "rail_c": [cl, cl] + list(cr),
                                   "rail_axes": V.T.tolist(), "screw": list(mach.screw(i)),
                                   "link_unit": mach.link_unit(i).tolist()})
        elif via_joint is not None:
            j = mach.joints[via_joint]
            if via_joint in outer_axes:
                outer_joint(b, via_joint, j["axis"])
            else:
                ET.SubElement(b, "joint", name=via_joint, type="hinge", pos="0 0 0",
                              axis=_f(j["axis"]))
        if link == r["platform"]:
            ET.SubElement(b, "site", name="tcp", pos="0 0 0", size="0.01")
            if payload_kg > 0:
                h = payload_com_m
                a_, b_, c_ = 0.5, 0.5, max(2 * h, 0.05)
                k = payload_kg / 12
                pb = ET.SubElement(b, "body", name="payload", pos=_f([0, 0, h]))
                ET.SubElement(pb, "inertial", pos="0 0 0", mass=_f(payload_kg),
                              diaginertia=_f([k * (b_ * b_ + c_ * c_), k * (a_ * a_ + c_ * c_),
                                              k * (a_ * a_ + b_ * b_)]))
        for jn in children.get(link, []):
            j = mach.joints[jn]
            if jn in closing_fixed:
                continue
            add_body(b, j["child"], link, None if j["type"] == "fixed" else jn)
        # The loop-closure revolutes: the closure's child (wedge) hangs from this cross.
        for cl in mach.closures.values():
            if cl["parent"] == link:
                w = cl["child"]
                wb = ET.SubElement(b, "body", name=w, pos=_f(mach.home[w] - mach.home[link]))
                inertial(wb, w, None)
                axis = np.array(cl["axis"], float)
                outer_joint(wb, cl["name"], axis / np.linalg.norm(axis))
        return b

    base_el = add_body(world, r["base"], None, None)
    for i in range(3):
        slider = mach.joints[mach.chain(i)[0]]
        origin = mach.home[slider["parent"]] + slider["origin"]
        # The twin's nut body (NUT_BODY_FRACTION of the reflected mass, no weight) on a guide
        # to the ground, z only.
        nb = ET.SubElement(world, "body", name=f"nut_{i+1}", pos=_f(origin), gravcomp="1")
        ET.SubElement(nb, "inertial", pos="0 0 0", mass=_f(NUT_BODY_FRACTION * m_nut),
                      diaginertia="1e-6 1e-6 1e-6")
        ET.SubElement(nb, "joint", name=f"nut{i+1}", type="slide", axis="0 0 1")
        # The rotor's inerter base -> nut: the armature of a slide relative to the base (its
        # kinetic energy b (v_nut - v_base)^2 / 2), held to the nut by a tendon equality.
        rb = ET.SubElement(base_el, "body", name=f"rotor_{i+1}",
                           pos=_f(origin - mach.home[r["base"]]), gravcomp="1")
        ET.SubElement(rb, "inertial", pos="0 0 0", mass="1e-9", diaginertia="1e-12 1e-12 1e-12")
        ET.SubElement(rb, "joint", name=f"rotor{i+1}", type="slide", axis="0 0 1",
                      armature=_f((1 - NUT_BODY_FRACTION) * m_nut))
    series = mach.feet_series() if on_feet else None
    if series is not None:
        # The feet's Maxwell branches, each an auxiliary coordinate z per eigenvector v of the
        # feet's stiffness over the base's six coordinates: a spring w_b lam (v.q - z) and a
        # damper w_b lam tau_b on z (exact: every foot's branch is w_b times its storage
        # stiffness, so the branches' generalised forces share one shape). The coordinate's
        # armature is its damper times 1 us: a time constant far below tau_b and 1/omega.
        Kf, names = feet_stiffness(mach, P)
        lam, V = np.linalg.eigh(Kf)
        info["feet_branches"] = []
        for b, (wb, tau) in enumerate(series[1]):
            for n in range(6):
                kz = wb * lam[n]
                c = kz * tau
                ab = ET.SubElement(world, "body", name=f"maxwell_{b}_{n}", pos="0 0 0")
                ET.SubElement(ab, "inertial", pos="0 0 0", mass="1e-9",
                              diaginertia="1e-12 1e-12 1e-12")
                ET.SubElement(ab, "joint", name=f"maxwell{b}_{n}", type="slide", axis="0 0 1",
                              damping=_f(c), armature=_f(c * 1e-6))
            info["feet_branches"].append({"stiffness_ratio": wb, "relaxation_time_s": tau})

    eq = ET.SubElement(mj, "equality")
    for cl in mach.closures.values():
        w = cl["child"]
        rel = mach.home[w] - mach.home[r["platform"]]
        ET.SubElement(eq, "weld", name=f"close_{w}", body1=r["platform"], body2=w,
                      relpose=_f(list(rel) + [1, 0, 0, 0]))
    for i in range(3):
        ET.SubElement(eq, "tendon", name=f"rotor_on_nut{i+1}", tendon1=f"nutrel{i+1}")

    def base_terms(p, axis):
        return base_point_terms(P, p, axis) if on_feet else []

    ten = ET.SubElement(mj, "tendon")

    def fixed(name, terms, k=0.0, c=0.0, fl=0.0):
        kw = dict(name=name, stiffness=_f(k), damping=_f(c), springlength="0")
        if fl > 0:
            kw["frictionloss"] = _f(fl)
        t = ET.SubElement(ten, "fixed", **kw)
        for jn, co in terms:
            ET.SubElement(t, "joint", joint=jn, coef=_f(co))

    if on_feet:
        scale = 1.0 if series is None else series[0]  # the equilibrium spring k_inf
        for n, (p, k, c) in enumerate(mach.feet()):
            for a in range(3):
                fixed(f"foot{n+1}_{'xyz'[a]}", base_terms(p, a), scale * k[a], c[a])
        if series is not None:
            for b, (wb, _) in enumerate(series[1]):
                for n in range(6):
                    terms = [(names[j], V[j, n]) for j in range(6) if abs(V[j, n]) > 1e-15]
                    fixed(f"maxwell{b}_{n}", terms + [(f"maxwell{b}_{n}", -1.0)], wb * lam[n])
    sp = mach.c["servo"]
    for i in range(3):
        slider = mach.joints[mach.chain(i)[0]]
        s = mach.home[slider["parent"]] + slider["origin"]
        k, c = mach.screw(i)
        # The nut's absolute z less the base's at the slider less the rotor's relative slide.
        fixed(f"nutrel{i+1}", [(f"nut{i+1}", 1.0), (f"rotor{i+1}", -1.0)]
              + [(jn, -co) for jn, co in base_terms(s, 2)])
        # The screw and the servo act on the nut's motion relative to the base (the rotor's
        # slide; equal to the nut's under the equality).
        fixed(f"screw{i+1}", [(f"rotor{i+1}", 1.0), (f"rail{i+1}_tz", -1.0)], k, c)
        servo_terms = [(f"rotor{i+1}", 1.0)]
        fixed(f"servo{i+1}", servo_terms, 0.0, 0.0,
              sp["coulomb_friction_n"] if friction else 0.0)
        if presliding and sp["presliding_range_m"] > 0 and sp["coulomb_friction_n"] > 0:
            fixed(f"nutfriction{i+1}", servo_terms,
                  sp["coulomb_friction_n"] / sp["presliding_range_m"], 0.0)
    # Controls: ctrl[0:3] the set-points q (the loop), ctrl[3:6] the feedforward force
    # c v_set + m a_set (the viscous friction on the feedforward's actuator, not fed forward).
    act = ET.SubElement(mj, "actuator")
    for i in range(3):
        if servo_ki > 0:
            ET.SubElement(act, "plugin", name=f"servo{i+1}", plugin="mujoco.pid",
                          instance=f"pid{i+1}", tendon=f"servo{i+1}", actdim="1")
        else:
            ET.SubElement(act, "general", name=f"servo{i+1}", tendon=f"servo{i+1}",
                          gaintype="fixed", gainprm=_f(servo_k), biastype="affine",
                          biasprm=_f([0, -servo_k, -servo_c]))
    for i in range(3):
        ET.SubElement(act, "general", name=f"feedforward{i+1}", tendon=f"servo{i+1}",
                      gaintype="fixed", gainprm="1", biastype="affine",
                      biasprm=_f([0, 0, -c_visc]))
    sen = ET.SubElement(mj, "sensor")
    ET.SubElement(sen, "framepos", name="tcp_pos", objtype="site", objname="tcp")
    ET.indent(mj)
    info.update(base=base, cardan_friction=cardan_friction, payload_kg=payload_kg,
                gravity=gravity, dt=dt, integrator=integrator, solver=solver,
                iterations=iterations, tolerance=tolerance, friction=friction,
                weld_solref=[tc, 1.0])
    return ET.tostring(mj, encoding="unicode"), info
