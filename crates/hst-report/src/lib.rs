pub mod atomic;
pub mod figures;
pub mod output;
