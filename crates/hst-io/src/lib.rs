//! # hst-io
//!
//! How hst touches files, one rule each: every input file is read through
//! [`input`] (regular files only, bounded in size; TOML errors worded
//! without echoing the file), every time series through [`timeseries`]
//! (bounded lines and columns, checked row by row), every finished file or
//! folder appears through [`atomic`] (written beside, renamed in whole), and
//! every other write goes through [`files`] (folders created, a folder
//! locked, a file appended to by whole records, scratch files removed on
//! drop). No other crate of hst writes a file: the root package's test
//! `architecture::only_hst_io_writes_files` checks it.

pub mod atomic;
pub mod files;
pub mod input;
pub mod timeseries;
