//! `CpgPlugin` as a `bevy_app::Plugin`: one `App::update` is one step.

use bevy_app::App;
use serpens_cpg::prelude::*;
use serpens_model::network::figure8;

#[test]
fn the_plugin_steps_the_cpg_inside_an_app() {
    let mut app = App::new();
    app.add_plugins(CpgPlugin::new(1.0 / 240.0));
    let root = spawn_network(app.world_mut(), &figure8()).unwrap();
    for _ in 0..(10 * 240) {
        app.update();
    }
    assert_eq!(app.world().resource::<SimClock>().steps(), 2400);
    let s = NetworkSnapshot::read(app.world_mut(), root).unwrap();
    assert!((s.units[1].rhythm_phase - s.units[0].rhythm_phase - std::f64::consts::FRAC_PI_4).abs() < 1e-6);
}
