//! Slave-side controller (model estimation and task execution) and the
//! link manager of `mmt-host`.
