//! Feedback through the top end (docs/model.md section 8): the chain as a plant whose
//! input is the robot's motion of the top ([`plant`]), its slow part ([`reduction`]), how
//! well the top reaches each mode ([`controllability`]), the loop's sampling and delay
//! ([`sampled`]), the controller ([`lqr`]), what the robot sees ([`sensing`]) and the
//! estimator ([`kalman`]), the loop connected ([`feedback`]) and checked over many
//! configurations ([`held_atlas`]), the plant along a moving run ([`run_plants`]), and the loop closed in the time-domain simulators
//! ([`closed_loop`]).

pub mod closed_loop;
pub mod controllability;
pub mod feedback;
pub mod held_atlas;
pub mod kalman;
pub mod lqr;
pub mod plant;
pub mod reduction;
pub mod run_plants;
pub mod sampled;
pub mod sensing;
