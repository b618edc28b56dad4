//! The core's tests, in one binary: each module below was its own test binary, and every binary
//! re-instantiated and linked the generic kernels in release mode (21 binaries took about 35 of
//! CI's minutes to build). One module per fact tested, named after it.

mod common;
mod team_common;

mod batch;
mod bound15;
mod energy;
mod energy_balance;
mod events;
mod passivity;
mod proposition1;
mod rk4_order;
mod robustness;
mod rotating;
mod run_path;
mod sphere_world;
mod step_guard;
mod strict;
mod subnormals;
mod team_batch;
mod team_potentials;
mod team_proposition1;
mod team_validation;
mod theorem1;
mod validation;
