//! Simulation of an LSMS crane in closed loop: the plants (analytic, the twin with wrap cables or
//! bead chains), the runner, the fault supervisor and the faults, the paper's test suite, the
//! validation of the analytic model against contact physics, the feasibility checks, and pick-and-place
//! missions.
pub mod bead_plant;
pub mod estimation;
pub mod faults;
pub mod feasibility;
pub mod mission;
pub mod profile;
pub mod reference;
pub mod report;
pub mod runner;
pub mod sensing;
pub mod spec;
pub mod stability;
pub mod step_study;
pub mod suite;
pub mod supervisor;
pub mod validate;
