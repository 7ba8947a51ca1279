//! The RON schema of a scene file: plain serde structs. Every optional field
//! has the paper's default; unknown fields are errors.

use serde::{Deserialize, Serialize};
use serpens_model::body::{FrictionSpec, JointModel, LinkSpec, MotorSpec};
use serpens_model::dmp::{DmpGains, DmpMode};
pub use serpens_model::feedback::PhaseSignal;
use serpens_model::mask::StartupMask;

/// A whole scene file.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    /// Name of the scene (default: the file stem).
    #[serde(default)]
    pub name: Option<String>,
    /// Step, duration, seed, physics.
    #[serde(default)]
    pub simulation: SimulationSettings,
    /// The functional units, in order. Required unless every entry of
    /// `robots` takes its robot from another `scene`.
    #[serde(default)]
    pub units: Vec<UnitSettings>,
    /// RGL couplings between units (default: consecutive units, `w` = 80, `ϕ` = 0).
    #[serde(default)]
    pub couplings: Option<Vec<CouplingSettings>>,
    /// Start-up mask `(steepness: κ, midpoint: μ)`. Default κ 10 1/s, μ 1 s.
    #[serde(default)]
    pub mask: StartupMask,
    /// The robot.
    #[serde(default)]
    pub body: BodySettings,
    /// Scheduled parameter transitions.
    #[serde(default)]
    pub transitions: Vec<TransitionSettings>,
    /// Feedback controllers closing the loop from the robot's sensors (needs physics).
    #[serde(default)]
    pub feedback: Vec<FeedbackSettings>,
    /// Transitions started where the robot's head enters a region of `media`
    /// (needs physics). Default: none.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub triggers: Vec<TriggerSettings>,
    /// Sensory phase modulation of PGL neurons from joint sensors (needs physics).
    #[serde(default)]
    pub phase_feedback: Vec<PhaseFeedbackSettings>,
    /// Several robots in one world, each with its own network. Default: one
    /// robot, this file's, at the origin heading +x.
    #[serde(default)]
    pub robots: Option<Vec<RobotSettings>>,
    /// The ground: its surface, obstacles and friction. Default: flat.
    #[serde(default)]
    pub ground: GroundSettings,
    /// Water, mud and friction patches, each in a region (the first region
    /// holding a point decides there; needs physics). Default: none.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub media: Vec<MediumSettings>,
    /// The course the terrain metrics measure progress along. Default: none.
    #[serde(default)]
    pub course: Option<CourseSettings>,
    /// Network parameters set for the whole run once the network is
    /// built, as a sweep's axis sets them (in order; a later one wins).
    /// Default: none.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub parameters: Vec<ParameterSettings>,
}

/// `(target: Unit("yaw", Amplitude), value: 0.7)`: a parameter and its value.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ParameterSettings {
    /// The parameter, as in a transition's `target`.
    pub target: NamedParameter,
    /// Its value for the whole run.
    pub value: f64,
}

/// `course: (direction: 1.5708, goal: 1.0)`: progress is measured along
/// `direction` from each robot's starting centre of mass, and the summary
/// says when it crossed the goal line `goal` metres ahead.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CourseSettings {
    /// Direction of progress (rad from +x, world frame).
    pub direction: f64,
    /// Distance of the goal line (m, > 0). Default: none.
    #[serde(default)]
    pub goal: Option<f64>,
}

/// `ground: (surface: …, obstacles: […], friction: …)`.
#[derive(Clone, Debug, Default, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct GroundSettings {
    /// Default `Flat`.
    #[serde(default)]
    pub surface: SurfaceSettings,
    /// Boxes, cylinders and peg arrays standing on `z = 0`.
    #[serde(default)]
    pub obstacles: Vec<ObstacleSettings>,
    /// Coulomb friction of the ground (the smaller of it and a link's acts).
    /// Default: none of its own (the links' decides).
    #[serde(default)]
    pub friction: Option<f64>,
}

/// The ground's surface.
#[derive(Clone, Debug, Default, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub enum SurfaceSettings {
    /// `Flat`: the plane z = 0.
    #[default]
    Flat,
    /// `Slope(angle: 0.1, direction: 0.0)`: rising at `angle` (rad) towards `direction` (rad from +x).
    Slope {
        /// Inclination (rad), `0 ≤ angle < 1.2`.
        angle: f64,
        /// Uphill direction (rad from +x). Default 0.
        #[serde(default)]
        direction: f64,
    },
    /// `Steps(height: 0.02, depth: 0.3, count: 5, start: 1.0)`: a flight of steps up, then a 2 m landing.
    Steps {
        /// Rise of each step (m).
        height: f64,
        /// Run of each step (m).
        depth: f64,
        /// How many.
        count: usize,
        /// Distance from the origin to the first step along `direction` (m). Default 1.
        #[serde(default = "default_steps_start")]
        start: f64,
        /// Climbing direction (rad from +x). Default 0.
        #[serde(default)]
        direction: f64,
        /// Width of the flight (m). Default 3.
        #[serde(default = "default_steps_width")]
        width: f64,
    },
    /// `Rough(seed: 1, amplitude: 0.02, wavelength: 0.4)`: seeded fractal noise.
    Rough {
        /// The same seed, the same ground.
        seed: u64,
        /// Peak height (m).
        amplitude: f64,
        /// Wavelength of the coarsest bumps (m).
        wavelength: f64,
        /// Extent `(x, y)` centred on the origin (m). Default (8, 8).
        #[serde(default = "default_rough_size")]
        size: (f64, f64),
        /// Grid spacing (m). Default 0.05.
        #[serde(default = "default_cell")]
        cell: f64,
    },
    /// `Heights(file: "ground.csv", cell: 0.05)`: a grid of heights from a
    /// file relative to this scene, centred on the origin, each height
    /// times `scale`: a CSV (m; row 0 at the lowest y) or a grayscale PNG
    /// (`.png`; seen from above, black 0, white `scale` m).
    Heights {
        /// The CSV (one row of the grid per line, comma-separated) or PNG file.
        file: String,
        /// Grid spacing (m).
        cell: f64,
        /// Factor on every height. Default 1.
        #[serde(default = "default_height_scale")]
        scale: f64,
    },
}

fn default_steps_start() -> f64 {
    1.0
}
fn default_steps_width() -> f64 {
    3.0
}
fn default_rough_size() -> (f64, f64) {
    (8.0, 8.0)
}
fn default_cell() -> f64 {
    0.05
}
fn default_height_scale() -> f64 {
    1.0
}

/// One obstacle, or an array of pegs.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub enum ObstacleSettings {
    /// `Box(center: (1.0, 0.0), size: (0.1, 0.4, 0.05), yaw: 0.0)`: base centre, length × width × height.
    Box {
        /// Base centre `(x, y)` (m).
        center: (f64, f64),
        /// Length (x), width (y), height (m).
        size: (f64, f64, f64),
        /// Rotation about z (rad). Default 0.
        #[serde(default)]
        yaw: f64,
        /// Its Coulomb friction. Default: the ground's.
        #[serde(default)]
        friction: Option<f64>,
    },
    /// `Cylinder(center: (1.0, 0.3), radius: 0.02, height: 0.1)`: a vertical peg.
    Cylinder {
        /// Base centre `(x, y)` (m).
        center: (f64, f64),
        /// Radius (m).
        radius: f64,
        /// Height (m).
        height: f64,
        /// Its Coulomb friction. Default: the ground's.
        #[serde(default)]
        friction: Option<f64>,
    },
    /// `Pegs(origin: (0.5, -1.0), rows: 5, columns: 8, spacing: 0.25, radius: 0.02, height: 0.1)`.
    Pegs {
        /// The first peg's base centre `(x, y)` (m); rows go along y, columns along x.
        origin: (f64, f64),
        /// Pegs along y.
        rows: usize,
        /// Pegs along x.
        columns: usize,
        /// Distance between neighbours (m).
        spacing: f64,
        /// Radius (m).
        radius: f64,
        /// Height (m).
        height: f64,
        /// Every peg's Coulomb friction. Default: the ground's.
        #[serde(default)]
        friction: Option<f64>,
    },
}

/// `(region: Below(level: 0.3), medium: Water())`: a medium and where it is.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct MediumSettings {
    /// Where.
    pub region: RegionSettings,
    /// What.
    pub medium: MediumKindSettings,
}

/// `(when: HeadEnters(0), transitions: [(target: …, to: …, start: 0.0, duration: 2.0)])`:
/// transitions started, once, when the robot's head link's centre enters a
/// region of `media`; each transition's `start` counts from then (s).
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct TriggerSettings {
    /// What fires it.
    pub when: TriggerCondition,
    /// What then moves.
    pub transitions: Vec<TransitionSettings>,
}

/// What fires a trigger.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(deny_unknown_fields)]
pub enum TriggerCondition {
    /// `HeadEnters(0)`: the head link's centre enters the region of `media[0]`.
    HeadEnters(usize),
}

/// A region of space.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub enum RegionSettings {
    /// `Everywhere`: all of space (deep water; what MuJoCo's fluid model fills).
    Everywhere,
    /// `Below(level: 0.3)`: the half-space under `z = level` (m).
    Below {
        /// Its top (m).
        level: f64,
    },
    /// `Box(min: (0.0, -1.0, 0.0), max: (1.0, 1.0, 0.02))`: corners of an axis-aligned box (m).
    Box {
        /// Lowest corner (m).
        min: (f64, f64, f64),
        /// Highest corner (m).
        max: (f64, f64, f64),
    },
}

/// A medium (see `serpens_model::media` for the force laws).
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub enum MediumKindSettings {
    /// `Water(density: 1000.0, drag: (1.0, 1.0, 1.0), viscosity: 0.001, current: (0.0, 0.0, 0.0))`,
    /// every field optional (these are the defaults).
    Water {
        /// `ρ` (kg/m³).
        #[serde(default = "water_density")]
        density: f64,
        /// Quadratic drag coefficients along the link's x, y, z.
        #[serde(default = "unit_drag")]
        drag: (f64, f64, f64),
        /// Dynamic viscosity (Pa·s).
        #[serde(default = "water_viscosity")]
        viscosity: f64,
        /// Uniform velocity of the water (m/s, world frame).
        #[serde(default)]
        current: (f64, f64, f64),
    },
    /// `Mud(resistance: (1e4, 3e4, 3e4), sinkage: 1e4, creep_speed: 0.02)`: resistive
    /// force theory, every field optional (these are the defaults).
    Mud {
        /// Stress per metre of depth for motion along the link's x, y, z (N/m³).
        #[serde(default = "mud_resistance")]
        resistance: (f64, f64, f64),
        /// Sinkage modulus: pressure per metre of depth (N/m³).
        #[serde(default = "mud_sinkage")]
        sinkage: f64,
        /// Below this speed the stress grows linearly from zero (m/s).
        #[serde(default = "mud_creep_speed")]
        creep_speed: f64,
    },
    /// `Friction(coefficient: 0.05)`: the ground's Coulomb friction in the region;
    /// `Friction(coefficient: 0.1, across: 0.4)`: along and across each link.
    Friction {
        /// Along the link (and across it, unless `across` is given).
        coefficient: f64,
        /// Across the link. Default: `coefficient`.
        #[serde(default)]
        across: Option<f64>,
    },
}

fn water_density() -> f64 {
    serpens_model::media::Water::default().density
}
fn unit_drag() -> (f64, f64, f64) {
    let [x, y, z] = serpens_model::media::Water::default().drag;
    (x, y, z)
}
fn water_viscosity() -> f64 {
    serpens_model::media::Water::default().viscosity
}
fn mud_resistance() -> (f64, f64, f64) {
    let [x, y, z] = serpens_model::media::Mud::default().resistance;
    (x, y, z)
}
fn mud_sinkage() -> f64 {
    serpens_model::media::Mud::default().sinkage
}
fn mud_creep_speed() -> f64 {
    serpens_model::media::Mud::default().creep_speed
}

/// `robots: [(…)]`: one robot of a world with several.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RobotSettings {
    /// Unique name: prefixes its CSV columns, telemetry paths and summary.
    pub name: String,
    /// Where its head starts `(x, y)` (m). Default `(0, 0)`.
    #[serde(default)]
    pub origin: (f64, f64),
    /// Direction its head points (rad from +x). Default 0.
    #[serde(default)]
    pub heading: f64,
    /// A scene file (relative to this one) whose robot this is: its units,
    /// couplings, mask, body, transitions and feedback; its `simulation`
    /// settings are this file's. Default: this file's own robot.
    #[serde(default)]
    pub scene: Option<String>,
}

/// `phase_feedback: [(…)]`: adds `σ·F̄·cos θ` to the `θ̇` of each PGL neuron
/// of some units, `F̄` a low-pass of its joint's sensor signal.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PhaseFeedbackSettings {
    /// Name for telemetry (default `phase<i>`); unique among all feedback.
    #[serde(default)]
    pub name: Option<String>,
    /// `JointTorque` (N·m) or `GroundContact` (normal force on the link behind the joint, N).
    pub signal: PhaseSignal,
    /// Units whose PGL neurons it modulates. Default: every unit.
    #[serde(default)]
    pub units: Option<Vec<String>>,
    /// Gain `σ` (rad/s per N·m, or per N).
    pub sigma: f64,
    /// Time constant of the signal's low-pass (s). Default 0.05.
    #[serde(default = "fifty_milliseconds")]
    pub time_constant: f64,
    /// When it starts (s). Default 0.
    #[serde(default)]
    pub start: f64,
}

fn fifty_milliseconds() -> f64 {
    0.05
}

/// `feedback: [(…)]`: a PI controller moving one parameter from a sensor signal.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct FeedbackSettings {
    /// Name for telemetry (default `feedback<i>`).
    #[serde(default)]
    pub name: Option<String>,
    /// What it measures.
    pub signal: SignalSettings,
    /// The parameter it moves, named like a transition's target.
    pub output: NamedParameter,
    /// Proportional gain (parameter units per rad of error).
    pub kp: f64,
    /// Integral gain (per rad·s). Default 0.
    #[serde(default)]
    pub ki: f64,
    /// Lowest correction, added to the parameter's scene value.
    pub min: f64,
    /// Highest correction.
    pub max: f64,
    /// Largest change of the correction per second. Default: unlimited.
    #[serde(default)]
    pub max_rate: Option<f64>,
    /// Time between updates (s); each moves the parameter over one period. Default 1.
    #[serde(default = "one_second")]
    pub period: f64,
    /// When control starts (s). Default 0 (it waits for one gait cycle of sensing).
    #[serde(default)]
    pub start: f64,
}

fn one_second() -> f64 {
    1.0
}

/// What a feedback controller measures.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq)]
pub enum SignalSettings {
    /// Hold the heading the robot has when control starts.
    HoldHeading,
    /// Hold this heading (rad, world frame).
    Heading(f64),
    /// Steer the course at this point `(x, y)` (m).
    Target(f64, f64),
}

/// `simulation: (…)`.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct SimulationSettings {
    /// Fixed step (s). Default 1/240.
    pub dt: f64,
    /// Simulated time (s). Default 20.
    pub duration: f64,
    /// Seed of everything random (initial phases). Default 0.
    pub seed: u64,
    /// Simulate the robot's physics. Default `true`.
    pub physics: bool,
    /// Initial phases of every interneuron. Default `Zero`.
    pub initial_phases: InitialPhases,
    /// Whether robots collide with each other (with `robots`). Default `true`.
    pub robot_collisions: bool,
}

impl Default for SimulationSettings {
    fn default() -> Self {
        Self {
            dt: 1.0 / 240.0,
            duration: 20.0,
            seed: 0,
            physics: true,
            initial_phases: InitialPhases::Zero,
            robot_collisions: true,
        }
    }
}

/// How interneurons start.
#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq, Eq)]
pub enum InitialPhases {
    /// Every phase 0 (the paper's start).
    #[default]
    Zero,
    /// Uniform in `[0, 2π)`, drawn from `simulation.seed`.
    Random,
}

/// Axis of a unit's joints.
#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq)]
pub enum JointAxis {
    /// The link's lateral axis: the joint bends the body up and down.
    Pitch,
    /// The vertical axis at rest: the joint bends the body sideways.
    #[default]
    Yaw,
    /// Any axis in the link frame (x along the body, z up); normalised.
    Vector(f64, f64, f64),
}

/// One functional unit, `units: [(…), …]`.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct UnitSettings {
    /// Unique name, used by `body.order`, couplings and transitions.
    pub name: String,
    /// Joint axis. Default `Yaw`.
    #[serde(default)]
    pub axis: JointAxis,
    /// Number of joints (PGL neurons, motoneurons) of the unit.
    pub joints: usize,
    /// Intrinsic frequency `f` (Hz) of the unit's RGL and PGL neurons. Default 0.3.
    #[serde(default = "default_frequency")]
    pub frequency: f64,
    /// Weight `w` of the PGL chain. Default 80.
    #[serde(default = "default_weight")]
    pub weight: f64,
    /// Weight `w_RP` of the RGL → first-PGL drive. Default: `weight`.
    #[serde(default)]
    pub drive_weight: Option<f64>,
    /// Phase bias `ϕ_RP` of the drive (rad). Default 0.
    #[serde(default)]
    pub drive_phase_bias: f64,
    /// Intragroup lag `Δ` (rad): joint k+1 lags joint k by `Δ`. Default 0.
    #[serde(default)]
    pub lag: Option<f64>,
    /// Amplitude `A` of `y_des = A sin θ + γ` (rad). Default 0.
    #[serde(default)]
    pub amplitude: Option<f64>,
    /// Offset `γ` (rad). Default 0.
    #[serde(default)]
    pub offset: Option<f64>,
    /// Further harmonics of `y_des`.
    #[serde(default)]
    pub harmonics: Vec<HarmonicSettings>,
    /// Body shape instead of `amplitude`, `lag`, `offset`: the serpenoid
    /// `θ(s) = a cos(b s) + c s` discretised over this unit's joints.
    #[serde(default)]
    pub shape: Option<SerpenoidSettings>,
    /// Motoneuron `(tau: τ, alpha: α, mode: Tracking | Filter)`. Default τ 1 s, α 8, Tracking.
    #[serde(default)]
    pub motoneuron: DmpGains,
    /// Initial phase of the RGL neuron (rad); overrides `simulation.initial_phases`.
    #[serde(default)]
    pub initial_phase: Option<f64>,
    /// Per-joint overrides, keyed by joint index within the unit.
    #[serde(default)]
    pub overrides: std::collections::BTreeMap<usize, JointOverride>,
}

fn default_frequency() -> f64 {
    serpens_model::network::DEFAULT_FREQUENCY
}

fn default_weight() -> f64 {
    serpens_model::network::DEFAULT_WEIGHT
}

/// `(order: m, sin: a_m, cos: b_m)`.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct HarmonicSettings {
    /// `m ≥ 1`.
    pub order: u32,
    /// `a_m` (rad).
    #[serde(default)]
    pub sin: f64,
    /// `b_m` (rad).
    #[serde(default)]
    pub cos: f64,
}

/// `shape: (a: …, b: …, c: …)`.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SerpenoidSettings {
    /// Winding angle `a` (rad).
    pub a: f64,
    /// `b = 2πK` (rad) for `K` waves on the unit.
    pub b: f64,
    /// Offset curvature `c` (rad). Default 0.
    #[serde(default)]
    pub c: f64,
}

/// Settings of one joint that differ from its unit's.
#[derive(Clone, Debug, Default, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct JointOverride {
    /// Amplitude `A` (rad).
    #[serde(default)]
    pub amplitude: Option<f64>,
    /// Offset `γ` (rad).
    #[serde(default)]
    pub offset: Option<f64>,
    /// Harmonics (replace the unit's).
    #[serde(default)]
    pub harmonics: Option<Vec<HarmonicSettings>>,
    /// PGL intrinsic frequency (Hz).
    #[serde(default)]
    pub frequency: Option<f64>,
    /// Motoneuron settings; the fields left out are the unit's.
    #[serde(default)]
    pub motoneuron: Option<MotoneuronOverride>,
    /// Initial phase of the PGL neuron (rad).
    #[serde(default)]
    pub initial_phase: Option<f64>,
    /// `w_P` of the pair this joint forms with the previous one (joint ≥ 1).
    #[serde(default)]
    pub weight: Option<f64>,
    /// `Δ` of that pair (rad): this joint lags the previous one by `Δ` (joint ≥ 1).
    #[serde(default)]
    pub lag: Option<f64>,
    /// Initial motoneuron output `y(0)` (rad). Default 0.
    #[serde(default)]
    pub initial_y: Option<f64>,
    /// Initial motoneuron state `z(0) = τ·ẏ(0)` (rad). Default 0.
    #[serde(default)]
    pub initial_z: Option<f64>,
}

/// `motoneuron: (tau: …, alpha: …, mode: …)` of one joint: each field left out
/// is its unit's.
#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct MotoneuronOverride {
    /// `τ` (s).
    #[serde(default)]
    pub tau: Option<f64>,
    /// `α`.
    #[serde(default)]
    pub alpha: Option<f64>,
    /// `Tracking` or `Filter`.
    #[serde(default)]
    pub mode: Option<DmpMode>,
}

impl MotoneuronOverride {
    /// The unit's gains with this override's fields in place.
    pub fn over(&self, unit: DmpGains) -> DmpGains {
        DmpGains {
            tau: self.tau.unwrap_or(unit.tau),
            alpha: self.alpha.unwrap_or(unit.alpha),
            mode: self.mode.unwrap_or(unit.mode),
        }
    }
}

/// `(between: ("a", "b"), weight: …, phase_bias: …)`: at lock `b` leads `a`
/// by `phase_bias`.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CouplingSettings {
    /// The two units.
    pub between: (String, String),
    /// `w_ab = w_ba`. Default 80.
    #[serde(default = "default_weight")]
    pub weight: f64,
    /// `ϕ_ab = −ϕ_ba` (rad). Default 0.
    #[serde(default)]
    pub phase_bias: f64,
}

/// `body: (…)`: the robot the motoneurons drive.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct BodySettings {
    /// Unit of each joint from head to tail, e.g. `["pitch", "yaw", …]`.
    /// Default: the units' joints interleaved round-robin.
    pub order: Option<Vec<String>>,
    /// Every link's box and mass. Default 0.07 × 0.05 × 0.05 m, 0.15 kg.
    pub link: LinkSpec,
    /// Position motors of every joint. Default k 30 N·m/rad, d 1 N·m·s/rad, 3 N·m.
    pub motor: MotorSpec,
    /// Joint range `±limit` (rad). Default π/2.
    pub joint_limit: f64,
    /// Ground contact. Default isotropic 0.8.
    pub friction: FrictionSpec,
    /// `Multibody` (default) or `Impulse` joints.
    pub joints: JointModel,
    /// Physics solver iterations (substeps) per step (1 to 64). Default 1 for
    /// `Multibody`, 4 for `Impulse`.
    pub solver_iterations: Option<usize>,
    /// Gauss–Seidel sweeps over the constraints per substep (1 to 64).
    /// Default 4 for `Multibody`, 1 for `Impulse`.
    pub pgs_iterations: Option<usize>,
    /// Series-elastic joints: a spring and damper between motor and link,
    /// for every joint, a unit's or one joint; a later entry replaces an
    /// earlier one's for the joints both name. Default: none (rigid drives).
    pub series_elastic: Vec<SeriesElasticSettings>,
}

/// `(unit: "yaw", joint: 2, stiffness: 4.0, damping: 0.05)`: the joints it
/// names get the spring `k_s` (N·m/rad) and damper `d_s` (N·m·s/rad)
/// between motor and link. Without `unit`, every joint; without `joint`,
/// every joint of the unit.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SeriesElasticSettings {
    /// The unit whose joints it sets. Default: every unit.
    #[serde(default)]
    pub unit: Option<String>,
    /// One joint of that unit (body order). Default: all of them.
    #[serde(default)]
    pub joint: Option<usize>,
    /// Spring `k_s` (N·m/rad, > 0).
    pub stiffness: f64,
    /// Damper `d_s` (N·m·s/rad, ≥ 0). Default 0.
    #[serde(default)]
    pub damping: f64,
}

impl Default for BodySettings {
    fn default() -> Self {
        Self {
            order: None,
            link: LinkSpec::default(),
            motor: MotorSpec::default(),
            joint_limit: std::f64::consts::FRAC_PI_2,
            friction: FrictionSpec::default(),
            joints: JointModel::default(),
            solver_iterations: None,
            pgs_iterations: None,
            series_elastic: Vec::new(),
        }
    }
}

/// What a transition moves: a parameter named by its units' names.
pub use serpens_model::parameter::NamedParameter;

/// Shape of a transition.
#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq, Eq)]
pub enum ShapeSettings {
    /// The paper's sigmoid, midpoint `D/2`, steepness `12/D` unless set.
    #[default]
    Sigmoid,
    /// `6s⁵ − 15s⁴ + 10s³`.
    Smootherstep,
    /// A jump at `start`.
    Step,
}

/// `(target: …, to: …, start: …, duration: …, shape: …)`.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct TransitionSettings {
    /// What moves.
    pub target: NamedParameter,
    /// Target value.
    pub to: f64,
    /// `t1` (s).
    pub start: f64,
    /// `D` (s).
    pub duration: f64,
    /// Default `Sigmoid`.
    #[serde(default)]
    pub shape: ShapeSettings,
    /// Sigmoid steepness `a` (1/s). Default `12/D`.
    #[serde(default)]
    pub steepness: Option<f64>,
}
