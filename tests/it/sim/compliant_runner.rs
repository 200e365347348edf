//! The compliant twin behind the scenario runner (`machine.overrides.rigid = false`): the
//! thesis's sine test with edge accelerometers (3.2.2a) shows the rocking the rigid machine
//! cannot have. Run: `cargo test --release --test it sim::compliant_runner -- --nocapture`.

use crate::common::deltatwin;
use std::path::Path;

fn run(scenario: &str, out: &Path) {
    let o = deltatwin()
        .args([
            "run",
            scenario,
            "--duration-scale",
            "0.1",
            "--quiet",
            "--out",
        ])
        .arg(out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

fn rows(path: &Path) -> Vec<Vec<String>> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect()
}

/// Thesis 3.2.2a: under horizontal drive the vertical accelerometers on opposite edges are
/// more than 150° apart (mean 150°, sd 46°): the platform rocks. The compliant twin rocks in
/// phase opposition (|Δφ| > 150° at every frequency). The platform centre's RMS, uncompensated,
/// is printed, not asserted: it is validation (README held-out table), and with the cardans'
/// LuGre damping it holds the harmonics of the sliding cardans as well as the drive's line
/// (1.140 at 5 Hz, 1.027 at 20 Hz; with the viscous law 0.999 / 0.965).
#[test]
#[ignore = "long check (~42 s on the 2-core machine): cargo test --release --test it -- --ignored"]
fn compliant_twin_rocks_under_horizontal_sines() {
    let dir = tempfile::tempdir().unwrap();
    run("scenarios/whatif/sine_edges_x_compliant.toml", dir.path());
    let phases = rows(&dir.path().join("rocking_phase.csv"));
    let mut seen = 0;
    for r in &phases {
        if r[2] == "Z_x+ vs Z_x-" {
            let deg: f64 = r[3].parse().unwrap();
            println!(
                "compliant twin, x drive {} Hz: Z_x+ vs Z_x- {deg:.1}°",
                r[1]
            );
            assert!(deg.abs() > 150.0, "{r:?}");
            seen += 1;
        }
    }
    assert_eq!(seen, 4, "{phases:?}");
    let edges = rows(&dir.path().join("edges.csv"));
    let rms = |f: &str| -> f64 {
        edges
            .iter()
            .find(|r| r[1].starts_with(f))
            .map(|r| r[4].parse().unwrap())
            .unwrap()
    };
    println!(
        "centre RMS (1 m/s² commanded): 5 Hz {:.3}, 20 Hz {:.3} m/s²",
        rms("5."),
        rms("20.")
    );
    // Bounded, not tuned: the drive's line is 1 m/s² and the harmonics of six 1 N·m frictions
    // cannot double it (a blow-up or a lost drive would).
    for f in ["5.", "20."] {
        assert!((0.8..1.5).contains(&rms(f)), "{f} Hz: {}", rms(f));
    }
}
