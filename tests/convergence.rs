//! The default physics is converged: sidewinding's speed does not move when
//! the solver's substeps or its Gauss–Seidel sweeps double, lateral
//! undulation's (anisotropic friction) when the step shrinks, and the joints
//! track their commands.

use std::path::Path;

use serpens::physics::MetricsSummary;
use serpens::scene::Scene;
use serpens::sim::Simulation;

const SECONDS: f64 = 16.0;

/// Sidewinding with these fields added to its body.
fn sidewinding(body_fields: &str) -> Scene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/sidewinding.ron");
    let text = std::fs::read_to_string(path)
        .unwrap()
        .replace("    body: (\n", &format!("    body: ({body_fields}\n"));
    Scene::parse(&text, "sidewinding.ron").unwrap()
}

fn metrics(scene: &Scene) -> MetricsSummary {
    let mut sim = Simulation::new(scene).unwrap();
    while sim.time() < SECONDS - 1e-9 {
        sim.step().unwrap();
    }
    sim.metrics(scene.body().length(), scene.network().units[0].frequency).unwrap()
}

#[test]
fn the_default_sidewinding_speed_holds_when_substeps_or_sweeps_double() {
    let default = sidewinding("");
    assert_eq!((default.body().solver_iterations, default.body().pgs_iterations), (1, 4));
    let base = metrics(&default).speed;
    for doubled in ["solver_iterations: 2,", "pgs_iterations: 8,"] {
        let speed = metrics(&sidewinding(doubled)).speed;
        let change = (speed - base).abs() / base;
        assert!(change < 0.03, "{doubled} moves the speed by {:.1} % ({base} → {speed} m/s)", 100.0 * change);
    }
}

#[test]
fn the_default_joints_track_their_commands_on_sidewinding() {
    let m = metrics(&sidewinding(""));
    let worst = m.tracking_rms.iter().copied().fold(0.0, f64::max);
    assert!(worst < 0.05, "worst tracking RMS {worst} rad: {:?}", m.tracking_rms);
}

#[test]
fn impulse_joints_are_selectable_and_track_worse() {
    let impulse = metrics(&sidewinding("joints: Impulse,"));
    let multibody = metrics(&sidewinding(""));
    let worst = |m: &MetricsSummary| m.tracking_rms.iter().copied().fold(0.0, f64::max);
    assert!(worst(&impulse) > 2.0 * worst(&multibody), "{} vs {}", worst(&impulse), worst(&multibody));
}

/// Lateral undulation glides on anisotropic friction, an elliptic Coulomb
/// cone in the contact solver: its speed does not depend on the step (it
/// moved by 7.8 % from `dt` to `dt/4` while the law was an external force
/// capped at `m|v|/dt`).
#[test]
fn lateral_undulation_keeps_its_speed_when_the_step_shrinks() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/lateral_undulation.ron");
    let text = std::fs::read_to_string(path).unwrap();
    let at = |divisor: f64| {
        let dt = 1.0 / (240.0 * divisor);
        let text = text.replace("dt: 0.004166666666666667", &format!("dt: {dt}"));
        metrics(&Scene::parse(&text, "lateral_undulation.ron").unwrap()).speed
    };
    let (default, quarter) = (at(1.0), at(4.0));
    let change = (quarter / default - 1.0).abs();
    assert!(change < 0.02, "dt/4 moves the speed by {:.1} % ({default} → {quarter} m/s)", 100.0 * change);
}
