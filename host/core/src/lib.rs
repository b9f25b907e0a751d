//! The slave side of model-mediated teleoperation (MMT), after *Stability
//! of Model-Mediated Teleoperation: Discussion and Experiments*, as a pure
//! core: no ports, no clock, no threads. The `mmt-host` application feeds
//! it bytes and wall-clock time; the hil-sim harness feeds it simulated
//! boards and simulated time. Both run this same code.
//!
//! What the slave does, tick by tick (1 kHz):
//! - **Model estimation** (paper 2.2, 4.1; [`estimator`]): a contact
//!   detector (paper eq. 1; [`contact`], robust to tool inertia, sensor
//!   noise and impact rebounds) places the object at a detection, the model
//!   follows a lasting contact continuously (eq. 2) and is removed when the
//!   arm moves on into free space beyond it (removal handling, paper 4.1,
//!   4.3). Beyond the paper, the structure of each object may become a
//!   spring `k_obj (x - x_obj)` estimated online by recursive least squares
//!   ([`stiffness`], [`selection`]), so soft objects are rendered as such.
//! - **Task execution** (paper 2.5, 4.3; [`executor`]): the grey zone of
//!   the model chooses position control of the master's task position or
//!   natural-admittance force control of its task force; every change of
//!   law is bumpless ([`fade`]). The position-position and position-force
//!   baselines of paper 5.2 run here too.
//! - **The host engine** ([`engine`]): framing, handshake, counters, the
//!   artificial delay lines (`T_d`, paper 5.1; [`delay`]) and the model
//!   sent back to the master ([`model`], the SI form of
//!   [`protocol::Model`]).
//!
//! Modules:
//! - [`config`]: every parameter, from TOML, with the paper's defaults;
//! - [`filter`]: the Butterworth sections of the detector and the metrics;
//! - [`contact`], [`stiffness`], [`selection`], [`estimator`]: model
//!   estimation;
//! - [`fade`], [`shaper`], [`executor`]: task execution (the position
//!   command shaped to the arm's speed and acceleration limits);
//! - [`slave`]: the controller, composed of the two ([`slave::SlaveCore`]);
//! - [`delay`], [`engine`]: the whole host without ports;
//! - [`log`]: the log schema: the per-tick row, the master log's row, CSV
//!   reading and writing, and the exit summary as plain data;
//! - [`vec3`], [`force3`], [`plane_fit`], [`normal3`], [`surface3`],
//!   [`surfaces`]: the model in 3-D, up to three half-space surfaces, each
//!   with its own slot and jump epoch: the contact force as a vector, the
//!   surface normal from that force, the sliding motion and the contact
//!   points, eq. 2 along the normal and the matching rule of a contact;
//! - [`hybrid`]: the force- and position-controlled directions of hybrid
//!   execution (Raibert and Craig 1981).
//!
//! The paper's 1-DOF study is the special case of one surface facing `-x`
//! (`surface_normals = "x"`, the default): the estimator and the executor
//! run their 3-D code and give the 1-D results bit for bit.
pub mod config;
pub mod contact;
pub mod delay;
pub mod engine;
pub mod estimator;
pub mod executor;
pub mod fade;
pub mod filter;
pub mod force3;
pub mod hybrid;
pub mod log;
pub mod model;
pub mod normal3;
pub mod plane_fit;
pub mod playout;
pub mod selection;
pub mod shaper;
pub mod slave;
pub mod stiffness;
pub mod surface3;
pub mod surfaces;
pub mod vec3;
