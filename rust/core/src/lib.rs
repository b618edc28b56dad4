//! Closed-loop simulation of D. J. Lee's passivity-based switching controller for the posture
//! stabilization of a wheeled mobile robot: plant (1)-(2), control law (6), the supervisor of
//! Theorem 1, fixed-step RK4, and a batch runner over many robots. No Python here.

pub mod actuator;
pub mod balance;
pub mod baseline;
pub mod batch;
pub mod bounds;
pub mod claims;
pub mod columns;
pub mod control;
pub mod controller;
pub mod drive;
pub mod error;
pub mod events;
pub mod integrator;
pub mod model;
pub mod params;
pub mod potential;
pub mod real;
pub mod rotating;
pub mod run;
pub mod sensor;
pub mod sphere_world;
pub mod stability;
pub mod status;
pub mod subnormal;
pub mod supervisor;
pub mod team;

pub use batch::{BatchOutput, Kernel, run_batch, run_batch_with, run_columns, validate_columns};
pub use columns::{COLUMNS, Column, Level, Rule, TEAM_COLUMNS, TeamColumn};
pub use error::Error;
pub use params::{Controller, Robot, Settings, Switching, robots_from_columns};
pub use run::{Outcome, RobotRun, Sample, Status, SwitchRecord, run_robot};
pub use supervisor::SupervisorKind;
