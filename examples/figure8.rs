//! The paper's Figure 8 network built in code: two functional units of two
//! joints, run for 20 s. Prints the locked phase differences and the final
//! outputs of every layer.
//!
//! ```text
//! cargo run --release --example figure8
//! ```

use std::f64::consts::{FRAC_PI_3, FRAC_PI_4, FRAC_PI_6};

use serpens::cli::Num;
use serpens::prelude::*;

fn main() {
    let unit = |name: &str, lag: f64, constant: f64| {
        UnitBuilder::new(name, 2)
            .frequency(0.3)
            .weight(80.0)
            .lag(lag)
            .gains(DmpGains { tau: 1.0, alpha: 8.0, mode: DmpMode::Tracking })
            .joint_desired(0, DesiredFunction::constant(constant))
            .joint_desired(1, DesiredFunction::sine(FRAC_PI_6, 0.0))
    };
    let spec = NetworkBuilder::new("figure8")
        .unit(unit("unit1", -FRAC_PI_4, FRAC_PI_4))
        .unit(unit("unit2", -FRAC_PI_3, FRAC_PI_3))
        .rhythm_coupling("unit1", "unit2", 80.0, FRAC_PI_4)
        .mask(StartupMask { steepness: 10.0, midpoint: 1.0 })
        .build()
        .expect("valid network");

    let dt = 1.0 / 240.0;
    let mut world = World::new();
    let mut schedule = Schedule::default();
    CpgPlugin::new(dt).add_to(&mut world, &mut schedule);
    let network = spawn_network(&mut world, &spec).expect("valid network");
    let steps = (20.0 / dt).round() as usize;
    for _ in 0..steps {
        schedule.run(&mut world);
    }
    if let Some(err) = &world.resource::<CpgFault>().0 {
        eprintln!("error: {err}");
        std::process::exit(1);
    }

    let t = world.resource::<SimClock>().time();
    let s = NetworkSnapshot::read(&mut world, network).expect("network exists");
    println!("Figure 8 network after {t:.3} s (RK4, dt = {dt:.6} s)\n");
    println!("locked phase differences (rad)          measured      expected");
    let row = |label: &str, measured: f64, expected: f64| {
        println!("  {label:<36} {:>10.6}    {:>10.6}", Num(measured), Num(expected));
    };
    row("θ_R2 − θ_R1", s.units[1].rhythm_phase - s.units[0].rhythm_phase, FRAC_PI_4);
    for (u, lead) in s.units.iter().zip([FRAC_PI_4, FRAC_PI_3]) {
        row(
            &format!("θ_P,{}[1] − θ_P,{}[0]", u.name, u.name),
            u.pattern_phases[1] - u.pattern_phases[0],
            lead,
        );
        row(&format!("θ_P,{}[0] − θ_R,{}", u.name, u.name), u.pattern_phases[0] - u.rhythm_phase, 0.0);
    }
    println!();
    println!("final outputs            ψ_R = sin θ_R   ψ_P = sin θ_P        y          u");
    for u in &s.units {
        for k in 0..u.outputs.len() {
            println!(
                "  {:<8} joint {k}      {:>10.6}      {:>10.6}   {:>10.6} {:>10.6}",
                u.name,
                Num(u.rhythm_phase.sin()),
                Num(u.pattern_phases[k].sin()),
                Num(u.outputs[k]),
                Num(u.commands[k])
            );
        }
    }
}
