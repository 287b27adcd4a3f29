//! # collision-sim
//!
//! Pebble-pebble collisions on the jkr-contact engine and the contact-surface measurement of
//! Tatsuuma et al. 2025 (the paper's Sect. 2.2 and 4; `docs/collisions.md`):
//!
//! * [`scene`]: two copies of one pebble, the second randomly rotated, approaching along x;
//! * [`stopping`]: when a run is over (separated, or stuck and settled, or the step cap);
//! * [`measure`]: contact points, a = sqrt(2) a_g, r_p = sqrt(5/3) a_g, N_con and the Monte
//!   Carlo error 0.29/sqrt(N_con);
//! * [`outcome`]: stick / bounce / fragment from the contact graph's components;
//! * [`output`] and [`plot`]: summary.json, connections.csv, VTK snapshots and the Fig. 3 SVG;
//! * [`movie`] and [`strip`]: the ParaView movie (`--vtk-every-tc`) and the PNG preview strip;
//! * [`budget`]: where the impact energy went, from the energy ledger (summary.json).
//! * checkpoints in the run folder and resuming from them ([`CollisionRun::run_checkpointed`]).
//!
//! CGS units throughout, the unit in every name.
//!
//! ```no_run
//! use collision_sim::{CollisionParams, CollisionRun};
//! let pebble = aggregate_gen::Aggregate::read("pebble.json".as_ref()).unwrap();
//! let out = CollisionRun::new(&pebble, CollisionParams::new(200.0)).unwrap().run(|_| {}).unwrap();
//! println!("a/r_p = {}", out.result.measurements.a_over_rp);
//! collision_sim::write_outputs(&out, "runs/ice-200".as_ref(), &Default::default()).unwrap();
//! ```

pub mod budget;
mod checkpoint;
mod dynamics;
mod engine;
mod error;
pub mod guards;
pub mod measure;
pub mod movie;
pub mod outcome;
pub mod output;
pub mod plot;
mod recorder;
mod run;
pub mod scene;
pub mod stopping;
pub mod strip;

pub use budget::EnergyBudget;
pub use checkpoint::{
    checkpoint_path, remove_checkpoint, CheckpointOptions, CHECKPOINT_FILE,
    CHECKPOINT_FORMAT_VERSION,
};
pub use error::{CollisionError, Result};
pub use measure::{ContactPoint, Measurements};
pub use movie::MovieOptions;
pub use outcome::Outcome;
pub use output::{finished_run, write_outputs, OutputOptions};
pub use recorder::Recording;
pub use run::{
    code_version, CollisionOutput, CollisionParams, CollisionResult, CollisionRun,
    ConnectionSample, Progress, RunInputs, Snapshots,
};
pub use stopping::{StopReason, StopRule};
