#![doc = include_str!("../README.md")]

pub mod clock;
pub mod command;
pub mod fault;
pub mod schedule;

pub use clock::{Sampler, SimClock};
pub use command::{CommandLayout, GaitFrequency, MotorCommand};
pub use fault::{Fault, Halted, announce_fault, running};
pub use schedule::{
    SimSchedule, SimSchedulePlugin, SimSystems, advance_clock, in_sim_schedule, register_message, sim_dt,
};

/// The step's types, for plugins and apps.
pub mod prelude {
    pub use crate::{
        CommandLayout, Fault, GaitFrequency, Halted, MotorCommand, Sampler, SimClock, SimSchedule,
        SimSchedulePlugin, SimSystems,
    };
}
