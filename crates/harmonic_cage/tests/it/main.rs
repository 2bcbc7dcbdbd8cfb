//! The integration tests of `harmonic_cage`, one module per area, in one test binary (one link instead of one per file).

mod baked;
mod binding;
mod cage_validation;
mod cancel;
mod common;
mod containment;
mod convergence;
mod coordinates_properties;
mod errors;
mod exact_cases;
mod green;
mod labels;
mod mean_value;
mod motion;
mod multigrid;
mod pose_sequences;
mod prototype_table;
mod resolutions;
