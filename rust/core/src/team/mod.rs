//! Teams of robots (Sec. V): coordination under the control (16) with a centralized supervisor.
//!
//! A team of n >= 2 robots, each with its own plant (2), is driven to (p_e, theta_e) -> 0, where
//! p_e and theta_e are the differences of consecutive robots. The switching idea of Theorem 1 is
//! carried to p_e space: the supervisor flips the team's shared sigma when the team is slow, near
//! T_sigma, and outside the level set of phi_bar_v (or sigma != 1). docs/team.md is the contract.

pub mod batch;
pub mod bounds;
pub mod control;
pub mod pack;
pub mod params;
pub mod potentials;
pub mod run;

pub use crate::columns::TEAM_COLUMNS;
pub use batch::{run_team, run_teams, run_teams_with};
pub use params::{Team, teams_from_columns};
pub use potentials::{Graph, Potentials};
pub use run::{TeamOutcome, TeamRun, TeamSample, TeamSwitch};
