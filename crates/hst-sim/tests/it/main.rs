//! The integration tests of hst-sim: one binary, a module per concern.

mod closed_loop;
mod controller_guarantees;
mod driving;
mod driving_cycles;
mod faults;
mod limits;
mod measured_data;
mod two_line;
mod working_load;
