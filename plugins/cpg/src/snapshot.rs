//! Reading a network's state out of the world, unit by unit.

use bevy_ecs::prelude::*;

use crate::components::*;

/// The state of one unit at one instant.
#[derive(Clone, Debug, PartialEq)]
pub struct UnitSnapshot {
    /// Unit name.
    pub name: String,
    /// Phase of the RGL neuron (rad, unwrapped).
    pub rhythm_phase: f64,
    /// Phases of the PGL neurons (rad, unwrapped), body order.
    pub pattern_phases: Vec<f64>,
    /// Motoneuron outputs `y` (rad).
    pub outputs: Vec<f64>,
    /// Masked joint commands `u` (rad).
    pub commands: Vec<f64>,
}

/// The state of a whole network at one instant.
#[derive(Clone, Debug, PartialEq)]
pub struct NetworkSnapshot {
    /// Network name.
    pub name: String,
    /// Units, in order.
    pub units: Vec<UnitSnapshot>,
}

impl NetworkSnapshot {
    /// Read the network rooted at `root`; `None` if it is not a network.
    ///
    /// ```
    /// use bevy_ecs::prelude::*;
    /// use serpens_cpg::prelude::*;
    ///
    /// let (mut world, mut schedule) = (World::new(), Schedule::default());
    /// CpgPlugin::new(1.0 / 240.0).add_to(&mut world, &mut schedule);
    /// let root = spawn_network(&mut world, &serpens_model::network::figure8()).unwrap();
    /// for _ in 0..(20 * 240) {
    ///     schedule.run(&mut world);
    /// }
    /// let s = NetworkSnapshot::read(&mut world, root).unwrap();
    /// // The paper's Figure 8: unit 2's RGL neuron leads unit 1's by π/4 once locked.
    /// let lead = s.units[1].rhythm_phase - s.units[0].rhythm_phase;
    /// assert!((lead - std::f64::consts::FRAC_PI_4).abs() < 1e-6);
    /// assert_eq!(s.units[0].commands.len(), 2, "one command per joint");
    /// ```
    pub fn read(world: &mut World, root: Entity) -> Option<Self> {
        let name = world.get::<CpgNetwork>(root)?.name.clone();
        let layout = world.get::<NetworkLayout>(root)?.clone();
        let phase = |e: Entity| world.get::<Phase>(e).map_or(f64::NAN, |p| p.0);
        let units = layout
            .units
            .iter()
            .map(|u| UnitSnapshot {
                name: u.name.clone(),
                rhythm_phase: phase(u.rhythm),
                pattern_phases: u.pattern.iter().map(|&e| phase(e)).collect(),
                outputs: u
                    .motoneurons
                    .iter()
                    .map(|&e| world.get::<MotoneuronState>(e).map_or(f64::NAN, |s| s.y))
                    .collect(),
                commands: u
                    .motoneurons
                    .iter()
                    .map(|&e| world.get::<MotorCommand>(e).map_or(f64::NAN, |c| c.position))
                    .collect(),
            })
            .collect();
        Some(Self { name, units })
    }
}
