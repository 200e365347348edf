use deltatwin::body::foot_ankle::sensitivity::*;
use deltatwin::body::foot_ankle::*;
#[test]
fn scratch() {
    let f = FootAnkleFile::builtin();
    for set in ["table25", "table27"] {
        for geo in [GeometricStiffness::Neglected, GeometricStiffness::Included] {
            for conv in RelativeAngleConvention::ALL {
                let opts = ModelOptions {
                    convention: conv,
                    geometric_stiffness: geo,
                    insole: None,
                };
                let el = f.set(set, "t").unwrap();
                let m = match FootAnkleModel::new(&f.config(), &el, opts) {
                    Ok(m) => m,
                    Err(e) => {
                        eprintln!("{e}");
                        continue;
                    }
                };
                let pk = apparent_mass_peak(&m, 0.5, 30.0).unwrap();
                let am0 = m.frf(0.01).unwrap().apparent_mass;
                let r =
                    monte_carlo(&f.config(), &el, opts, &MonteCarloSettings::default()).unwrap();
                eprintln!(
                    "{set} {geo:?} {conv:?}: peak {:.2} Hz {:.3} am(0.01)={:.5} | T mod {:.1}±{:.1} ph {:.1}±{:.1} | AM mod {:.1}±{:.1} ph {:.1}±{:.1}",
                    pk.0,
                    pk.1,
                    am0.norm(),
                    r.t_modulus.mean,
                    r.t_modulus.sd,
                    r.t_phase.mean,
                    r.t_phase.sd,
                    r.am_modulus.mean,
                    r.am_modulus.sd,
                    r.am_phase.mean,
                    r.am_phase.sd
                );
            }
        }
    }
}
